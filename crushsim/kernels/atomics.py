"""Atomic operations on an int64 array slot, for the threads of one parallel region to meet.

``claim(flags, i)``: sets slot i from 0 to 1 and says whether this thread did (compare and
swap); ``count_up(flags, i)``: adds 1 to slot i; ``read(flags, i)``: slot i as every thread's
last write left it; ``yield_cpu()``: gives the processor to another thread (the C library's
``sched_yield``). All are sequentially consistent: what a thread wrote before ``count_up`` is
seen by a thread whose ``read`` sees the count. numba has no atomics on the CPU, so these are
LLVM's own instructions (``cmpxchg``, ``atomicrmw``, an atomic ``load``), written as intrinsics
as ``kernels.clock`` calls ``clock_gettime``, and the compiled loop stays cacheable.
Interpreted (``NUMBA_DISABLE_JIT``, where a parallel loop runs its iterations one after
another) they are plain Python.
"""

import os

import numba
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

LINE = 8  # int64 slots a cache line: flags that different threads write sit a line apart


def _slot(context, builder, signature, args):
    array_type = signature.args[0]
    array = context.make_array(array_type)(context, builder, args[0])
    return cgutils.get_item_pointer(context, builder, array_type, array, [args[1]])


@intrinsic
def _claim(typingctx, flags, i):
    def codegen(context, builder, signature, args):
        i64 = ir.IntType(64)
        swapped = builder.cmpxchg(_slot(context, builder, signature, args), ir.Constant(i64, 0),
                                  ir.Constant(i64, 1), "seq_cst", "seq_cst")
        return builder.extract_value(swapped, 1)

    return types.boolean(flags, i), codegen


@intrinsic
def _count_up(typingctx, flags, i):
    def codegen(context, builder, signature, args):
        builder.atomic_rmw("add", _slot(context, builder, signature, args),
                           ir.Constant(ir.IntType(64), 1), "seq_cst")
        return context.get_dummy_value()

    return types.none(flags, i), codegen


@intrinsic
def _read(typingctx, flags, i):
    def codegen(context, builder, signature, args):
        return builder.load_atomic(_slot(context, builder, signature, args), "seq_cst", 8)

    return types.int64(flags, i), codegen


@intrinsic
def _yield_cpu(typingctx):
    def codegen(context, builder, signature, args):
        i32 = ir.IntType(32)
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(i32, []),
                                            "sched_yield")
        builder.call(fn, [])
        return context.get_dummy_value()

    return types.none(), codegen


if numba.config.DISABLE_JIT:
    def claim(flags, i):
        if flags[i] == 0:
            flags[i] = 1
            return True
        return False

    def count_up(flags, i):
        flags[i] += 1

    def read(flags, i):
        return flags[i]

    def yield_cpu():
        os.sched_yield()
else:
    claim, count_up, read, yield_cpu = _claim, _count_up, _read, _yield_cpu
