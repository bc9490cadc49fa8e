"""The flapping wing pair under the unsteady model (aero.unsteady), with the
strip states of a held-fixed evaluation.

The same geometry, lifting line, twist and flap law as aero.wing.WingPair;
the lifting line is built with the section polar's lift slope, and the
held-fixed samples integrate the lag and stall states in time (classic RK4
between samples, the loads frozen at each stage's time), so a held-fixed
cycle is the same model that MuJoCo integrates in free flight.
"""
from __future__ import annotations

import numpy as np

from aero.added_mass import added_mass_ratio
from aero.flow import held_fixed_strip_air_velocity
from aero.geometry import ChordLaw
from aero.kinematics import FlapKinematics
from aero.lag import LAG_WAKE, lag_coefficients
from aero.loads import twist_rate_at_stations
from aero.polar import MembranePolar
from aero.twist import TwistTable, downstroke_weight_rate
from aero.unsteady import (
    N_SCRATCH_ROWS,
    N_STATES,
    N_UNSTEADY,
    U_AM_FACTOR,
    U_MAX_ITER,
    U_TAU1,
    U_TAU2,
    U_TOL,
    rest_states,
    unsteady_strip_loads,
)
from aero.wake import N_FILTERS, WAKE_RANK, vortex_wake
from aero.wing import WingPair


class UnsteadyWingPair(WingPair):
    """Both wings under the unsteady model.

    polar: the section (aero.polar.MembranePolar); lag_kind: one of
    aero.unsteady.LAG_KINDS; stall_lag_tau1, stall_lag_tau2: Goman-Khrabrov
    time constants in units of c / (2V); tolerance: of the lifting line, on
    the section lift coefficient; max_iterations: its iteration cap;
    lifting_line: Prandtl's or Weissinger's (aero.lifting_line.LIFTING_LINES).
    """

    def __init__(self, chord_law: ChordLaw, kinematics: FlapKinematics, twist_table: TwistTable,
                 strips_per_wing: int, polar: MembranePolar, lag_kind: str, stall_lag_tau1: float,
                 stall_lag_tau2: float, tolerance: float, max_iterations: int, air_density_kgpm3: float,
                 wing_mass_kg: float, wing_cg_from_hinge_m: float, wing_radius_of_gyration_m: float,
                 lifting_line: str = "prandtl"):
        super().__init__(chord_law, kinematics, twist_table, strips_per_wing, polar.lift_slope_per_rad,
                         air_density_kgpm3, polar.cd0, wing_mass_kg, wing_cg_from_hinge_m,
                         wing_radius_of_gyration_m, lifting_line)
        self.polar = polar
        self.polar_vec = polar.as_array()
        area = float(np.sum(self.chord_m * self.width_m))          # both wings
        self.aspect_ratio = (2.0 * self.line.semi_span_m) ** 2 / area
        self.wake_v = np.zeros((N_FILTERS, 2, 0, WAKE_RANK))
        self.wake_ut = np.zeros((N_FILTERS, 2, WAKE_RANK, 0))
        lengths = None
        if lag_kind == "vortex-wake":   # the lifting line then solves with G' (aero.wake)
            lengths, self.wake_v, self.wake_ut, self.solve_halves, _ = self._vortex_wake()
        self.lag = lag_coefficients(lag_kind, self.aspect_ratio, lengths)
        self.solver = np.zeros(N_UNSTEADY)
        self.solver[U_TAU1], self.solver[U_TAU2] = stall_lag_tau1, stall_lag_tau2
        self.solver[U_TOL], self.solver[U_MAX_ITER] = tolerance, max_iterations
        # the strips' 3-D added mass (aero.added_mass), for the flap mode
        self.added_mass_factor = added_mass_ratio(chord_law.chord_of_y, chord_law.quarter_chord_x_of_y,
                                                  self.line.semi_span_m, "flap")
        self.solver[U_AM_FACTOR] = self.added_mass_factor
        n = self.n_stations
        self.states = np.zeros((N_STATES, n))
        self.correction = np.zeros(n)
        self._t = None
        self._scratch = np.zeros((N_SCRATCH_ROWS, n))
        self.iterations = 0

    @property
    def has_vortex_wake(self) -> bool:
        """Whether the wake lag is the vortex wake (its factors and G' in use)."""
        return bool(self.lag[LAG_WAKE] != 0.0)

    def _vortex_wake(self) -> tuple:
        """aero.wake.vortex_wake of this wing: filter lengths, C_m factors and G' blocks, fit residual."""
        law, edges = self.chord_law, self.strips.edges_m
        qc = law.quarter_chord_x_of_y(np.abs(self.line.y_m))
        return vortex_wake(edges, law.chord_of_y(edges), law.quarter_chord_x_of_y(edges), self.line.y_m,
                           self.chord_m, qc, self.line.G)

    def twist_rate_radps(self, t_s: float) -> np.ndarray:
        """d theta_gt / dt at the stations (2N,), rad/s: the exact time
        derivative of the interpolated, blended table."""
        k, tw = self.kinematics, self.twist_table
        phi, phi_dot, _ = k.state(t_s)
        phase = float(k.phase(t_s))
        w = float(tw.downstroke_weight(phase))
        w_rate = downstroke_weight_rate(phase, tw.top_phase, tw.bottom_phase, tw.blend_fraction) * k.freq_hz
        out = np.empty(self.n_stations)
        twist_rate_at_stations(float(phi), float(phi_dot), w, w_rate, self.phi_down, self.table_down, self.phi_up,
                               self.table_up, out)
        return out

    def evaluate_unsteady(self, u_x: np.ndarray, u_z: np.ndarray, twist_rad: np.ndarray,
                          pitch_rate_radps: np.ndarray, hddot_mps2: np.ndarray,
                          states: np.ndarray, flap_rate_radps: float = 0.0) -> dict[str, np.ndarray]:
        """Loads and state rates at given states (N_STATES, 2N) (aero.unsteady);
        the lifting line warm-starts from the last call. flap_rate_radps: each
        wing frame's rotation about its hinge, wing up + (the held-fixed
        frames: both wings' y outward, so "am_y" is the force outward along
        the span, N)."""
        n = self.n_stations
        out = {k: np.empty(n) for k in ("f_x", "f_z", "am_z", "am_y", "gamma", "alpha_i", "alpha_e", "speed",
                                        "alpha_qs", "section_cl")}
        out["rates"] = np.empty((N_STATES, n))
        c = np.ascontiguousarray
        spin = np.array([flap_rate_radps, 0.0, flap_rate_radps, 0.0])
        self.iterations = unsteady_strip_loads(
            c(u_x, dtype=float), c(u_z, dtype=float), c(twist_rad, dtype=float), c(pitch_rate_radps, dtype=float),
            c(hddot_mps2, dtype=float), spin, c(states), self.solve_halves, self.line.tilt_halves, self.wake_v,
            self.wake_ut, self.w_per_gamma,
            self.chord_m, self.width_m, self.rho, self.polar_vec, self.lag, self.solver, self.correction, out["f_x"],
            out["f_z"], out["am_z"], out["am_y"], out["gamma"], out["alpha_i"], out["alpha_e"], out["speed"], out["alpha_qs"],
            out["section_cl"], out["rates"], self._scratch)
        out["f_aero"] = np.column_stack([out["f_x"], out["f_z"]])
        out["f_am"] = np.column_stack([np.zeros(n), out["am_z"]])
        return out

    def _held(self, t_s: float, speed_mps: float, aoa_rad: float, states: np.ndarray) -> dict[str, np.ndarray]:
        phi, phi_dot, phi_ddot = self.kinematics.state(t_s)
        u_x, u_z = held_fixed_strip_air_velocity(speed_mps, aoa_rad, phi, phi_dot, self.span_y_m)
        # held fixed, the wing turns only about its hinge: the section pitches with its twist alone
        return self.evaluate_unsteady(u_x, u_z, self.twist_rad(t_s), self.twist_rate_radps(t_s),
                                      self.span_y_m * phi_ddot, states, float(phi_dot))

    def reset(self) -> None:
        """Start a new held-fixed history (the states are set at its first sample)."""
        self._t = None
        self.correction[:] = 0.0

    def settle(self, t_s: float, speed_mps: float, aoa_rad: float, passes: int = 20) -> None:
        """States at rest for the flow at t_s: the lag states at their held
        values and f at f_static (fixed-point passes)."""
        for _ in range(passes):
            out = self._held(t_s, speed_mps, aoa_rad, self.states)
            rest_states(out["alpha_qs"], out["alpha_e"], self.lag, self.polar_vec, self.states, out["gamma"])

    def held_loads(self, t_s: float, speed_mps: float, aoa_rad: float, substeps: int = 4) -> dict[str, np.ndarray]:
        """Loads at t_s with the body held; integrates the states from the
        previous sample (RK4, ``substeps`` steps), or settles them at the first."""
        if self._t is None:
            self.settle(t_s, speed_mps, aoa_rad)
        else:
            h = (t_s - self._t) / substeps
            t = self._t
            for _ in range(substeps):
                x = self.states
                k1 = self._held(t, speed_mps, aoa_rad, x)["rates"]
                k2 = self._held(t + h / 2, speed_mps, aoa_rad, x + h / 2 * k1)["rates"]
                k3 = self._held(t + h / 2, speed_mps, aoa_rad, x + h / 2 * k2)["rates"]
                k4 = self._held(t + h, speed_mps, aoa_rad, x + h * k3)["rates"]
                self.states = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
                t += h
        self._t = t_s
        return self._held(t_s, speed_mps, aoa_rad, self.states)
