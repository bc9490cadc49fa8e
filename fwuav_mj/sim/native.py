"""MuJoCo's passive-force, act_dyn and control callbacks as native code (numba cfuncs).

A cfunc receives only (const mjModel*, mjData*[, actuator id]), so it finds
a run's buffers in a registry (its layout: fwuav_mj.sim.callback_bodies): one row of addresses and sizes per MjData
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
them in the struct (no struct offset is written here). The registry's address is compiled into three
small trampolines once per process; the callbacks' bodies, which take it as
an argument, are cached (fwuav_mj.sim.callback_bodies).
"""
from __future__ import annotations

import ctypes
import threading

import mujoco
import numpy as np
from numba import cfunc, types

from fwuav_mj.sim import callback_bodies as B
from fwuav_mj.sim import flight_kernel as F
from fwuav_mj.sim.callback_bodies import BAD_WARNINGS, MAX_DATAS, N_FIELDS, WARNING_STRIDE

__all__ = ["BAD_WARNINGS", "WARNING_STRIDE", "attach", "detach", "set_flight", "clear_flight", "call_control"]

_REGISTRY = np.zeros((MAX_DATAS, N_FIELDS), dtype=np.int64)   # lives as long as the process
_lock = threading.Lock()                    # the registry's rows
_install_lock = threading.RLock()           # registration together with installing the callbacks
_compiled: dict = {}
_offsets: dict[str, int] = {}


def _compile() -> dict:
    """The three callbacks as trampolines with the registry's address
    compiled in, each calling its cached body (callback_bodies) through a
    function pointer: tens of milliseconds a process."""
    registry_address = _REGISTRY.ctypes.data
    passive_body, act_dyn_body, control_body = B.passive_body.ctypes, B.act_dyn_body.ctypes, B.control_body.ctypes

    @cfunc(types.void(types.voidptr, types.voidptr), nopython=True)
    def passive(m: object, d: object) -> None:
        passive_body(registry_address, d)

    @cfunc(types.float64(types.voidptr, types.voidptr, types.intc), nopython=True)
    def act_dyn(m: object, d: object, actuator_id: int) -> float:
        act_dyn_body(registry_address, d)
        return 0.0

    @cfunc(types.void(types.voidptr, types.voidptr), nopython=True)
    def control(m: object, d: object) -> None:
        control_body(registry_address, d)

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
    """Byte offset of mjData.warning[0].number (warning[w].number is WARNING_STRIDE w bytes further)."""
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
    row[B.R_DATA], row[B.R_TIME] = address(data), address(data) + time_offset()
    for field, arr in ((B.R_XPOS, data.xpos), (B.R_XMAT, data.xmat), (B.R_CVEL, data.cvel), (B.R_COM, data.subtree_com),
                       (B.R_CDOF, data.cdof), (B.R_QFRC, data.qfrc_passive), (B.R_ACT, data.act),
                       (B.R_USERDATA, data.userdata), (B.R_INTS, ints), (B.R_STATIC, static), (B.R_OUT, out)):
        row[field] = arr.ctypes.data
    for field, arr in ((B.R_QPOS, data.qpos), (B.R_QVEL, data.qvel), (B.R_XQUAT, data.xquat),
                       (B.R_SUBTREE_LINVEL, data.subtree_linvel), (B.R_ACT_FORCE, data.actuator_force), (B.R_CTRL, data.ctrl)):
        row[field] = arr.ctypes.data
    row[B.R_WARNING] = address(data) + warning_offset()
    row[B.R_NQ], row[B.R_NU] = data.qpos.shape[0], data.ctrl.shape[0]
    row[B.R_NBODY], row[B.R_NV] = data.xpos.shape[0], data.qfrc_passive.shape[0]
    row[B.R_NA], row[B.R_NUSERDATA] = data.act.shape[0], data.userdata.shape[0]
    row[B.R_NINTS], row[B.R_NSTATIC], row[B.R_NOUT] = ints.size, static.size, out.size
    if rates is not None:
        if act_dot.shape != rates.shape:
            raise ValueError("native.register: act_dot and rates must have one shape")
        row[B.R_ACT_DOT], row[B.R_RATES], row[B.R_NRATES] = act_dot.ctypes.data, rates.ctypes.data, rates.size
    with _lock:
        mine = np.nonzero(_REGISTRY[:, B.R_DATA] == address(data))[0]
        free = mine if mine.size else np.nonzero(_REGISTRY[:, B.R_DATA] == 0)[0]
        if not free.size:
            raise RuntimeError(f"native: more than {MAX_DATAS} MjData registered at once")
        slot = free[0]
        _REGISTRY[slot, B.R_DATA] = 0            # a cfunc running now skips the row while it changes
        _REGISTRY[slot, 1:] = row[1:]
        _REGISTRY[slot, B.R_DATA] = row[B.R_DATA]


def set_flight(data: mujoco.MjData, ints: np.ndarray, floats: np.ndarray, rows: np.ndarray,
               strips: np.ndarray, strip_t: np.ndarray) -> None:
    """Let the control cfunc fly the registered ``data`` (fwuav_mj.sim.flight_kernel): its
    int and float buffers, the recorder rows (capacity, WIDTH) and the strip
    samples (samples, N_STRIP_LOG, 2N) with their times (samples,), kept alive by the caller."""
    if ints.shape != (F.N_INTS,) or floats.shape != (F.N_FLOATS,) or ints.dtype != np.int64:
        raise ValueError("native.set_flight: the buffers of fwuav_mj.sim.flight_kernel")
    if rows.ndim != 2 or rows.shape[1] != F.ROW_WIDTH or not rows.flags.c_contiguous:
        raise ValueError("native.set_flight: rows must be contiguous (capacity, recorder.WIDTH)")
    if (strips.ndim != 3 or strips.shape[1] != B.N_STRIP_LOG or strip_t.shape != strips.shape[:1]
            or not (strips.flags.c_contiguous and strip_t.flags.c_contiguous)):
        raise ValueError("native.set_flight: strips must be contiguous (samples, N_STRIP_LOG, 2N), strip_t (samples,)")
    with _lock:
        slot = np.nonzero(_REGISTRY[:, B.R_DATA] == address(data))[0]
        if not slot.size:
            raise RuntimeError("native.set_flight: the data is not registered (install its callback first)")
        row = _REGISTRY[slot[0]]
        row[B.R_FINTS] = 0                      # the cfunc skips the flight while it changes
        row[B.R_FFLOATS], row[B.R_FROWS], row[B.R_NFROWS] = floats.ctypes.data, rows.ctypes.data, rows.shape[0]
        row[B.R_FSTRIPS], row[B.R_FSTRIP_T] = strips.ctypes.data, strip_t.ctypes.data
        row[B.R_NFSTRIPS], row[B.R_NSTATIONS] = strips.shape[0], strips.shape[2]
        row[B.R_FINTS] = ints.ctypes.data


def clear_flight(data: mujoco.MjData) -> None:
    """The control cfunc flies ``data`` no more (its aero callbacks stay)."""
    with _lock:
        for slot in np.nonzero(_REGISTRY[:, B.R_DATA] == address(data))[0]:
            _REGISTRY[slot, B.R_FINTS] = 0
            _REGISTRY[slot, B.R_FFLOATS:B.R_NSTATIONS + 1] = 0


def unregister(data: mujoco.MjData | int) -> None:
    """The cfuncs serve ``data`` (an MjData or its address) no more."""
    where = data if isinstance(data, int) else address(data)
    with _lock:
        for slot in np.nonzero(_REGISTRY[:, B.R_DATA] == where)[0]:
            _REGISTRY[slot, B.R_DATA] = 0
            _REGISTRY[slot, 1:] = 0


def clear() -> None:
    """Serve no data at all (a test's hygiene after a failure)."""
    with _lock:
        _REGISTRY[:, B.R_DATA] = 0
        _REGISTRY[:, 1:] = 0


def any_registered() -> bool:
    """Whether the cfuncs serve any data."""
    return bool(np.any(_REGISTRY[:, B.R_DATA] != 0))


def registered(data: mujoco.MjData) -> bool:
    """Whether the cfuncs serve ``data``."""
    return bool(np.any(_REGISTRY[:, B.R_DATA] == address(data)))


# MuJoCo's process-global callbacks this module installs: name -> (getter, setter)
_CALLBACKS = {"passive": (mujoco.get_mjcb_passive, mujoco.set_mjcb_passive),
              "act_dyn": (mujoco.get_mjcb_act_dyn, mujoco.set_mjcb_act_dyn),
              "control": (mujoco.get_mjcb_control, mujoco.set_mjcb_control)}


class ForeignCallbackError(RuntimeError):
    """Another (Python) passive, act_dyn or control callback is installed."""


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
