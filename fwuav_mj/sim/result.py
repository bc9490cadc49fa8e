"""Results of a free-flight run: its time series and its typed summary.

The recorder holds raw MuJoCo quantities; the reported ones (airspeed, AoA,
pitch, flight path, climb rate) come from fwuav_mj.sim.derived. Means in the
summary are over the last ``window_cycles`` flap cycles.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from fwuav_mj.sim import layout as L
from fwuav_mj.sim.derived import attitude_and_air_data, nose_up_pitch_rate, wrenches
from fwuav_mj.sim.recorder import SLICES

if TYPE_CHECKING:
    from fwuav_mj.sim.recorder import History, Recorder
    from fwuav_mj.sim.simulation import Simulation

STATUS_OK, STATUS_DIVERGED, STATUS_GROUND, STATUS_INTERRUPTED = "ok", "diverged", "ground", "interrupted"
STATUS_OFF_TARGET = "off-target"     # the autopilot saturated or lost a target (its message says which)


def _finite_or_none(x: object) -> float | list | None:
    """JSON-safe float: non-finite numbers become None (never NaN in a summary)."""
    if x is None:
        return None
    if isinstance(x, (list, tuple, np.ndarray)):
        return [_finite_or_none(v) for v in x]
    x = float(x)
    return x if math.isfinite(x) else None


@dataclass(frozen=True)
class FlightSummary:
    """The readable summary of a run (JSON-safe: None where undefined).

    Means (``mean_*``) are over the last window_s of the run. Units in the
    names; angles in degrees, pitch rate nose up +. to_dict() gives the keys
    of ``fwuav fly --summary-json`` and of a log's run_end metadata.
    """
    status: str
    message: str
    case: str | None = None
    duration_s: float | None = 0.0
    window_s: float | None = None
    mean_airspeed_mps: float | None = None
    mean_pitch_deg: float | None = None
    mean_aoa_deg: float | None = None
    mean_flight_path_deg: float | None = None
    mean_tail_angle_deg: float | None = None
    mean_climb_rate_mps: float | None = None
    mean_pitch_rate_degps: float | None = None
    altitude_change_m: float | None = None
    cg_start_m: list | None = None
    cg_end_m: list | None = None
    final_airspeed_mps: float | None = None
    final_pitch_deg: float | None = None
    wall_time_s: float | None = None
    realtime_factor: float | None = None
    # physical sanity over the whole run (every aero evaluation): the largest
    # section |c_l| and |effective AoA|, and the fraction of strip samples
    # past the section's static stall ([unsteady] of the vehicle file)
    max_section_cl: float | None = None
    max_effective_aoa_deg: float | None = None
    stalled_strip_fraction: float | None = None
    # within-cycle swings over the window, against the thesis' recorded
    # flight (Fig 5.20, pitch rate) and its body force (Fig 5.16): [min, max]
    pitch_rate_range_degps: list | None = None
    body_z_force_range_N: list | None = None

    def to_dict(self) -> dict:
        """The summary as a dict (a run with no samples has only status,
        message and duration_s, as its logs always had)."""
        if self.window_s is None and self.mean_airspeed_mps is None:
            return dict(status=self.status, message=self.message, duration_s=self.duration_s)
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_dict(cls, d: dict) -> FlightSummary:
        """A summary read back (a log's run_end); unknown keys are ignored."""
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in d.items() if k in names})

    def get(self, key: str, default: object = None) -> Any:
        """Dict-style access by field name (for tables that list keys)."""
        return getattr(self, key, default)


@dataclass
class FlightResult:
    """Time series of a run (arrays (n,) or (n, k)) and its end state.

    t_s; com_w_m (n, 3) whole-vehicle CG; com_vel_w_mps (n, 3);
    roll/pitch/yaw_rad; airspeed_mps; aoa_rad; sideslip_rad; flight_path_rad;
    climb_rate_mps; altitude_m; omega_b_radps (n, 3) (p, q, r in MuJoCo body
    axes: x nose, y left, z up; thesis q = -omega_y); tail_angle_rad (aero
    tail angle from the local flow); flap_angle_rad (n, 2); raw: the recorder
    array with columns of fwuav_mj.sim.recorder.CHANNELS.
    """
    t_s: np.ndarray
    com_w_m: np.ndarray
    com_vel_w_mps: np.ndarray
    roll_rad: np.ndarray
    pitch_rad: np.ndarray
    yaw_rad: np.ndarray
    airspeed_mps: np.ndarray
    aoa_rad: np.ndarray
    sideslip_rad: np.ndarray
    flight_path_rad: np.ndarray
    omega_b_radps: np.ndarray
    tail_angle_rad: np.ndarray | None
    flap_angle_rad: np.ndarray
    raw: np.ndarray
    status: str
    message: str
    freq_hz: float
    window_cycles: int
    wall_time_s: float
    config: dict = field(default_factory=dict)
    log_path: Path | None = None        # the run's MCAP log, if it was logged
    log_error: str | None = None        # why the log could not be finished, if so
    R_b_to_w: np.ndarray | None = field(default=None, repr=False)   # (n, 3, 3) fuselage attitude, body to world

    @property
    def climb_rate_mps(self) -> np.ndarray:
        return self.com_vel_w_mps[:, 2]

    @property
    def altitude_m(self) -> np.ndarray:
        return self.com_w_m[:, 2]

    @classmethod
    def from_recorder(cls, rec: Recorder, sim: Simulation, wall_time_s: float = 0.0,
                      history: History | None = None) -> FlightResult:
        """The result of ``sim``'s run from its recorder ``rec``. A long run
        (recorded in segments) keeps every k-th row of its earlier segments
        (``history``) and every row of its last one."""
        raw = rec.data[: rec.count]
        if history is not None:
            raw = np.concatenate([history.rows(), raw])
        elif not rec.owns_data:      # a logger's shared memory, which its next run reuses
            raw = raw.copy()
        # Keep only the finite prefix: a diverged run's last rows may be NaN.
        if not np.isfinite(raw).all():
            raw = raw[: int(np.argmin(np.all(np.isfinite(raw), axis=1)))]
        col = lambda name: raw[:, SLICES[name]]
        dv = attitude_and_air_data(raw)
        tail = None
        if sim.has_tail and sim.config.aero:
            tail = col("aero_scalars")[:, L.C_TAIL_ANGLE].copy()
        return cls(t_s=col("t_s")[:, 0].copy(), com_w_m=col("com_w_m").copy(),
                   com_vel_w_mps=col("com_vel_w_mps").copy(),
                   roll_rad=dv["roll_rad"], pitch_rad=dv["pitch_rad"], yaw_rad=dv["yaw_rad"],
                   airspeed_mps=dv["airspeed_mps"], aoa_rad=dv["aoa_rad"], sideslip_rad=dv["sideslip_rad"],
                   flight_path_rad=dv["flight_path_rad"], omega_b_radps=col("omega_b_radps").copy(),
                   tail_angle_rad=tail, flap_angle_rad=col("flap_angle_rad").copy(), raw=raw,
                   status=sim.status, message=sim.message, freq_hz=sim.config.freq_hz,
                   window_cycles=sim.config.window_cycles, wall_time_s=wall_time_s,
                   config=sim.config.to_dict(), R_b_to_w=dv["R_b_to_w"])

    def window(self) -> np.ndarray:
        """Boolean mask of the last window_cycles flap cycles of the run."""
        if self.t_s.size == 0:
            return np.zeros(0, bool)
        start = self.t_s[-1] - self.window_cycles / self.freq_hz
        return self.t_s >= start - 1e-12

    @cached_property
    def body_aero_force_N(self) -> np.ndarray:
        """All aerodynamic forces (wings, tail, fuselage) in the fuselage's
        body axes (n, 3), N: x nose, y left, z up."""
        R = self.R_b_to_w if self.R_b_to_w is not None else attitude_and_air_data(self.raw)["R_b_to_w"]
        f_w = wrenches(self.raw)[:, :, 0:3].sum(axis=1)
        return np.einsum("nji,nj->ni", R, f_w)

    def _section_extremes(self) -> dict:
        """The run's section extremes from the last step's running scalars."""
        last = self.raw[-1]
        sc = last[SLICES["aero_scalars"]]
        evals = sc[L.C_RUN_EVALS]
        return dict(max_section_cl=float(sc[L.C_RUN_MAX_CL]), max_effective_aoa_deg=math.degrees(sc[L.C_RUN_MAX_AE]),
                    stalled_strip_fraction=float(sc[L.C_RUN_STALLED_SUM] / evals) if evals > 0 else None)

    @cached_property
    def summary(self) -> FlightSummary:
        """The run's readable summary (FlightSummary)."""
        if self.t_s.size == 0:
            return FlightSummary(status=self.status, message=self.message, duration_s=0.0)
        w = self.window()
        mean = lambda a: float(np.mean(a[w]))
        q = nose_up_pitch_rate(self.raw)[w]
        fz = self.body_aero_force_N[w, 2]
        deg = math.degrees
        simulated = float(self.t_s[-1] - self.t_s[0])
        clean = lambda v: v if isinstance(v, str) or v is None else _finite_or_none(v)
        values = dict(
            duration_s=simulated,
            window_s=float(self.t_s[w][-1] - self.t_s[w][0]) if w.sum() > 1 else 0.0,
            mean_airspeed_mps=mean(self.airspeed_mps),
            mean_pitch_deg=deg(mean(self.pitch_rad)),
            mean_aoa_deg=deg(mean(self.aoa_rad)),
            mean_flight_path_deg=deg(mean(self.flight_path_rad)),
            mean_tail_angle_deg=deg(mean(self.tail_angle_rad)) if self.tail_angle_rad is not None else None,
            mean_climb_rate_mps=mean(self.climb_rate_mps),
            mean_pitch_rate_degps=deg(mean(nose_up_pitch_rate(self.raw))),
            altitude_change_m=float(self.altitude_m[-1] - self.altitude_m[0]),
            cg_start_m=self.com_w_m[0].tolist(),
            cg_end_m=self.com_w_m[-1].tolist(),
            final_airspeed_mps=float(self.airspeed_mps[-1]),
            final_pitch_deg=deg(float(self.pitch_rad[-1])),
            wall_time_s=self.wall_time_s,
            realtime_factor=simulated / self.wall_time_s if self.wall_time_s > 0 else None,
            **self._section_extremes(),
            pitch_rate_range_degps=[deg(float(q.min())), deg(float(q.max()))],
            body_z_force_range_N=[float(fz.min()), float(fz.max())],
        )
        return FlightSummary(status=self.status, message=self.message, case=self.config.get("case"),
                             **{k: clean(v) for k, v in values.items()})
