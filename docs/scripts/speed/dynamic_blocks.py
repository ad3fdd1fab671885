"""Two threads on the same work split statically in halves against 16 pieces taken from an
atomic counter (``kernels.atomics``-style compare-and-add), alternating, 4,000 regions each:
what dynamic balancing would win from the host's noise:

    python docs/scripts/speed/dynamic_blocks.py
"""
import time, numpy as np, numba
from numba import prange, types
from numba.core import cgutils
from numba.extending import intrinsic
from llvmlite import ir

@intrinsic
def fetch_add(typingctx, arr, idx):
    def codegen(context, builder, sig, args):
        arrty = sig.args[0]
        a = context.make_array(arrty)(context, builder, args[0])
        ptr = cgutils.get_item_pointer(context, builder, arrty, a, [args[1]])
        return builder.atomic_rmw("add", ptr, ir.Constant(ir.IntType(64), 1), "seq_cst")
    return types.int64(arr, idx), codegen

@numba.njit
def work(x, lo, hi, reps):
    for r in range(reps):
        for i in range(lo, hi):
            x[i] = x[i] * 0.999999 + 1e-9

@numba.njit(parallel=True)
def static(x, reps, units):
    h = x.shape[0] // 2
    for t in prange(2):
        work(x, t * h, (t + 1) * h, reps)

@numba.njit(parallel=True)
def dynamic(x, reps, units, counter):
    counter[0] = 0
    u = x.shape[0] // units
    for t in prange(2):
        while True:
            c = fetch_add(counter, 0)
            if c >= units:
                break
            work(x, c * u, (c + 1) * u, reps)

x = np.ones(500_000); ctr = np.zeros(1, np.int64)
static(x, 1, 16); dynamic(x, 1, 16, ctr)
ts, td = [], []
for k in range(4000):
    t0 = time.perf_counter_ns(); static(x, 4, 16); t1 = time.perf_counter_ns()
    dynamic(x, 4, 16, ctr); t2 = time.perf_counter_ns()
    ts.append(t1 - t0); td.append(t2 - t1)
ts, td = np.array(ts) / 1e3, np.array(td) / 1e3
print("static  mean %.1f median %.1f p95 %.1f" % (ts.mean(), np.median(ts), np.percentile(ts, 95)))
print("dynamic mean %.1f median %.1f p95 %.1f" % (td.mean(), np.median(td), np.percentile(td, 95)))
print("static/dynamic mean", (ts.mean() / td.mean()).round(3))
for j in range(0, 4000, 500):
    print(j, (ts[j:j+500].mean() / td[j:j+500].mean()).round(3))
