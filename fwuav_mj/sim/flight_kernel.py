"""A flight's per-step work in native code: servo targets, the recorder row, the checks.

MuJoCo calls its control callback (fwuav_mj.sim.native) once a step, after
the positions, velocities, sensors and passive (aero) forces of the step's
state and before the actuation: exactly where the Python flight loop used
to record its row and set the servo targets. :func:`flight_step` does both
there, so a flight steps many steps in one ``mj_step(m, d, n)`` call with no
Python between them (fwuav_mj.sim.flight_loop):

1. the row of fwuav_mj.sim.recorder.CHANNELS at the data's time (com and
   its velocity, the fuselage pose and rates, the hinge angles, the aero
   kernel's scalars and wrenches, the actuator forces, the control terms),
   the actuator forces being the last actuation's, as the loop's were;
2. every CHECK_EVERY-th row, the run's stop checks (non-finite state or a
   MuJoCo bad-state warning, body rate or speed beyond the limits, the
   ground): a tripped check is kept (row, kind, rate, speed) and the data is
   disarmed, so that it records and drives nothing more;
3. the servo targets: the flap law phi_w, phi_w_dot of eq 3.1 on the flap
   clock of the aero kernel's parameters, the tail command on its ramp
   (fwuav_mj.sim.commands.Ramp, the same arithmetic) and the rudder command;
   the rigid model's wings are posed instead (qpos, qvel of the hinges).

The buffers' layout is defined here once: ``ints`` (int64, F_*) and
``floats`` (float64, G_*); :class:`FlightBuffers` fills them from a
Simulation. The subtree velocities are current in the callback because the
model carries a ``subtreelinvel`` sensor (fwuav_mj.sim.model), which makes
MuJoCo's sensor stage compute them. numba caches the functions; the cache
is dropped when a module they call or read constants from changes
(aero.numba_cache).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

import aero.kinematics
import aero.lag
import aero.unsteady
import aero.wake
from aero.kinematics import flap_state
from aero.numba_cache import drop_stale_cache
from aero.unsteady import N_STATES
from fwuav_mj.sim import autopilot, commands, index, recorder, section_kernel, unsteady_kernel, views
from fwuav_mj.sim import layout as L
from fwuav_mj.sim.autopilot import TAIL_TERM
from fwuav_mj.sim.autopilot import TERMS as CONTROL_TERMS
from fwuav_mj.sim.commands import COMMAND_RAMP_S
from fwuav_mj.sim.index import ACTUATOR_ORDER
from fwuav_mj.sim.recorder import WIDTH, write_row
from fwuav_mj.sim.section_kernel import capture_strips
from fwuav_mj.sim.unsteady_kernel import wake_factors
from fwuav_mj.sim.views import c_view

# the modules whose kernels this one calls or whose constants it reads (aero.numba_cache)
CACHE_DEPENDENCIES = (aero.kinematics, aero.lag, aero.unsteady, aero.wake, autopilot, commands, index, L, recorder,
                      section_kernel, unsteady_kernel, views)
drop_stale_cache(__file__, CACHE_DEPENDENCIES)

N_ACT = len(ACTUATOR_ORDER)
N_TERMS = len(CONTROL_TERMS)
ROW_WIDTH = WIDTH         # a recorder row's columns (fwuav_mj.sim.recorder.CHANNELS)
CHECK_EVERY = 10          # rows between stop checks (the Python loop's cadence)

# -- ints (int64) ---------------------------------------------------------------
F_ARMED = 0               # 1: record and drive at the next call; 0: do nothing
F_REARM = 1               # 1: stay armed after a call (mj_step's one call a step); 0: one call only (RK4)
F_RIGID = 2               # 1: pose the wings (the thesis' rigid model) instead of driving servos
F_FLAP_QPOS, F_FLAP_QVEL = 3, 5      # 2 each: left, right
F_TAIL_QPOS, F_FUS, F_OMEGA_ADR = 7, 8, 9   # tail hinge qpos (-1: none), fuselage body, its qvel[3:6] address
# N_ACT actuator ids in ACTUATOR_ORDER (-1: absent): flap left, its rate, flap right, its rate, tail, rudder;
# the servos the callback drives and the recorder's actuator_force columns
F_ACT_IDS = 10
F_ROW = F_ACT_IDS + N_ACT          # the run's index of the next row
F_COUNT = F_ROW + 1                # rows in the recorder's segment (Recorder.count)
F_CAPACITY = F_ROW + 2             # the segment's rows
F_TRIP_KIND = F_ROW + 3            # the check that tripped (TRIP_*; its row is the last one recorded)
F_WARN0 = F_ROW + 4                # MuJoCo's bad-state warnings counted before the run
F_TERMS_ON = F_ROW + 5             # 1: the autopilot's terms (the tail's on its ramp) in the row
F_LAST_ROW = F_ROW + 6             # the run's last row: recorded and checked, no servo targets after it
F_RECORD = F_ROW + 7               # 1: record and check each row (a run); 0: drive the servos only (advance)
F_STRIP_EVERY = F_ROW + 8          # a /wings/strips sample every this many rows (0: none)
F_STRIP_COUNT = F_ROW + 9          # samples in the segment's strip buffer
N_INTS = F_ROW + 10
TRIP_NONE, TRIP_NONFINITE, TRIP_LIMITS, TRIP_GROUND = 0, 1, 2, 3

# -- floats (float64) ------------------------------------------------------------
G_TAIL_START, G_TAIL_TARGET, G_TAIL_T0 = 0, 1, 2   # the tail command's ramp (Ramp.start, target, t0_s)
G_RUDDER, G_TAIL_FIXED = 3, 4      # rudder command, rad; the tail angle recorded without a tail joint
G_RATE_LIMIT, G_SPEED_LIMIT = 5, 6  # the divergence limits, rad/s, m/s
G_TRIP_RATE, G_TRIP_SPEED = 7, 8    # body rate and speed at a tripped check
G_TERMS = 9                        # N_TERMS control terms
G_FLAP = G_TERMS + N_TERMS         # scratch: the hinge angles and rates of the row
N_FLOATS = G_FLAP + 4


@njit(cache=True, inline="always")
def _ramp(f: np.ndarray, t: float) -> float:
    """The tail command at t (fwuav_mj.sim.commands.Ramp.at, same operations)."""
    if t - f[G_TAIL_T0] >= COMMAND_RAMP_S:
        return f[G_TAIL_TARGET]
    return f[G_TAIL_START] + (f[G_TAIL_TARGET] - f[G_TAIL_START]) * (t - f[G_TAIL_T0]) / COMMAND_RAMP_S


@njit(cache=True)
def set_servos(t: float, qpos: np.ndarray, qvel: np.ndarray, ctrl: np.ndarray, kernel_ints: np.ndarray,
               static: np.ndarray, ints: np.ndarray, floats: np.ndarray) -> None:
    """The servo targets at time t into ctrl, or the rigid model's posed
    hinges into qpos, qvel (module docstring, 3)."""
    prm = static[:L.N_PRM]
    nh = kernel_ints[L.H_N_HARM]
    phi, phi_dot, _ = flap_state(t - prm[L.P_FLAP_T0], prm[L.P_FOURIER:L.P_FOURIER + nh + 1],
                                 prm[L.P_FOURIER + nh + 1:L.P_FOURIER + 2 * nh + 1], prm[L.P_OMEGA],
                                 prm[L.P_FLAP_PHASE0])
    if ints[F_RIGID] != 0:
        for w in range(2):
            qpos[ints[F_FLAP_QPOS + w]] = phi
            qvel[ints[F_FLAP_QVEL + w]] = phi_dot
        return
    s = F_ACT_IDS                 # ACTUATOR_ORDER: the flap servos, then tail and rudder
    ctrl[ints[s]] = phi
    ctrl[ints[s + 2]] = phi
    ctrl[ints[s + 1]] = phi_dot
    ctrl[ints[s + 3]] = phi_dot
    if ints[s + 4] >= 0:
        ctrl[ints[s + 4]] = _ramp(floats, t)
    if ints[s + 5] >= 0:
        ctrl[ints[s + 5]] = floats[G_RUDDER]


@njit(cache=True)
def _check(qpos: np.ndarray, qvel: np.ndarray, com: np.ndarray, com_vel: np.ndarray, warnings: int,
           ints: np.ndarray, floats: np.ndarray) -> int:
    """The stop checks of one row (module docstring, 2): TRIP_*."""
    finite = True
    for k in range(qpos.shape[0]):
        finite = finite and math.isfinite(qpos[k])
    for k in range(qvel.shape[0]):
        finite = finite and math.isfinite(qvel[k])
    if warnings > ints[F_WARN0] or not finite:
        return TRIP_NONFINITE
    a = ints[F_OMEGA_ADR]
    rate = math.sqrt(qvel[a] * qvel[a] + qvel[a + 1] * qvel[a + 1] + qvel[a + 2] * qvel[a + 2])
    speed = math.sqrt(com_vel[0] * com_vel[0] + com_vel[1] * com_vel[1] + com_vel[2] * com_vel[2])
    if rate > floats[G_RATE_LIMIT] or speed > floats[G_SPEED_LIMIT]:
        floats[G_TRIP_RATE], floats[G_TRIP_SPEED] = rate, speed
        return TRIP_LIMITS
    if com[2] <= 0.0:
        return TRIP_GROUND
    return TRIP_NONE


@njit(cache=True)
def _strip_sample(t: float, act: np.ndarray, kernel_ints: np.ndarray, static: np.ndarray, out: np.ndarray,
                  sample: np.ndarray) -> None:
    """One /wings/strips sample (N_STRIP_LOG, 2N) from the aero kernel's station outputs (section_kernel)."""
    n = kernel_ints[L.H_N_STATIONS]
    stations = c_view(out, kernel_ints[L.H_ST], (L.N_ST, n))
    chord = c_view(static, kernel_ints[L.H_STAT], (L.N_STAT, n))[L.T_CHORD]
    a = kernel_ints[L.H_ACT]
    states = c_view(act, a, (N_STATES, n)) if a >= 0 else c_view(act, 0, (N_STATES, 0))
    wake_v, wake_ut = wake_factors(static, kernel_ints, n)
    capture_strips(sample, stations, chord, states, static[L.P_RHO], wake_v, wake_ut)


@njit(cache=True)
def _record_and_check(t: float, qpos: np.ndarray, qvel: np.ndarray, xpos: np.ndarray, xquat: np.ndarray,
                      subtree_com: np.ndarray, subtree_linvel: np.ndarray, actuator_force: np.ndarray, act: np.ndarray,
                      warnings: int, kernel_ints: np.ndarray, static: np.ndarray, out: np.ndarray, ints: np.ndarray,
                      floats: np.ndarray, rows: np.ndarray, strips: np.ndarray, strip_t: np.ndarray) -> bool:
    """The row at time t, its strip sample if due, and its check (module
    docstring, 1 and 2); False if the flight drives nothing more: a check
    tripped, the run's last row, or the segment full."""
    count = ints[F_COUNT]
    if count >= ints[F_CAPACITY]:      # never past the segment: the loop hands full segments on first
        return False
    fid = ints[F_FUS]
    a = ints[F_OMEGA_ADR]
    flap = floats[G_FLAP:G_FLAP + 4]
    for w in range(2):
        flap[w] = qpos[ints[F_FLAP_QPOS + w]]
        flap[2 + w] = qvel[ints[F_FLAP_QVEL + w]]
    tail_q = qpos[ints[F_TAIL_QPOS]] if ints[F_TAIL_QPOS] >= 0 else floats[G_TAIL_FIXED]
    terms = floats[G_TERMS:G_TERMS + N_TERMS]
    if ints[F_TERMS_ON] != 0:
        terms[TAIL_TERM] = _ramp(floats, t)
    sc = out[kernel_ints[L.H_SC]:kernel_ints[L.H_SC] + L.N_SC]
    wrench = c_view(out, 0, (L.N_WRENCH, L.WRENCH_WIDTH))   # views without reshape (fwuav_mj.sim.views)
    write_row(rows[count], t, subtree_com[fid], subtree_linvel[fid], xpos[fid], xquat[fid], qvel[a:a + 3],
              flap[0:2], flap[2:4], tail_q, sc, wrench, actuator_force, ints[F_ACT_IDS:F_ACT_IDS + N_ACT], terms)
    ints[F_COUNT] = count + 1
    row = ints[F_ROW]
    ints[F_ROW] = row + 1
    every, k = ints[F_STRIP_EVERY], ints[F_STRIP_COUNT]
    if every > 0 and row % every == 0 and k < strips.shape[0]:
        _strip_sample(t, act, kernel_ints, static, out, strips[k])
        strip_t[k] = t
        ints[F_STRIP_COUNT] = k + 1
    if row % CHECK_EVERY == 0:
        kind = _check(qpos, qvel, subtree_com[fid], subtree_linvel[fid], warnings, ints, floats)
        if kind != TRIP_NONE:
            ints[F_TRIP_KIND] = kind
            return False
    if row == ints[F_LAST_ROW]:
        return False
    return True


@njit(cache=True)
def flight_step(t: float, qpos: np.ndarray, qvel: np.ndarray, xpos: np.ndarray, xquat: np.ndarray,
                subtree_com: np.ndarray, subtree_linvel: np.ndarray, actuator_force: np.ndarray, ctrl: np.ndarray,
                act: np.ndarray, warnings: int, kernel_ints: np.ndarray, static: np.ndarray, out: np.ndarray,
                ints: np.ndarray, floats: np.ndarray, rows: np.ndarray, strips: np.ndarray, strip_t: np.ndarray) -> None:
    """One armed call of the control callback (module docstring): record the
    row at time t into rows[ints[F_COUNT]], check it, set the servos.
    MuJoCo arrays: qpos (nq,), qvel (nv,), xpos, subtree_com, subtree_linvel
    (nbody, 3), xquat (nbody, 4), actuator_force, ctrl (nu,); warnings: the
    bad-state warnings' count; act (na,): the activations (the unsteady
    states); kernel_ints, static, out: the aero kernel's buffers
    (fwuav_mj.sim.layout); ints, floats: this module's; rows: the recorder's
    segment (capacity, recorder.WIDTH); strips (samples, N_STRIP_LOG, 2N),
    strip_t (samples,): the /wings/strips samples and their times."""
    if ints[F_ARMED] == 0:
        return
    if ints[F_REARM] == 0:
        ints[F_ARMED] = 0
    if ints[F_RECORD] != 0 and not _record_and_check(t, qpos, qvel, xpos, xquat, subtree_com, subtree_linvel,
                                                     actuator_force, act, warnings, kernel_ints, static, out, ints,
                                                     floats, rows, strips, strip_t):
        ints[F_ARMED] = 0
        return
    set_servos(t, qpos, qvel, ctrl, kernel_ints, static, ints, floats)


class FlightBuffers:
    """The int and float buffers of one Simulation's flights (module docstring).

    Built once with the simulation (ids from its index); :meth:`start`
    readies them for a run, :meth:`set_commands` follows the tail's ramp and
    the rudder command, :meth:`arm` lets the next callback record and drive.
    ``count`` is a view of the recorder's row count (Recorder's counter).
    """

    def __init__(self, sim: object) -> None:
        ix = sim.index
        self.ints = np.zeros(N_INTS, dtype=np.int64)
        self.floats = np.zeros(N_FLOATS)
        self.no_rows = np.zeros((1, ROW_WIDTH))      # the rows while only driving (start_driving)
        self.no_strips = np.zeros((0, L.N_STRIP_LOG, sim.wing.n_stations)), np.zeros(0)   # no strip samples
        i = self.ints
        i[F_RIGID] = 1 if sim.rigid else 0
        i[F_FLAP_QPOS:F_FLAP_QPOS + 2], i[F_FLAP_QVEL:F_FLAP_QVEL + 2] = ix.flap_qpos, ix.flap_qvel
        i[F_TAIL_QPOS] = ix.tail_qpos if ix.tail_qpos is not None else -1
        i[F_FUS], i[F_OMEGA_ADR] = ix.fuselage, ix.angular_velocity().start
        i[F_ACT_IDS:F_ACT_IDS + N_ACT] = sim.index.actuator_ids()
        self.count = i[F_COUNT:F_COUNT + 1]

    def start(self, sim: object, n_steps: int, capacity: int, warnings_before: int, one_call_a_step: bool,
              rate_limit_radps: float, speed_limit_mps: float) -> None:
        """Ready for a run of ``sim`` of n_steps steps (rows 0 .. n_steps) into
        a recorder segment of ``capacity`` rows: row 0 next, no check tripped, the commands and control terms as
        they stand. one_call_a_step: MuJoCo calls the control callback once a
        step (mj_step1, or mj_step's forward pass), else only armed calls act
        (RK4 calls it at each stage too)."""
        i, f = self.ints, self.floats
        i[F_ARMED], i[F_REARM], i[F_RECORD] = 0, 1 if one_call_a_step else 0, 1
        i[F_ROW] = i[F_COUNT] = i[F_STRIP_COUNT] = i[F_STRIP_EVERY] = 0
        i[F_LAST_ROW] = n_steps
        i[F_CAPACITY] = capacity
        i[F_TRIP_KIND] = TRIP_NONE
        i[F_WARN0] = warnings_before
        i[F_TERMS_ON] = 1 if sim.controller is not None else 0
        f[G_TAIL_FIXED] = sim.tail_setting_rad if sim.has_tail else 0.0
        f[G_RATE_LIMIT], f[G_SPEED_LIMIT] = rate_limit_radps, speed_limit_mps
        f[G_TERMS:G_TERMS + N_TERMS] = sim.controller.terms if sim.controller is not None else 0.0

    def start_driving(self) -> None:
        """Ready to set the servo targets at every step and record nothing
        (Simulation.advance: MuJoCo's one control call a step, armed)."""
        i = self.ints
        i[F_ARMED], i[F_REARM], i[F_RECORD] = 1, 1, 0

    def set_commands(self, tail_start_rad: float, tail_target_rad: float, tail_t0_s: float, rudder_rad: float) -> None:
        """The tail command's ramp (Ramp.start, .target, .t0_s) and the rudder command, rad."""
        f = self.floats
        f[G_TAIL_START], f[G_TAIL_TARGET], f[G_TAIL_T0], f[G_RUDDER] = tail_start_rad, tail_target_rad, tail_t0_s, rudder_rad

    def sample_strips(self, every: int) -> None:
        """Take a /wings/strips sample every ``every`` rows (0: none) into the strips given to native.set_flight."""
        self.ints[F_STRIP_EVERY] = every

    @property
    def strip_samples(self) -> int:
        """Strip samples taken in the segment."""
        return int(self.ints[F_STRIP_COUNT])

    def restart_strips(self) -> None:
        """The next sample goes to strips[0] (a new segment)."""
        self.ints[F_STRIP_COUNT] = 0

    def set_terms(self, terms: np.ndarray) -> None:
        """The control terms the next rows record (the autopilot's)."""
        self.floats[G_TERMS:G_TERMS + N_TERMS] = terms

    def arm(self) -> None:
        """Let the next control callback record and drive."""
        self.ints[F_ARMED] = 1

    @property
    def trip_kind(self) -> int:
        """TRIP_* of the run's tripped check (TRIP_NONE if none); its row is the last one recorded."""
        return int(self.ints[F_TRIP_KIND])

    @property
    def trip_rate_speed(self) -> tuple[float, float]:
        """Body rate (rad/s) and speed (m/s) at a TRIP_LIMITS check."""
        return float(self.floats[G_TRIP_RATE]), float(self.floats[G_TRIP_SPEED])
