"""Print docs/source_study.md's table: every finding of the source study against a results folder.

    .venv/bin/python docs/scripts/source_table.py results/all

The same rows as the report's "Against the source study" sections (``crushsim report``), for all
eight studies in one table: each finding's band, the folder's figure with its 95 % interval (an
ensemble in ``<folder>/ensembles/<scenario>``, else one sample from ``<folder>/<scenario>.h5``),
and the verdict.
"""

import sys
from collections import Counter

from crushsim.analysis import source_study

rows = source_study.compare(sys.argv[1])
print(source_study.markdown(rows))
print(", ".join(f"{k}: {v}" for k, v in Counter(r["verdict"].split(" (")[0] for r in rows).items()))
