"""The bench's memory-stream probe (``crushsim.bench.host_cores``) at other sizes: two threads
over one for a stream through each half's two arrays, from within a core's own cache to beyond
the shared one, calls of about 20 ms, five pairs alternated, and one thread's rate:

    python docs/scripts/speed/stream_sizes.py
"""
import time

import numba
import numpy as np

from crushsim.bench import _halves

for n in (1 << 14, 1 << 16, 1 << 17, 1 << 18, 1 << 19, 1 << 20):
    xs = np.random.default_rng(1).random((2, n))
    ys = np.ones_like(xs)
    out = np.zeros(2)
    reps = max(int(100 * (1 << 19) / n), 1)
    _halves(True, xs, ys, 1, out)
    ratios, one = [], []
    for k in range(5):
        took = {}
        for threads in ((1, 2) if k % 2 == 0 else (2, 1)):
            numba.set_num_threads(threads)
            t0 = time.perf_counter()
            _halves(True, xs, ys, reps, out)
            took[threads] = time.perf_counter() - t0
        ratios.append(took[1] / took[2])
        one.append(took[1])
    rate = 2 * 2 * n * 8 * reps / np.median(one) / 1e9
    print(f"{2 * n * 8 / 1024:.0f} KB a half: one thread {np.median(one) * 1e3:.1f} ms "
          f"({rate:.1f} GB/s), two threads over one {np.round(ratios, 2)} (median "
          f"{np.median(ratios):.2f})", flush=True)
