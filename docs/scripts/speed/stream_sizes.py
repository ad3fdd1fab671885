"""The bench's memory-stream probe (``crushsim.bench.probe_times``) at other sizes: two threads
over one for a stream through each half's two arrays, from within a core's own cache to beyond
the shared one, calls of about 20 ms, five pairs alternated, and one thread's rate:

    python docs/scripts/speed/stream_sizes.py
"""
import numpy as np

from crushsim.bench import probe_times

for n in (1 << 14, 1 << 16, 1 << 17, 1 << 18, 1 << 19, 1 << 20):
    reps = max(int(100 * (1 << 19) / n), 1)
    times = probe_times(True, n, reps, 5)
    ratios = [one / two for one, two in times]
    one = float(np.median([t for t, _ in times]))
    rate = 2 * 2 * n * 8 * reps / one / 1e9
    print(f"{2 * n * 8 / 1024:.0f} KB a half: one thread {one * 1e3:.1f} ms ({rate:.1f} GB/s), "
          f"two threads over one {np.round(ratios, 2)} (median {np.median(ratios):.2f})",
          flush=True)
