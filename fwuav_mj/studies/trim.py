"""Periodic trim and Floquet stability of the free-flight model.

A flapping vehicle's trim is a periodic orbit. Sampled once per flap cycle
(at phase 0, the top of the stroke), the longitudinal state
x = (V [m/s], alpha [rad], q [rad/s], theta [rad]) maps to the next cycle's,
x' = P(x); position and altitude are left free (they do not feed back). A
trim is a fixed point P(x*) = x*, found by Newton's method on P(x) - x with
a finite-difference Jacobian (shooting over one cycle). The Jacobian of P at
x* is the monodromy matrix; its eigenvalues are the Floquet multipliers:
|mu| < 1 for every multiplier means the orbit is stable. A multiplier
mu = |mu| e^{i phi} per cycle of period T corresponds to a continuous mode
with time constant -T / ln|mu| and, for complex pairs, period 2 pi T / |phi|.
The slow pair (largest |mu|) is the phugoid, the fast one the short period.

State conventions: V and alpha of the whole-vehicle centre of mass's
velocity (fwuav_mj.sim.frames), q the fuselage's nose-up pitch rate, theta its
pitch. Each shooting sets the wings on the flap law at phase 0.

With the unsteady aerodynamic model the state also holds its 3 x 2N lag and
stall states (MuJoCo activations): the orbit is periodic in them too and the
monodromy matrix is (4 + 3 x 2N) square. Its lifting line is then solved to
TRIM_LIFTING_LINE_TOLERANCE, so that the one-cycle map is smooth enough for
finite differences. Modes are labelled by their eigenvectors: those whose
body part (V, alpha, q, theta, scaled by FD_STEPS) outweighs its largest aero
state (lag angles scaled as alpha, attached fractions as their change for
that alpha near stall) are the phugoid (slowest pair) and short period; the
others are aerodynamic lag modes.
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np

from aero.polar import PL_A0
from aero.unsteady_wing import UnsteadyWingPair
from fwuav_mj.sim.config import FlightConfig
from fwuav_mj.sim.derived import flap_power, mass_model
from fwuav_mj.sim.frames import air_data, euler_from_rotation, rotation_from_quat
from fwuav_mj.sim.simulation import Simulation
from fwuav_mj.vehicle import Vehicle

STATE_NAMES = ("airspeed_mps", "aoa_rad", "q_radps", "pitch_rad")
LATERAL_NAMES = ("sideslip_rad", "roll_rate_radps", "yaw_rate_radps", "roll_rad")
# Newton tolerance and finite-difference steps per state (m/s, rad, rad/s, rad).
FD_STEPS = np.array([1e-4, 1e-5, 1e-4, 1e-5])
LATERAL_FD_STEPS = np.array([1e-5, 1e-4, 1e-4, 1e-5])
# heading and altitude feed back into nothing (no wind field, constant density): multipliers exactly 1
NEUTRAL_MODES = ("heading (neutral)", "altitude (neutral)")
AERO_FD_STEP = 1e-6          # the aero states: lag angles (rad) or circulations (m^2/s), attached fractions (-)
TRIM_LIFTING_LINE_TOLERANCE, TRIM_LIFTING_LINE_ITERATIONS = 1e-10, 60


@dataclass
class TrimResult:
    state: np.ndarray               # x* = (V, alpha, q, theta[, aero states])
    residual: float                 # max |P(x*) - x*| scaled by FD_STEPS units
    iterations: int
    monodromy: np.ndarray           # (n, n), n = 4 (+ 3 x 2N aero states)
    multipliers: np.ndarray         # (n,) complex
    means: dict                     # cycle means at the trim
    modes: list = field(default_factory=list)
    freq_hz: float = 0.0
    converged: bool = True
    n_body: int = 4                 # body states in ``state``: 4 longitudinal, 8 with the lateral ones

    @property
    def stable(self) -> bool | None:
        """All |mu| < 1; None when Newton did not converge (no orbit, no verdict)."""
        if not self.converged:
            return None
        return bool(np.all(np.abs(self.multipliers) < 1.0))

    def to_dict(self) -> dict:
        return dict(freq_hz=self.freq_hz, converged=self.converged, residual=self.residual,
                    iterations=self.iterations,
                    trim_state=dict(zip((STATE_NAMES + LATERAL_NAMES)[:self.n_body], map(float, self.state))),
                    aero_states=int(self.state.size - self.n_body),
                    **self.means,
                    floquet_multipliers=[[float(m.real), float(m.imag)] for m in self.multipliers],
                    stable=self.stable, modes=self.modes)


class CycleMap:
    """The one-cycle map P of a vehicle configuration (one Simulation, reused)."""

    def __init__(self, vehicle: Vehicle, config: FlightConfig, lateral: bool = True) -> None:
        self.vehicle = vehicle
        self.sim = Simulation(vehicle, config)
        self._spares: list[CycleMap] = []          # copies for threaded Jacobians
        self.n_body = 8 if lateral else 4        # (V, alpha, q, theta[, beta, p, r, phi])
        self.period_s = 1.0 / config.freq_hz
        self.steps = int(round(self.period_s / config.dt_s))
        if abs(self.steps * config.dt_s - self.period_s) > 1e-9 * self.period_s:
            raise ValueError("CycleMap: dt must divide the flap period (see exact_dt)")
        self.evaluations = 0
        self.aero = self.sim.callback.aero_state_slice     # the aero states in d.act (empty: thesis model)
        self.size = self.n_body + (self.aero.stop - self.aero.start)

    def fd_steps(self, scale: float = 1.0) -> np.ndarray:
        """Finite-difference steps of every state."""
        lateral = LATERAL_FD_STEPS if self.n_body == 8 else np.zeros(0)
        return np.concatenate([FD_STEPS, lateral, np.full(self.size - self.n_body, AERO_FD_STEP)]) * scale

    def lag_per_alpha(self) -> np.ndarray | None:
        """Each strip's lag state per radian of angle of attack (mode_classes):
        None for lag angles; for the vortex wake's circulations the attached
        section's dGamma/dalpha = 0.5 V c a0 at the case's airspeed."""
        wing = self.sim.wing
        if not (isinstance(wing, UnsteadyWingPair) and wing.has_vortex_wake):
            return None
        return 0.5 * self.sim.config.speed_mps * wing.chord_m * wing.polar_vec[PL_A0]

    def rest_state(self, x_body: Sequence[float] | np.ndarray) -> np.ndarray:
        """The full state for the body state with the aero states at rest."""
        self.set_state(np.concatenate([x_body, np.zeros(self.size - self.n_body)]), settle=True)
        return np.concatenate([x_body, self.sim.data.act[self.aero]])

    def set_state(self, x: Sequence[float] | np.ndarray, settle: bool = False) -> None:
        """Start of a cycle at t = 0 with state x (see module docstring); the
        aero states from x, or at rest for the flow (settle)."""
        V, alpha, q, theta = (float(v) for v in x[:4])
        lateral = tuple(float(v) for v in x[4:8]) if self.n_body == 8 else None
        self.sim.set_state(airspeed_mps=V, aoa_rad=alpha, pitch_rad=theta, pitch_rate_radps=q, lateral=lateral)
        if self.size > self.n_body and not settle:
            self.sim.data.act[self.aero] = x[self.n_body:]
            mujoco.mj_forward(self.sim.model, self.sim.data)

    def measure(self) -> np.ndarray:
        sim = self.sim
        m, d = sim.model, sim.data
        mujoco.mj_forward(m, d)        # the subtree velocities too (the model's subtreelinvel sensor)
        R = rotation_from_quat(d.xquat[sim.index.fuselage])
        a = air_data(d.subtree_linvel[sim.index.fuselage], R)
        roll, pitch, _ = euler_from_rotation(R)
        w = d.qvel[sim.index.angular_velocity()]          # body: p = w_x, q = -w_y, r = -w_z (y left, z up)
        body = [a["airspeed_mps"], a["aoa_rad"], -w[1], pitch]
        if self.n_body == 8:
            body += [a["sideslip_rad"], w[0], -w[2], roll]
        return np.concatenate([body, d.act[self.aero]])

    def __call__(self, x: np.ndarray) -> np.ndarray:
        self.set_state(x)
        self.sim.advance(self.steps)
        self.sim.data.time = 0.0   # next cycle starts at phase 0 again
        self.evaluations += 1
        return self.measure()

    def jacobian(self, x: np.ndarray, steps: Sequence[float] | np.ndarray | None = None,
                 threads: int = 1) -> np.ndarray:
        """Central finite differences of P at x; the columns on ``threads``
        threads, each with a copy of this map (built once; P(x) depends on x
        alone, so the result does not depend on the threads)."""
        steps = self.fd_steps() if steps is None else steps
        n = self.size
        J = np.empty((n, n))
        maps = [self] + self._copies(min(threads, n) - 1)

        def columns(k: int) -> None:
            cmap = maps[k]
            for j in range(k, n, len(maps)):
                e = np.zeros(n)
                e[j] = steps[j]
                J[:, j] = (cmap(x + e) - cmap(x - e)) / (2 * steps[j])

        if len(maps) == 1:
            columns(0)
            return J
        from fwuav_mj.studies.parallel import thread_map
        for cmap in maps[1:]:
            cmap.sim.callback.install()
        try:
            thread_map(columns, [(k,) for k in range(len(maps))], len(maps))
        finally:
            for cmap in maps[1:]:
                cmap.sim.callback.remove()
                self.evaluations += cmap.evaluations
                cmap.evaluations = 0
        return J

    def _copies(self, count: int) -> list[CycleMap]:
        """``count`` more maps of the same vehicle and configuration (kept for the next Jacobians)."""
        while len(self._spares) < count:
            self._spares.append(CycleMap(self.vehicle, self.sim.config, self.n_body == 8))
        return self._spares[:count]

    def cycle_means(self, x: Sequence[float] | np.ndarray) -> dict:
        """Means over one cycle from x: V, alpha, theta, gamma, climb rate, tail angle, power."""
        sim = self.sim
        self.set_state(x)
        res = sim.run(progress=False, duration_s=self.steps * sim.config.dt_s)
        rows = res.raw[:-1]                      # one full cycle: steps samples
        power_W = flap_power(rows, mass_model(sim)).sum(axis=1)
        n = rows.shape[0]
        deg = math.degrees
        return dict(
            mean_airspeed_mps=float(res.airspeed_mps[:n].mean()),
            mean_aoa_deg=deg(float(res.aoa_rad[:n].mean())),
            mean_pitch_deg=deg(float(res.pitch_rad[:n].mean())),
            mean_flight_path_deg=deg(float(res.flight_path_rad[:n].mean())),
            mean_climb_rate_mps=float(res.climb_rate_mps[:n].mean()),
            mean_tail_angle_deg=(deg(float(res.tail_angle_rad[:n].mean())) if res.tail_angle_rad is not None
                                 else None),
            mean_power_W=float(power_W.mean()))


def exact_dt(freq_hz: float, dt_s: float) -> float:
    """The timestep nearest dt_s that divides the flap period exactly, so that
    every shooting cycle ends at the same flap phase as it began."""
    return 1.0 / (freq_hz * max(1, round(1.0 / (freq_hz * dt_s))))


def label_modes(multipliers: np.ndarray, period_s: float, classes: Sequence[str] | None = None) -> list[dict]:
    """Name the Floquet modes by their class (``classes``: "longitudinal",
    "lateral" or "aero" per mode, from its eigenvector; all longitudinal
    without): longitudinal, the slowest pair phugoid and the others short
    period; lateral, an oscillatory pair Dutch roll, the slowest real mode
    spiral and the fastest roll subsidence; aero, aero lag."""
    mus = list(multipliers)
    classes = ["longitudinal"] * len(mus) if classes is None else list(classes)
    order = sorted(range(len(mus)), key=lambda i: -abs(mus[i]))
    lateral_real = [i for i in order if classes[i] == "lateral" and abs(mus[i].imag) <= 1e-12]
    out = []
    longitudinal_rank = 0
    for i in order:
        mu = mus[i]
        mag = abs(mu)
        ang = math.atan2(mu.imag, mu.real)
        if classes[i] == "longitudinal":
            label = "phugoid" if longitudinal_rank < 2 else "short period"
            longitudinal_rank += 1
        elif classes[i] == "lateral":
            if abs(mu.imag) > 1e-12:
                label = "Dutch roll"
            elif i == lateral_real[0]:
                label = "spiral"
            elif i == lateral_real[-1]:
                label = "roll subsidence"
            else:
                label = "lateral"
        else:
            label = "aero lag"
        mode = dict(multiplier=[float(mu.real), float(mu.imag)], modulus=float(mag), label=label)
        mode["time_constant_s"] = float(-period_s / math.log(mag)) if 0.0 < mag and mag != 1.0 else None
        mode["period_s"] = float(2 * math.pi * period_s / abs(ang)) if abs(mu.imag) > 1e-12 else None
        mode["kind"] = "oscillatory" if abs(mu.imag) > 1e-12 else ("real" if mu.real > 0 else "flip")
        out.append(mode)
    return out


def mode_classes(vecs: np.ndarray, n_body: int, lag_per_alpha: np.ndarray | None = None) -> list[str]:
    """The class of each eigenvector (columns of vecs): which part outweighs
    the others, each state in units of a typical change: the body's FD
    steps; a lag state as its change for that alpha (lag_per_alpha (2N,),
    per rad: 1 for a lag angle, the default; dGamma/dalpha for the vortex
    wake's circulations); an attached fraction as its change for that alpha
    near stall (f falls by ~1 over ~0.05 rad)."""
    n = (vecs.shape[0] - n_body) // 3
    lateral = LATERAL_FD_STEPS if n_body == 8 else np.zeros(0)
    lag = np.ones(n) if lag_per_alpha is None else np.asarray(lag_per_alpha, dtype=float)
    scale = np.concatenate([FD_STEPS, lateral, np.tile(lag * FD_STEPS[1], 2), np.full(n, 20.0 * FD_STEPS[1])])
    w = np.abs(vecs) / scale[:, None]
    weights = np.vstack([np.linalg.norm(w[:4], axis=0),
                         np.linalg.norm(w[4:n_body], axis=0) if n_body > 4 else np.zeros(w.shape[1]),
                         w[n_body:].max(axis=0) if n else np.zeros(w.shape[1])])
    return [("longitudinal", "lateral", "aero")[k] for k in np.argmax(weights, axis=0)]


def smooth_map_vehicle(vehicle: Vehicle) -> Vehicle:
    """The vehicle whose one-cycle map is smooth enough for finite
    differences: the unsteady model's lifting line solved to
    TRIM_LIFTING_LINE_TOLERANCE (module docstring); the thesis model as it is."""
    if vehicle.aero_model != "unsteady":
        return vehicle
    return dataclasses.replace(vehicle, unsteady=dataclasses.replace(
        vehicle.unsteady, lifting_line_tolerance=TRIM_LIFTING_LINE_TOLERANCE,
        lifting_line_max_iterations=TRIM_LIFTING_LINE_ITERATIONS))


def find_trim(vehicle: Vehicle, freq_hz: float, tail_pitch_deg: float | None = None, inertia: str = "multibody",
              dt_s: float = 1e-3, x0: np.ndarray | None = None, tol: float = 1e-9, max_iter: int = 30,
              fd_scale: float = 1.0, case: str = "trim-3hz", log: Callable[[str], object] | None = None,
              lateral: bool = True, with_fin: bool = True, threads: int = 1) -> TrimResult:
    """Periodic trim at freq_hz by Newton shooting (module docstring), with the
    timestep nearest dt_s that divides the flap period.

    x0: starting state; default the thesis' initial conditions of the case
    (V0, alpha0 = theta0, q = 0). tol: on the max abs residual of P(x) - x.
    fd_scale scales FD_STEPS (for checks of the multipliers' sensitivity).
    lateral: the full state (the lateral states too; False: longitudinal
    only, as the thesis). with_fin: the fin and fuselage side force.
    threads: the finite-difference Jacobians' columns on that many threads
    (the same result for any number).
    """
    vehicle = smooth_map_vehicle(vehicle)
    cfg = FlightConfig.from_case(vehicle, case, freq_hz=freq_hz, tail_pitch_deg=tail_pitch_deg, inertia=inertia,
                                 dt_s=exact_dt(freq_hz, dt_s), duration_s=1.0, with_fin=with_fin, autopilot=False)
    cmap = CycleMap(vehicle, cfg, lateral)
    if x0 is None:
        x0 = np.array([cfg.speed_mps, math.radians(cfg.aoa_deg), 0.0, math.radians(cfg.initial_pitch_deg)])
    x = np.asarray(x0, dtype=float)
    steps = cmap.fd_steps(fd_scale)
    converged = False
    with cmap.sim:
        if x.size < cmap.n_body:            # a longitudinal start: wings level, no sideslip
            x = np.concatenate([x, np.zeros(cmap.n_body - x.size)])
        if x.size < cmap.size:
            x = cmap.rest_state(x)
        it = 0
        for it in range(1, max_iter + 1):
            r = cmap(x) - x
            res = float(np.max(np.abs(r)))
            if log:
                log(f"newton {it}: residual {res:.3e}, V {x[0]:.4f} m/s, alpha {math.degrees(x[1]):.3f} deg, "
                    f"q {x[2]:.4f} rad/s, theta {math.degrees(x[3]):.3f} deg")
            if res < tol:
                converged = True
                break
            J = cmap.jacobian(x, steps, threads)
            dx = np.linalg.solve(J - np.eye(cmap.size), -r)
            # damp large steps far from the orbit (the first cycles from the thesis start)
            limit = np.concatenate([[1.0, 0.1, 1.0, 0.1], [0.1, 1.0, 1.0, 0.1][:cmap.n_body - 4],
                                    np.full(cmap.size - cmap.n_body, 0.1)])
            scale = min(1.0, float(np.min(limit / np.maximum(np.abs(dx), 1e-300))))
            x = x + scale * dx
        residual = float(np.max(np.abs(cmap(x) - x)))
        M = cmap.jacobian(x, steps, threads)
        means = cmap.cycle_means(x)
    if cmap.size == 4:
        mus, classes = np.linalg.eigvals(M), None
    else:
        mus, vecs = np.linalg.eig(M)
        classes = mode_classes(vecs, cmap.n_body, cmap.lag_per_alpha())
    modes = label_modes(mus, cmap.period_s, classes)
    if cmap.n_body == 8:
        modes += [dict(multiplier=[1.0, 0.0], modulus=1.0, label=name, time_constant_s=None, period_s=None,
                       kind="neutral") for name in NEUTRAL_MODES]
    return TrimResult(state=x, residual=residual, iterations=it, monodromy=M, multipliers=mus, means=means,
                      modes=modes, freq_hz=freq_hz, converged=converged, n_body=cmap.n_body)
