"""What this machine's two cores do to two threads with the same fixed work each (a 4 MB
array's halves, about 500 us a region), 3,000 regions: each thread's own time per region, how
often one is over 10 % slower than the other and which, and what waiting for the slower costs:

    python docs/scripts/speed/two_thread_skew.py
"""
import time, numpy as np, numba
from numba import prange
from crushsim.kernels.clock import monotonic_ns
CLK = time.CLOCK_MONOTONIC
@numba.njit(parallel=True)
def region(x, out, k, reps):
    h = x.shape[0] // 2
    for t in prange(2):
        t0 = monotonic_ns(CLK)
        for r in range(reps):
            for i in range(t * h, (t + 1) * h):
                x[i] = x[i] * 0.999999 + 1e-9
        out[k, t] = monotonic_ns(CLK) - t0
        out[k, 2 + t] = numba.get_thread_id()
x = np.ones(2 * 250_000)
n = 3000
out = np.zeros((n, 4), np.int64)
region(x, out, 0, 1)
for k in range(n):
    region(x, out, k, 4)
a, b = out[:, 0] / 1e3, out[:, 1] / 1e3
print("thread ids seen", np.unique(out[:, 2]), np.unique(out[:, 3]))
print("t0 us pct 5 50 95", np.percentile(a, [5, 50, 95]).round(1), " t1", np.percentile(b, [5, 50, 95]).round(1))
m = np.maximum(a, b); lo = np.minimum(a, b)
imb = m / lo
print("max/min per region pct 50 90 99", np.percentile(imb, [50, 90, 99]).round(3))
slow = imb > 1.1
print("regions with >10% imbalance", slow.mean().round(3), "slower thread0 share", (a[slow] > b[slow]).mean().round(3))
print("sum(max)/sum(mean)", (m.sum() / ((a + b) / 2).sum()).round(3))
# in blocks of 100 regions: each thread's median
for j in range(0, n, 300):
    print(j, np.median(a[j:j+300]).round(1), np.median(b[j:j+300]).round(1))
