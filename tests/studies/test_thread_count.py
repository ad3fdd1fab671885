"""The thread count changes the speed of a run, never its results: a 2,100-disk sample (above
PARALLEL_MIN_DISKS, so its passes run in blocks) run in fresh processes on one and on two of
numba's threads gives the same file, dataset for dataset, bit for bit."""

import os
import subprocess
import sys

from helpers import assert_same_datasets, edited


def test_one_and_two_threads_give_the_same_run_bit_for_bit(tmp_path):
    scenario = tmp_path / "wide.toml"
    scenario.write_text(edited("oedometer", [("count = 120", "count = 2100"),
                                             ("width = 0.05", "width = 0.6"),
                                             ("height = 0.10", "height = 0.30")]))
    files = []
    for threads in (1, 2):
        out = tmp_path / f"threads_{threads}.h5"
        done = subprocess.run([sys.executable, "-m", "crushsim", "run", str(scenario), "-o",
                               str(out), "--no-plots", "--quiet", "--max-steps", "4000"],
                              env={**os.environ, "NUMBA_NUM_THREADS": str(threads)},
                              capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, done.stderr
        files.append(out)
    assert_same_datasets(*files)
