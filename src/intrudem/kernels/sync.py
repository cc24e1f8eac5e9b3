"""A spin-then-yield barrier for a team of numba threads inside one parallel region.

numba opens a parallel region per `prange` loop (about 2 us each with OpenMP). The
threaded stepping loop instead opens one region for all its steps, one `prange` iteration
per thread, and separates the phases of a step with this barrier (a few hundred ns).
A waiting thread spins a while, then calls sched_yield, so that a thread whose core is
taken by another process gets it back instead of being starved by its partner's spinning.

The atomics are LLVM instructions (sequentially consistent), made available to numba
through `numba.extending.intrinsic`; only arrays and scalars cross this module.
"""
import os

import numba
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

# the team needs each prange iteration on its own thread at the same time: OpenMP's and
# the workqueue's static split give that, TBB's work stealing may not (a thread could
# run two members in turn and wait at the barrier for itself), so TBB goes last unless
# the user chose a layer
if "NUMBA_THREADING_LAYER" not in os.environ and \
        "NUMBA_THREADING_LAYER_PRIORITY" not in os.environ:
    numba.config.THREADING_LAYER_PRIORITY = ["omp", "workqueue", "tbb"]

# rows of a sync array (int64, SYNC_SIZE): the barrier's words share one cache line, so
# that the last thread to arrive pays one transfer of it between cores, not three
ARRIVED = 0
GENERATION = 1
TIMED_OUT = 2
SYNC_SIZE = 64  # rows from 48 on are the caller's, on other lines
SPINS = 2000  # polls before each sched_yield (about 1-4 us)
MAX_YIELDS = 20_000_000  # about a minute of waiting: a team that never met


def _pointer(context, builder, signature, args):
    ary_t = signature.args[0]
    ary = context.make_array(ary_t)(context, builder, args[0])
    return cgutils.get_item_pointer(context, builder, ary_t, ary, [args[1]])


@intrinsic
def atomic_add(typingctx, ary, index, value):
    """ary[index] += value atomically; returns the old value (int64 arrays)."""
    if not (isinstance(ary, types.Array) and ary.dtype == types.int64):
        return None

    def codegen(context, builder, signature, args):
        ptr = _pointer(context, builder, signature, args)
        value = context.cast(builder, args[2], signature.args[2], types.int64)
        return builder.atomic_rmw("add", ptr, value, "seq_cst")

    return types.int64(ary, index, value), codegen


@intrinsic
def atomic_load(typingctx, ary, index):
    """ary[index], read atomically (int64 arrays)."""
    if not (isinstance(ary, types.Array) and ary.dtype == types.int64):
        return None

    def codegen(context, builder, signature, args):
        ptr = _pointer(context, builder, signature, args)
        return builder.load_atomic(ptr, "seq_cst", 8)

    return types.int64(ary, index), codegen


@intrinsic
def atomic_store(typingctx, ary, index, value):
    """ary[index] = value, written atomically (int64 arrays)."""
    if not (isinstance(ary, types.Array) and ary.dtype == types.int64):
        return None

    def codegen(context, builder, signature, args):
        ptr = _pointer(context, builder, signature, args)
        value = context.cast(builder, args[2], signature.args[2], types.int64)
        builder.store_atomic(value, ptr, "seq_cst", 8)
        return context.get_dummy_value()

    return types.none(ary, index, value), codegen


@intrinsic
def sched_yield(typingctx):
    """The POSIX sched_yield(): let another runnable thread have this core."""
    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.IntType(32), [])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "sched_yield")
        builder.call(fn, [])
        return context.get_dummy_value()

    return types.none(), codegen


@intrinsic
def cycles(typingctx):
    """The processor's cycle counter (llvm.readcyclecounter; 0 where there is none), for
    the team's load balance."""
    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.IntType(64), [])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.readcyclecounter")
        return builder.call(fn, [])

    return types.int64(), codegen


@njit(cache=True, inline="always")
def barrier(sync, team):
    """Wait until all `team` threads have arrived; False when the wait timed out (a
    thread that never came: the region did not give each member its own thread)."""
    generation = atomic_load(sync, GENERATION)
    # arrivals only ever grow: the one completing a multiple of `team` is the last, and
    # no reset (one more write to a contended line) is needed
    if (atomic_add(sync, ARRIVED, 1) + 1) % team == 0:
        atomic_add(sync, GENERATION, 1)  # releases the others
        return atomic_load(sync, TIMED_OUT) == 0
    polls = 0
    yields = 0
    while atomic_load(sync, GENERATION) == generation:
        polls += 1
        if polls >= SPINS:
            polls = 0
            sched_yield()
            yields += 1
            if yields > MAX_YIELDS or atomic_load(sync, TIMED_OUT) != 0:
                atomic_store(sync, TIMED_OUT, 1)
                return False
    return atomic_load(sync, TIMED_OUT) == 0
