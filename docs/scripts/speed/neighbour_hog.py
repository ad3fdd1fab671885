"""A busy neighbour on one core, until killed: the bench's probes (``crushsim.bench``) run
without end, either its vector loop of square roots and divisions in 16 KB (``vector``) or its
stream copying one array of N doubles into another (``stream N``: 131072 is 2 MB in all, within
the shared cache; 1048576 is 16 MB, beyond it). What one thread of B1 and B2 loses beside it,
in rounds (``best_calls.py``: the best of three 1,000-step calls, us a step):

    for hog in none vector "stream 131072" "stream 1048576"; do
      [ "$hog" != none ] && { python docs/scripts/speed/neighbour_hog.py $hog & }; sleep 1.5
      BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/best_calls.py 1 "$hog"
      [ "$hog" != none ] && kill $!; wait; done
"""
import sys

import numpy as np

from crushsim.bench import _stream_work, _vector_work

if sys.argv[1] == "vector":
    x, y = np.random.random(1024), np.ones(1024)
    while True:
        _vector_work(x, y, 10_000)
else:
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 1 << 18
    x, y = np.random.random(n), np.ones(n)
    while True:
        _stream_work(x, y, 50)
