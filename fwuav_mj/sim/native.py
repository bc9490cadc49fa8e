"""MuJoCo's passive-force, act_dyn and control callbacks as native code (numba cfuncs).

A cfunc receives only (const mjModel*, mjData*[, actuator id]), so it finds
a run's buffers in a registry: one row of addresses and sizes per MjData
(its MuJoCo arrays, the kernel's own ints/static/out buffers, the unsteady
model's rates), filled in Python before stepping (:func:`register`) and
cleared after (:func:`unregister`). Each call looks its data up by address,
so several MjData can step at once (threads) and a data not registered gets
nothing. MuJoCo's callbacks are process-global: the same two function
pointers serve every registered data.

- passive: the aero kernel (fwuav_mj.sim.kernel.vehicle_loads) on the data's
  own arrays; no Python per step.
- act_dyn: copies the unsteady states' rates, which the passive kernel left
  in its buffer earlier in the same evaluation, into d.act_dot.
- control: while a flight runs (:func:`set_flight`), records the step's
  row, checks it and sets the servo targets (fwuav_mj.sim.flight_kernel);
  nothing for a data that is not flying.

The time d.time and the warning counters are no arrays, so their addresses
are found once per process by writing sentinels into an MjData and locating
them in the struct (no struct offset is written here). The registry's address is compiled into the
cfuncs, so they are compiled once per process (about 1 s), not cached.
"""
from __future__ import annotations

import ctypes
import threading

import mujoco
import numpy as np
from numba import carray, cfunc, njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from fwuav_mj.sim import flight_kernel as F
from fwuav_mj.sim import kernel as K

# registry row: addresses, then sizes; the R_F* fields serve a flight's control callback (0: none)
(R_DATA, R_TIME, R_XPOS, R_XMAT, R_CVEL, R_COM, R_CDOF, R_QFRC, R_ACT, R_USERDATA, R_INTS, R_STATIC, R_OUT,
 R_ACT_DOT, R_RATES, R_NBODY, R_NV, R_NA, R_NUSERDATA, R_NINTS, R_NSTATIC, R_NOUT, R_NRATES,
 R_QPOS, R_QVEL, R_XQUAT, R_SUBTREE_LINVEL, R_ACT_FORCE, R_CTRL, R_WARNING, R_NQ, R_NU,
 R_FINTS, R_FFLOATS, R_FROWS, R_NFROWS) = range(36)
N_FIELDS = 36
MAX_DATAS = 64
_REGISTRY = np.zeros((MAX_DATAS, N_FIELDS), dtype=np.int64)   # lives as long as the process
_lock = threading.Lock()                    # the registry's rows
_install_lock = threading.RLock()           # registration together with installing the callbacks
_compiled: dict = {}
_offsets: dict[str, int] = {}
# MuJoCo's warnings of a bad state (mj_checkPos/Vel/Acc), which stop a flight
BAD_WARNINGS = (int(mujoco.mjtWarning.mjWARN_BADQACC), int(mujoco.mjtWarning.mjWARN_BADQPOS),
                int(mujoco.mjtWarning.mjWARN_BADQVEL))
_WARNING_STRIDE = 8      # mjWarningStat: int lastinfo, int number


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


def _compile() -> dict:
    registry_address = _REGISTRY.ctypes.data
    vehicle_loads = K.vehicle_loads

    @cfunc(types.void(types.voidptr, types.voidptr), nopython=True)
    def passive(m: object, d: object) -> None:
        s = _row_of(registry_address, d)
        if s >= 0:
            r = carray(_void_ptr(registry_address), (MAX_DATAS, N_FIELDS), np.int64)[s]
            nb, nv = r[R_NBODY], r[R_NV]
            t = carray(_void_ptr(r[R_TIME]), (1,), np.float64)[0]
            vehicle_loads(t, carray(_void_ptr(r[R_XPOS]), (nb, 3), np.float64),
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

    @cfunc(types.float64(types.voidptr, types.voidptr, types.intc), nopython=True)
    def act_dyn(m: object, d: object, actuator_id: int) -> float:
        s = _row_of(registry_address, d)
        if s >= 0:
            r = carray(_void_ptr(registry_address), (MAX_DATAS, N_FIELDS), np.int64)[s]
            n = r[R_NRATES]
            src = carray(_void_ptr(r[R_RATES]), (n,), np.float64)
            dst = carray(_void_ptr(r[R_ACT_DOT]), (n,), np.float64)
            for k in range(n):
                dst[k] = src[k]
        return 0.0

    flight_step, bad = F.flight_step, BAD_WARNINGS
    warn_step = _WARNING_STRIDE // 4                   # int32 words from one warning's count to the next
    n_warning_ints = warn_step * int(mujoco.mjtWarning.mjNWARNING)

    @cfunc(types.void(types.voidptr, types.voidptr), nopython=True)
    def control(m: object, d: object) -> None:
        s = _row_of(registry_address, d)
        if s >= 0:
            r = carray(_void_ptr(registry_address), (MAX_DATAS, N_FIELDS), np.int64)[s]
            if r[R_FINTS] == 0:
                return
            nb, nv, nu = r[R_NBODY], r[R_NV], r[R_NU]
            t = carray(_void_ptr(r[R_TIME]), (1,), np.float64)[0]
            numbers = carray(_void_ptr(r[R_WARNING]), (n_warning_ints,), np.int32)
            warnings = 0
            for w in bad:
                warnings += numbers[w * warn_step]
            flight_step(t, carray(_void_ptr(r[R_QPOS]), (r[R_NQ],), np.float64),
                        carray(_void_ptr(r[R_QVEL]), (nv,), np.float64),
                        carray(_void_ptr(r[R_XPOS]), (nb, 3), np.float64),
                        carray(_void_ptr(r[R_XQUAT]), (nb, 4), np.float64),
                        carray(_void_ptr(r[R_COM]), (nb, 3), np.float64),
                        carray(_void_ptr(r[R_SUBTREE_LINVEL]), (nb, 3), np.float64),
                        carray(_void_ptr(r[R_ACT_FORCE]), (nu,), np.float64),
                        carray(_void_ptr(r[R_CTRL]), (nu,), np.float64), warnings,
                        carray(_void_ptr(r[R_INTS]), (r[R_NINTS],), np.int64),
                        carray(_void_ptr(r[R_STATIC]), (r[R_NSTATIC],), np.float64),
                        carray(_void_ptr(r[R_OUT]), (r[R_NOUT],), np.float64),
                        carray(_void_ptr(r[R_FINTS]), (F.N_INTS,), np.int64),
                        carray(_void_ptr(r[R_FFLOATS]), (F.N_FLOATS,), np.float64),
                        carray(_void_ptr(r[R_FROWS]), (r[R_NFROWS], F.ROW_WIDTH), np.float64))

    return dict(passive=passive, act_dyn=act_dyn, control=control)


def _functions() -> dict:
    with _lock:
        if not _compiled:
            _compiled.update(_compile())
    return _compiled


def passive_pointer() -> ctypes._CFuncPtr:
    """The passive cfunc as a ctypes function pointer (mujoco.set_mjcb_passive takes it)."""
    return _functions()["passive"].ctypes


def act_dyn_pointer() -> ctypes._CFuncPtr:
    """The act_dyn cfunc as a ctypes function pointer (mujoco.set_mjcb_act_dyn takes it)."""
    return _functions()["act_dyn"].ctypes


def call_control(data: mujoco.MjData) -> None:
    """Run the control cfunc on ``data`` now, from Python (the RK4 flight
    loop's row, after its forward pass: fwuav_mj.sim.flight_loop)."""
    _functions()["control"].ctypes(None, ctypes.c_void_p(address(data)))


def is_ours(pointer: object, which: str = "act_dyn") -> bool:
    """Whether an installed callback is this module's cfunc ``which`` (passive, act_dyn or control)."""
    return (bool(_compiled) and isinstance(pointer, ctypes._CFuncPtr)
            and ctypes.cast(pointer, ctypes.c_void_p).value == _compiled[which].address)


def address(data: mujoco.MjData) -> int:
    """The mjData* of an MjData (the bindings' ``_address``, read here only)."""
    return int(data._address)


def _find_offset(name: str, ctype: type, set_field: object, sentinels: tuple) -> int:
    """Byte offset in mjData of a field that is no array (so it has no
    address of its own in Python): set sentinels through the bindings
    (set_field(data, value)) and find them in the struct, word by word (no
    read goes past the field, inside the struct). Found once per process."""
    if name not in _offsets:
        data = mujoco.MjData(mujoco.MjModel.from_xml_string("<mujoco/>"))
        set_field(data, sentinels[0])
        size, found = ctypes.sizeof(ctype), None
        for offset in range(0, 1 << 22, size):
            if ctype.from_address(address(data) + offset).value == sentinels[0]:
                found = offset
                break
        set_field(data, sentinels[1])
        if found is None or ctype.from_address(address(data) + found).value != sentinels[1]:
            raise RuntimeError(f"native: mjData.{name} not found in the struct")
        _offsets[name] = found
    return _offsets[name]


def time_offset() -> int:
    """Byte offset of mjData.time."""
    return _find_offset("time", ctypes.c_double, lambda d, v: setattr(d, "time", v),
                        (1234.5678901234567, -8765.432109876543))


def warning_offset() -> int:
    """Byte offset of mjData.warning[0].number (warning[w].number is _WARNING_STRIDE w bytes further)."""
    return _find_offset("warning", ctypes.c_int32, lambda d, v: setattr(d.warning[0], "number", v),
                        (1234567891, -987654321))


def register(data: mujoco.MjData, ints: np.ndarray, static: np.ndarray, out: np.ndarray,
             act_dot: np.ndarray | None = None, rates: np.ndarray | None = None) -> None:
    """Let the cfuncs serve ``data``: the kernel's buffers (contiguous, kept
    alive by the caller until unregister) and, with the unsteady model, the
    act_dot view and the rates to copy into it."""
    for a in (ints, static, out) + ((act_dot, rates) if rates is not None else ()):
        if not a.flags.c_contiguous:
            raise ValueError("native.register: buffers must be contiguous")
    row = np.zeros(N_FIELDS, dtype=np.int64)
    row[R_DATA], row[R_TIME] = address(data), address(data) + time_offset()
    for field, arr in ((R_XPOS, data.xpos), (R_XMAT, data.xmat), (R_CVEL, data.cvel), (R_COM, data.subtree_com),
                       (R_CDOF, data.cdof), (R_QFRC, data.qfrc_passive), (R_ACT, data.act),
                       (R_USERDATA, data.userdata), (R_INTS, ints), (R_STATIC, static), (R_OUT, out)):
        row[field] = arr.ctypes.data
    for field, arr in ((R_QPOS, data.qpos), (R_QVEL, data.qvel), (R_XQUAT, data.xquat),
                       (R_SUBTREE_LINVEL, data.subtree_linvel), (R_ACT_FORCE, data.actuator_force), (R_CTRL, data.ctrl)):
        row[field] = arr.ctypes.data
    row[R_WARNING] = address(data) + warning_offset()
    row[R_NQ], row[R_NU] = data.qpos.shape[0], data.ctrl.shape[0]
    row[R_NBODY], row[R_NV] = data.xpos.shape[0], data.qfrc_passive.shape[0]
    row[R_NA], row[R_NUSERDATA] = data.act.shape[0], data.userdata.shape[0]
    row[R_NINTS], row[R_NSTATIC], row[R_NOUT] = ints.size, static.size, out.size
    if rates is not None:
        if act_dot.shape != rates.shape:
            raise ValueError("native.register: act_dot and rates must have one shape")
        row[R_ACT_DOT], row[R_RATES], row[R_NRATES] = act_dot.ctypes.data, rates.ctypes.data, rates.size
    with _lock:
        mine = np.nonzero(_REGISTRY[:, R_DATA] == address(data))[0]
        free = mine if mine.size else np.nonzero(_REGISTRY[:, R_DATA] == 0)[0]
        if not free.size:
            raise RuntimeError(f"native: more than {MAX_DATAS} MjData registered at once")
        slot = free[0]
        _REGISTRY[slot, R_DATA] = 0            # a cfunc running now skips the row while it changes
        _REGISTRY[slot, 1:] = row[1:]
        _REGISTRY[slot, R_DATA] = row[R_DATA]


def set_flight(data: mujoco.MjData, ints: np.ndarray, floats: np.ndarray, rows: np.ndarray) -> None:
    """Let the control cfunc fly the registered ``data`` (fwuav_mj.sim.flight_kernel): its
    int and float buffers and the recorder rows (capacity, WIDTH), kept alive by the caller."""
    if ints.shape != (F.N_INTS,) or floats.shape != (F.N_FLOATS,) or ints.dtype != np.int64:
        raise ValueError("native.set_flight: the buffers of fwuav_mj.sim.flight_kernel")
    if rows.ndim != 2 or rows.shape[1] != F.ROW_WIDTH or not rows.flags.c_contiguous:
        raise ValueError("native.set_flight: rows must be contiguous (capacity, recorder.WIDTH)")
    with _lock:
        slot = np.nonzero(_REGISTRY[:, R_DATA] == address(data))[0]
        if not slot.size:
            raise RuntimeError("native.set_flight: the data is not registered (install its callback first)")
        row = _REGISTRY[slot[0]]
        row[R_FINTS] = 0                      # the cfunc skips the flight while it changes
        row[R_FFLOATS], row[R_FROWS], row[R_NFROWS] = floats.ctypes.data, rows.ctypes.data, rows.shape[0]
        row[R_FINTS] = ints.ctypes.data


def clear_flight(data: mujoco.MjData) -> None:
    """The control cfunc flies ``data`` no more (its aero callbacks stay)."""
    with _lock:
        for slot in np.nonzero(_REGISTRY[:, R_DATA] == address(data))[0]:
            _REGISTRY[slot, R_FINTS] = 0
            _REGISTRY[slot, R_FFLOATS:R_NFROWS + 1] = 0


def unregister(data: mujoco.MjData | int) -> None:
    """The cfuncs serve ``data`` (an MjData or its address) no more."""
    where = data if isinstance(data, int) else address(data)
    with _lock:
        for slot in np.nonzero(_REGISTRY[:, R_DATA] == where)[0]:
            _REGISTRY[slot, R_DATA] = 0
            _REGISTRY[slot, 1:] = 0


def clear() -> None:
    """Serve no data at all (a test's hygiene after a failure)."""
    with _lock:
        _REGISTRY[:, R_DATA] = 0
        _REGISTRY[:, 1:] = 0


def any_registered() -> bool:
    """Whether the cfuncs serve any data."""
    return bool(np.any(_REGISTRY[:, R_DATA] != 0))


def registered(data: mujoco.MjData) -> bool:
    """Whether the cfuncs serve ``data``."""
    return bool(np.any(_REGISTRY[:, R_DATA] == address(data)))


# MuJoCo's process-global callbacks this module installs: name -> (getter, setter)
_CALLBACKS = {"passive": (mujoco.get_mjcb_passive, mujoco.set_mjcb_passive),
              "act_dyn": (mujoco.get_mjcb_act_dyn, mujoco.set_mjcb_act_dyn),
              "control": (mujoco.get_mjcb_control, mujoco.set_mjcb_control)}


class ForeignCallbackError(RuntimeError):
    """Another (Python) passive or act_dyn callback is installed."""


def attach(data: mujoco.MjData, ints: np.ndarray, static: np.ndarray, out: np.ndarray,
           act_dot: np.ndarray | None = None, rates: np.ndarray | None = None) -> None:
    """Register ``data`` (register) and install the cfuncs if they are not,
    atomically with respect to other threads' attach and detach; raises
    ForeignCallbackError if a callback that is not ours is installed."""
    functions = _functions()
    with _install_lock:
        installed = {name: get() for name, (get, _) in _CALLBACKS.items()}
        if any(f is not None and not is_ours(f, name) for name, f in installed.items()):
            raise ForeignCallbackError(
                "another passive, act_dyn or control callback is installed in this process (MuJoCo's callbacks "
                "are process-global); remove it first or run in a separate process")
        register(data, ints, static, out, act_dot, rates)
        for name, (_, set_callback) in _CALLBACKS.items():
            if installed[name] is None:
                set_callback(functions[name].ctypes)


def detach(data: mujoco.MjData | int) -> None:
    """Unregister ``data``; the last one out uninstalls the cfuncs (atomically, as attach)."""
    with _install_lock:
        unregister(data)
        if not any_registered():
            for name, (get, set_callback) in _CALLBACKS.items():
                if is_ours(get(), name):
                    set_callback(None)
