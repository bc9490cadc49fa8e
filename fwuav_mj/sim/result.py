"""Results of a free-flight run: derived time series and the summary.

The recorder holds raw MuJoCo quantities; everything reported (airspeed, AoA,
pitch, flight path, climb rate) is derived here, vectorised, through
fwuav_mj.sim.frames. Means are over the last ``window_cycles`` flap cycles.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from fwuav_mj.sim import kernel as K
from fwuav_mj.sim.frames import air_data_batch, eulers_from_rotations, rotations_from_quats
from fwuav_mj.sim.recorder import SLICES


def derive(raw: np.ndarray) -> dict:
    """Reported quantities of recorder rows (n, WIDTH), vectorised.

    Returns arrays (n,) unless noted: R_b_to_w (n, 3, 3), roll/pitch/yaw_rad,
    airspeed_mps, aoa_rad, sideslip_rad, flight_path_rad, vel_b_mps (n, 3).
    """
    R = rotations_from_quats(raw[:, SLICES["quat_wxyz"]])
    roll, pitch, yaw = eulers_from_rotations(R)
    air = air_data_batch(raw[:, SLICES["com_vel_w_mps"]], R)
    return dict(R_b_to_w=R, roll_rad=roll, pitch_rad=pitch, yaw_rad=yaw, **air)


def _finite_or_none(x):
    """JSON-safe float: non-finite numbers become None (never NaN in a summary)."""
    if x is None:
        return None
    if isinstance(x, (list, tuple, np.ndarray)):
        return [_finite_or_none(v) for v in x]
    x = float(x)
    return x if math.isfinite(x) else None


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

    @property
    def climb_rate_mps(self):
        return self.com_vel_w_mps[:, 2]

    @property
    def altitude_m(self):
        return self.com_w_m[:, 2]

    @classmethod
    def from_recorder(cls, rec, sim, wall_time_s: float = 0.0) -> "FlightResult":
        raw = rec.data[: rec.count].copy()
        # Keep only the finite prefix: a diverged run's last rows may be NaN.
        finite = np.all(np.isfinite(raw), axis=1)
        if not finite.all():
            raw = raw[: int(np.argmin(finite))]
        col = lambda name: raw[:, SLICES[name]]
        dv = derive(raw)
        tail = None
        if sim.has_tail and sim.config.aero:
            tail = col("aero_scalars")[:, K.C_TAIL_ANGLE].copy()
        return cls(t_s=col("t_s")[:, 0].copy(), com_w_m=col("com_w_m").copy(),
                   com_vel_w_mps=col("com_vel_w_mps").copy(),
                   roll_rad=dv["roll_rad"], pitch_rad=dv["pitch_rad"], yaw_rad=dv["yaw_rad"],
                   airspeed_mps=dv["airspeed_mps"], aoa_rad=dv["aoa_rad"], sideslip_rad=dv["sideslip_rad"],
                   flight_path_rad=dv["flight_path_rad"], omega_b_radps=col("omega_b_radps").copy(),
                   tail_angle_rad=tail, flap_angle_rad=col("flap_angle_rad").copy(), raw=raw,
                   status=sim.status, message=sim.message, freq_hz=sim.config.freq_hz,
                   window_cycles=sim.config.window_cycles, wall_time_s=wall_time_s,
                   config=sim.config.to_dict())

    def window(self) -> np.ndarray:
        """Boolean mask of the last window_cycles flap cycles of the run."""
        if self.t_s.size == 0:
            return np.zeros(0, bool)
        start = self.t_s[-1] - self.window_cycles / self.freq_hz
        return self.t_s >= start - 1e-12

    def summary(self) -> dict:
        """The run's readable summary (JSON-safe: no NaN, None where undefined)."""
        if self.t_s.size == 0:
            return dict(status=self.status, message=self.message, duration_s=0.0)
        w = self.window()
        mean = lambda a: float(np.mean(a[w]))
        deg = math.degrees
        simulated = float(self.t_s[-1] - self.t_s[0])
        out = dict(
            status=self.status,
            message=self.message,
            case=self.config.get("case"),
            duration_s=simulated,
            window_s=float(self.t_s[w][-1] - self.t_s[w][0]) if w.sum() > 1 else 0.0,
            mean_airspeed_mps=mean(self.airspeed_mps),
            mean_pitch_deg=deg(mean(self.pitch_rad)),
            mean_aoa_deg=deg(mean(self.aoa_rad)),
            mean_flight_path_deg=deg(mean(self.flight_path_rad)),
            mean_tail_angle_deg=deg(mean(self.tail_angle_rad)) if self.tail_angle_rad is not None else None,
            mean_climb_rate_mps=mean(self.climb_rate_mps),
            mean_pitch_rate_degps=deg(mean(-self.omega_b_radps[:, 1])),
            altitude_change_m=float(self.altitude_m[-1] - self.altitude_m[0]),
            cg_start_m=self.com_w_m[0].tolist(),
            cg_end_m=self.com_w_m[-1].tolist(),
            final_airspeed_mps=float(self.airspeed_mps[-1]),
            final_pitch_deg=deg(float(self.pitch_rad[-1])),
            wall_time_s=self.wall_time_s,
            realtime_factor=simulated / self.wall_time_s if self.wall_time_s > 0 else None,
        )
        return {k: _finite_or_none(v) if isinstance(v, (float, int, list, np.ndarray)) and not isinstance(v, bool)
                else v for k, v in out.items()}
