"""What this machine's two cores give two threads, with nothing of crushsim's in the way: the
same loop on one thread (both halves in turn) and on two (a half each), median of 7 calls, for a
latency-bound chain of additions in a 2 KB and in a 1 MB array (each half within its core's
L2), and a throughput-bound loop of vector divisions, which a shared core would have to share:

    python docs/scripts/speed/two_cores.py
"""
import time
import numba
import numpy as np
from numba import prange


@numba.njit
def chain(x, reps):
    s = 0.0
    for _ in range(reps):
        for i in range(x.shape[0]):
            s += x[i] * 1.0000001 + 0.5 * s * 1e-9
    return s


@numba.njit
def divide(x, y, reps):
    for _ in range(reps):
        for i in range(x.shape[0]):
            y[i] = x[i] / (y[i] + 1.5)
    return y[0]


@numba.njit(parallel=True)
def halves_chain(xs, reps, out):
    for c in prange(2):
        out[c] = chain(xs[c], reps)


@numba.njit(parallel=True)
def halves_divide(xs, ys, reps, out):
    for c in prange(2):
        out[c] = divide(xs[c], ys[c], reps)


def median_ms(f):
    f()
    out = []
    for _ in range(7):
        t0 = time.perf_counter()
        f()
        out.append(time.perf_counter() - t0)
    return float(np.median(out)) * 1e3


def main():
    rng = np.random.default_rng(1)
    out = np.zeros(2)
    cases = {"additions, 2 KB a half": (rng.random((2, 256)), 40_000),
             "additions, 1 MB a half": (rng.random((2, 131_072)), 80)}
    for name, (xs, reps) in cases.items():
        t = {k: 0.0 for k in (1, 2)}
        for k in (1, 2):
            numba.set_num_threads(k)
            t[k] = median_ms(lambda: halves_chain(xs, reps, out))
        print(f"{name}: 1 thread {t[1]:.1f} ms, 2 threads {t[2]:.1f} ms, {t[1] / t[2]:.2f}x")
    xs, ys = rng.random((2, 1024)), rng.random((2, 1024))
    t = {}
    for k in (1, 2):
        numba.set_num_threads(k)
        t[k] = median_ms(lambda: halves_divide(xs, ys, 20_000, out))
    print(f"vector divisions, 8 KB a half: 1 thread {t[1]:.1f} ms, 2 threads {t[2]:.1f} ms, "
          f"{t[1] / t[2]:.2f}x")


if __name__ == "__main__":
    main()
