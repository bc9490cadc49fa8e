"""The bodies of the native callbacks: cached numba cfuncs that take the registry's address.

MuJoCo calls a callback with (const mjModel*, mjData*[, actuator id]) only;
fwuav_mj.sim.native keeps a registry (one row of addresses and sizes per
MjData, the R_* fields below) and, once per process, compiles three tiny
trampolines with the registry's address as a constant, each calling its
body here through a function pointer. The bodies take the address as an
argument, so numba caches them on disk: a process compiles only the
trampolines (tens of ms), not the aero kernel they call.

- passive_body: the aero kernel (fwuav_mj.sim.kernel.vehicle_loads) on the
  data's own arrays;
- act_dyn_body: copies the unsteady states' rates, which the passive kernel
  left in its buffer earlier in the same evaluation, into d.act_dot;
- control_body: while a flight runs, its row, checks and servo targets
  (fwuav_mj.sim.flight_kernel); nothing for a data that is not flying.

A data with no registry row gets nothing. The cache is dropped when a
source of the kernels they call changes (aero.numba_cache).
"""
from __future__ import annotations

import mujoco
import numpy as np
from numba import carray, cfunc, njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from aero.numba_cache import drop_stale_cache
from fwuav_mj.sim import flight_kernel as F
from fwuav_mj.sim import kernel as K
from fwuav_mj.sim.layout import N_STRIP_LOG

drop_stale_cache(__file__, (K, F, *K.CACHE_DEPENDENCIES, *F.CACHE_DEPENDENCIES))

# registry row: addresses, then sizes; the R_F* fields serve a flight's control callback (0: none)
(R_DATA, R_TIME, R_XPOS, R_XMAT, R_CVEL, R_COM, R_CDOF, R_QFRC, R_ACT, R_USERDATA, R_INTS, R_STATIC, R_OUT,
 R_ACT_DOT, R_RATES, R_NBODY, R_NV, R_NA, R_NUSERDATA, R_NINTS, R_NSTATIC, R_NOUT, R_NRATES,
 R_QPOS, R_QVEL, R_XQUAT, R_SUBTREE_LINVEL, R_ACT_FORCE, R_CTRL, R_WARNING, R_NQ, R_NU,
 R_FINTS, R_FFLOATS, R_FROWS, R_NFROWS, R_FSTRIPS, R_FSTRIP_T, R_NFSTRIPS, R_NSTATIONS) = range(40)
N_FIELDS = 40
MAX_DATAS = 64
# MuJoCo's warnings of a bad state (mj_checkPos/Vel/Acc), which stop a flight
BAD_WARNINGS = (int(mujoco.mjtWarning.mjWARN_BADQACC), int(mujoco.mjtWarning.mjWARN_BADQPOS),
                int(mujoco.mjtWarning.mjWARN_BADQVEL))
WARNING_STRIDE = 8       # bytes of an mjWarningStat: int lastinfo, int number
_WARN_STEP = WARNING_STRIDE // 4                   # int32 words from one warning's count to the next
_N_WARNING_INTS = _WARN_STEP * int(mujoco.mjtWarning.mjNWARNING)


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


@njit(inline="always")
def _row_of(registry_address: int, d: object) -> int:
    """The registry row serving the data at d, -1 if none."""
    reg = carray(_void_ptr(registry_address), (MAX_DATAS, N_FIELDS), np.int64)
    me = _address(d)
    for s in range(MAX_DATAS):
        if reg[s, R_DATA] == me:
            return s
    return -1


@cfunc(types.void(types.int64, types.voidptr), nopython=True, cache=True)
def passive_body(registry_address: int, d: object) -> None:
    s = _row_of(registry_address, d)
    if s >= 0:
        r = carray(_void_ptr(registry_address), (MAX_DATAS, N_FIELDS), np.int64)[s]
        nb, nv = r[R_NBODY], r[R_NV]
        t = carray(_void_ptr(r[R_TIME]), (1,), np.float64)[0]
        K.vehicle_loads(t, carray(_void_ptr(r[R_XPOS]), (nb, 3), np.float64),
                        carray(_void_ptr(r[R_XMAT]), (nb, 9), np.float64),
                        carray(_void_ptr(r[R_CVEL]), (nb, 6), np.float64),
                        carray(_void_ptr(r[R_COM]), (nb, 3), np.float64),
                        carray(_void_ptr(r[R_CDOF]), (nv, 6), np.float64),
                        carray(_void_ptr(r[R_QFRC]), (nv,), np.float64),
                        carray(_void_ptr(r[R_ACT]), (r[R_NA],), np.float64),
                        carray(_void_ptr(r[R_USERDATA]), (r[R_NUSERDATA],), np.float64),
                        carray(_void_ptr(r[R_INTS]), (r[R_NINTS],), np.int64),
                        carray(_void_ptr(r[R_STATIC]), (r[R_NSTATIC],), np.float64),
                        carray(_void_ptr(r[R_OUT]), (r[R_NOUT],), np.float64))


@cfunc(types.void(types.int64, types.voidptr), nopython=True, cache=True)
def act_dyn_body(registry_address: int, d: object) -> None:
    s = _row_of(registry_address, d)
    if s >= 0:
        r = carray(_void_ptr(registry_address), (MAX_DATAS, N_FIELDS), np.int64)[s]
        n = r[R_NRATES]
        src = carray(_void_ptr(r[R_RATES]), (n,), np.float64)
        dst = carray(_void_ptr(r[R_ACT_DOT]), (n,), np.float64)
        for k in range(n):
            dst[k] = src[k]


@cfunc(types.void(types.int64, types.voidptr), nopython=True, cache=True)
def control_body(registry_address: int, d: object) -> None:
    s = _row_of(registry_address, d)
    if s >= 0:
        r = carray(_void_ptr(registry_address), (MAX_DATAS, N_FIELDS), np.int64)[s]
        if r[R_FINTS] == 0:
            return
        nb, nv, nu = r[R_NBODY], r[R_NV], r[R_NU]
        t = carray(_void_ptr(r[R_TIME]), (1,), np.float64)[0]
        numbers = carray(_void_ptr(r[R_WARNING]), (_N_WARNING_INTS,), np.int32)
        warnings = 0
        for w in BAD_WARNINGS:
            warnings += numbers[w * _WARN_STEP]
        F.flight_step(t, carray(_void_ptr(r[R_QPOS]), (r[R_NQ],), np.float64),
                      carray(_void_ptr(r[R_QVEL]), (nv,), np.float64),
                      carray(_void_ptr(r[R_XPOS]), (nb, 3), np.float64),
                      carray(_void_ptr(r[R_XQUAT]), (nb, 4), np.float64),
                      carray(_void_ptr(r[R_COM]), (nb, 3), np.float64),
                      carray(_void_ptr(r[R_SUBTREE_LINVEL]), (nb, 3), np.float64),
                      carray(_void_ptr(r[R_ACT_FORCE]), (nu,), np.float64),
                      carray(_void_ptr(r[R_CTRL]), (nu,), np.float64),
                      carray(_void_ptr(r[R_ACT]), (r[R_NA],), np.float64), warnings,
                      carray(_void_ptr(r[R_INTS]), (r[R_NINTS],), np.int64),
                      carray(_void_ptr(r[R_STATIC]), (r[R_NSTATIC],), np.float64),
                      carray(_void_ptr(r[R_OUT]), (r[R_NOUT],), np.float64),
                      carray(_void_ptr(r[R_FINTS]), (F.N_INTS,), np.int64),
                      carray(_void_ptr(r[R_FFLOATS]), (F.N_FLOATS,), np.float64),
                      carray(_void_ptr(r[R_FROWS]), (r[R_NFROWS], F.ROW_WIDTH), np.float64),
                      carray(_void_ptr(r[R_FSTRIPS]), (r[R_NFSTRIPS], N_STRIP_LOG, r[R_NSTATIONS]), np.float64),
                      carray(_void_ptr(r[R_FSTRIP_T]), (r[R_NFSTRIPS],), np.float64))
