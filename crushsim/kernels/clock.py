"""A monotonic clock the compiled step loop can read: the C library's ``clock_gettime``.

The step loop times its own trial of a thread count (``step.advance``, ``threads``) without
returning to Python. ``monotonic_ns(clock)`` is the clock ``clock`` (``time.CLOCK_MONOTONIC``,
passed in from Python, for its number differs between systems) in integer nanoseconds. The call
goes to the C library by name, as numba's own calls to libm do, so the compiled loop stays
cacheable (a function pointer taken at run time would not be). Interpreted (``NUMBA_DISABLE_JIT``,
the coverage run) it is Python's ``time.clock_gettime_ns``.
"""

import time

import numba
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic


@intrinsic
def _clock_gettime_ns(typingctx, clock):
    def codegen(context, builder, signature, args):
        i64, i32 = ir.IntType(64), ir.IntType(32)
        timespec = ir.LiteralStructType([i64, i64])  # tv_sec, tv_nsec: 64-bit on LP64 systems
        fnty = ir.FunctionType(i32, [i32, timespec.as_pointer()])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "clock_gettime")
        ts = cgutils.alloca_once(builder, timespec)
        builder.call(fn, [builder.trunc(args[0], i32), ts])
        zero, one = ir.Constant(i32, 0), ir.Constant(i32, 1)
        sec = builder.load(builder.gep(ts, [zero, zero]))
        nsec = builder.load(builder.gep(ts, [zero, one]))
        return builder.add(builder.mul(sec, ir.Constant(i64, 1_000_000_000)), nsec)

    return types.int64(types.int64), codegen


if numba.config.DISABLE_JIT:
    def monotonic_ns(clock):
        return time.clock_gettime_ns(int(clock))
else:
    monotonic_ns = _clock_gettime_ns
