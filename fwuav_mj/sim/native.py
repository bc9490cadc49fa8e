"""MuJoCo's act_dyn callback as native code (a numba cfunc).

The unsteady model's state rates are computed by the passive-force kernel,
which MuJoCo calls before the actuation of the same evaluation; act_dyn only
copies them into d.act_dot. A Python callback costs about 2 us a step for
that copy; this C function pointer costs nothing measurable.

A cfunc receives only (const mjModel*, mjData*, actuator id), so it finds the
run's buffers in a small table of addresses (data, act_dot, rates, count)
that AeroCallback fills when it installs the callback and clears when it
removes it; the cfunc copies only for the data in the table (MuJoCo's
callbacks are process-global). The table's address is compiled into the
cfunc, so the cfunc is compiled once per process (about 0.5 s), not cached.
"""
from __future__ import annotations

import ctypes

import numpy as np
from numba import carray, cfunc, types
from numba.core import cgutils
from numba.extending import intrinsic

T_DATA, T_ACT_DOT, T_RATES, T_COUNT = range(4)
_TABLE = np.zeros(4, dtype=np.int64)      # lives as long as the process: its address is in the cfunc
_compiled = None


@intrinsic
def _void_ptr(typingctx: object, address: types.Integer) -> tuple:
    def codegen(context: object, builder: object, signature: object, args: list) -> object:
        return builder.inttoptr(args[0], cgutils.voidptr_t)
    return types.voidptr(address), codegen


@intrinsic
def _address(typingctx: object, pointer: types.RawPointer) -> tuple:
    def codegen(context: object, builder: object, signature: object, args: list) -> object:
        return builder.ptrtoint(args[0], cgutils.intp_t)
    return types.int64(pointer), codegen


def _compile() -> object:
    table_address = _TABLE.ctypes.data

    @cfunc(types.float64(types.voidptr, types.voidptr, types.intc), nopython=True)
    def act_dyn(m: object, d: object, actuator_id: int) -> float:
        t = carray(_void_ptr(table_address), (4,), np.int64)
        if _address(d) != t[T_DATA]:
            return 0.0
        n = t[T_COUNT]
        src = carray(_void_ptr(t[T_RATES]), (n,), np.float64)
        dst = carray(_void_ptr(t[T_ACT_DOT]), (n,), np.float64)
        for k in range(n):
            dst[k] = src[k]
        return 0.0
    return act_dyn


def act_dyn_pointer() -> ctypes._CFuncPtr:
    """The cfunc as a ctypes function pointer (mujoco.set_mjcb_act_dyn takes it)."""
    global _compiled
    if _compiled is None:
        _compiled = _compile()
    return _compiled.ctypes


def is_ours(pointer: object) -> bool:
    """Whether an installed act_dyn callback is this module's cfunc."""
    return (_compiled is not None and isinstance(pointer, ctypes._CFuncPtr)
            and ctypes.cast(pointer, ctypes.c_void_p).value == _compiled.address)


def point_at(data_address: int, act_dot: np.ndarray, rates: np.ndarray) -> None:
    """Copy ``rates`` (float64, contiguous) into ``act_dot`` (a view into the
    MjData at data_address) on every act_dyn call for that data."""
    if act_dot.shape != rates.shape or not (act_dot.flags.c_contiguous and rates.flags.c_contiguous):
        raise ValueError("act_dyn: act_dot and rates must be contiguous arrays of one shape")
    _TABLE[:] = (data_address, act_dot.ctypes.data, rates.ctypes.data, rates.size)


def clear() -> None:
    """No data: every act_dyn call copies nothing."""
    _TABLE[:] = 0
