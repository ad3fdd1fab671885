"""What a parallel region of numba's threading layer (OpenMP, GNU) costs on two threads after a
serial gap of 0 to 3,000 us on the calling thread (the other thread waits meanwhile: it spins,
then sleeps), against the same region on one thread; 300 regions each, us. Then, over 5,000
regions of 4 blocks, which thread ran each block and on which CPU (``sched_getcpu``), each
placement seen and how often:

    python docs/scripts/speed/region_wake.py
"""
import ctypes
import time

import numba
import numpy as np
from numba import prange


@numba.njit(parallel=True)
def region(chunks, out, work):
    for c in prange(chunks):
        s = 0.0
        for i in range(work):
            s += i * 1e-9
        out[c] += s


_getcpu = ctypes.CDLL("libc.so.6").sched_getcpu
_getcpu.restype, _getcpu.argtypes = ctypes.c_int, ()


@numba.njit(parallel=True)
def placed(chunks, thread, cpu, work):
    for c in prange(chunks):
        s = 0.0
        for i in range(work):
            s += i * 1e-9
        thread[c] = numba.get_thread_id()
        cpu[c] = _getcpu() + (0 if s > -1.0 else 1)


@numba.njit
def spin(units):
    """Serial work on the calling thread, ``units`` times a fixed amount (timed below)."""
    s = 0.0
    for i in range(int(units * 400)):
        s += i * 1e-9
    return s


def main():
    numba.set_num_threads(2)
    out = np.zeros(4)
    region(4, out, 10)
    spin(1.0)
    t0 = time.perf_counter()
    spin(10000.0)
    unit = (time.perf_counter() - t0) / 10000 * 1e6  # us
    print(f"spin(1) = {unit:.2f} us")
    for gap in (0, 10, 30, 100, 300, 1000, 3000):
        ts = []
        for _ in range(300):
            spin(gap / unit)
            t0 = time.perf_counter()
            region(4, out, 4000)
            ts.append(time.perf_counter() - t0)
        print(f"gap {gap:5d} us: region {np.median(ts) * 1e6:.1f} us (median), "
              f"{min(ts) * 1e6:.1f} (min)", flush=True)
    numba.set_num_threads(1)
    ts = []
    for _ in range(300):
        t0 = time.perf_counter()
        region(4, out, 4000)
        ts.append(time.perf_counter() - t0)
    print(f"1 thread: region {np.median(ts) * 1e6:.1f} us")
    numba.set_num_threads(2)
    thread, cpu = np.zeros(4, np.int64), np.zeros(4, np.int64)
    seen = {}
    for _ in range(5000):
        placed(4, thread, cpu, 20000)
        key = (tuple(int(t) for t in thread), tuple(int(c) for c in cpu))
        seen[key] = seen.get(key, 0) + 1
    for (threads, cpus), count in seen.items():
        print(f"blocks 0-3 on threads {threads}, CPUs {cpus}: {count} regions")


if __name__ == "__main__":
    main()
