"""The flapping wing pair, ready to evaluate: geometry, lifting line, twist
and kinematics, built once.

Used by the held-fixed evaluation (aero.held_fixed) and by the MuJoCo passive
callback, so that both run exactly the same aerodynamics.
"""
from __future__ import annotations

import numpy as np

from aero import loads
from aero.flow import held_fixed_strip_air_velocity
from aero.geometry import ChordLaw
from aero.kinematics import FlapKinematics
from aero.lifting_line import LIFTING_LINES, LiftingLine, WeissingerLine
from aero.twist import TwistTable


class WingPair:
    """Both wings as one lifting line, with twist and flap law.

    Stations: the lifting line's 2N stations (left wing tip->root, then right
    wing root->tip). ``span_y_m`` (2N,) is each station's distance from its
    wing root (>= 0); ``side`` (2N,) is +1 for the left wing, -1 for the right.
    lifting_line: one of aero.lifting_line.LIFTING_LINES (the thesis model:
    Prandtl's).
    """

    def __init__(self, chord_law: ChordLaw, kinematics: FlapKinematics, twist_table: TwistTable,
                 strips_per_wing: int, lift_slope_per_rad: float, air_density_kgpm3: float,
                 profile_drag_coeff: float, wing_mass_kg: float, wing_cg_from_hinge_m: float,
                 wing_radius_of_gyration_m: float, lifting_line: str = "prandtl"):
        n = int(strips_per_wing)
        self.chord_law = chord_law
        self.strips = chord_law.strips(n)
        if lifting_line not in LIFTING_LINES:
            raise ValueError(f"lifting_line: one of {', '.join(LIFTING_LINES)}, got {lifting_line!r}")
        if lifting_line == "weissinger":
            self.line = WeissingerLine.from_strips(self.strips, chord_law.quarter_chord_x_of_y, lift_slope_per_rad)
        else:
            self.line = LiftingLine.from_strips(self.strips, lift_slope_per_rad)
        self.kinematics = kinematics
        self.span_y_m = np.abs(self.line.y_m)
        self.quarter_chord_x_m = chord_law.quarter_chord_x_of_y(self.span_y_m)   # (2N,) strip points' x, m
        self.side = np.where(self.line.y_m > 0.0, 1.0, -1.0)
        self.n_per_wing = n
        self.twist_table = twist_table
        phi = kinematics.angle_rad(np.linspace(0.0, kinematics.period_s, 2001))
        twist_table.check_covers(float(phi.min()), float(phi.max()), float(self.span_y_m.max()))
        (self.phi_down, self.table_down), (self.phi_up, self.table_up) = twist_table.at_stations(self.line.y_m)
        self.rho = air_density_kgpm3
        self.cd0 = profile_drag_coeff
        self.mass_kg = wing_mass_kg                      # one wing
        self.cg_from_hinge_m = wing_cg_from_hinge_m
        self.hinge_inertia_kgm2 = wing_mass_kg * wing_radius_of_gyration_m ** 2   # about the flap axis
        self.chord_m = np.ascontiguousarray(self.line.chord_m)
        self.width_m = np.ascontiguousarray(self.line.width_m)
        self.G_halves, self.w_per_gamma = self.line.G_halves, self.line.downwash_per_circulation
        # the mirror blocks the kernels solve the lifting line with: G here (G' with the vortex wake, aero.wake)
        self.solve_halves = self.G_halves

    @property
    def n_stations(self) -> int:
        return self.span_y_m.size

    def twist_rad(self, t_s: float, out: np.ndarray | None = None) -> np.ndarray:
        """theta_gt at all stations at time t_s (stroke blend included), rad."""
        out = np.empty(self.n_stations) if out is None else out
        k = self.kinematics
        phi = float(k.angle_rad(t_s))
        w_down = float(self.twist_table.downstroke_weight(k.phase(t_s)))
        loads.twist_at_stations(phi, w_down, self.phi_down, self.table_down,
                                self.phi_up, self.table_up, out)
        return out

    def evaluate(self, u_x: np.ndarray, u_z: np.ndarray, twist_rad: np.ndarray,
                 phi_ddot_radps2: float) -> dict[str, np.ndarray]:
        """Strip loads for station air velocities (u_x, u_z) in the wing frames.

        Returns a dict of arrays: f_aero, f_am (2N, 2) forces (x, z) [N] in
        each station's wing frame; gamma [m^2/s]; alpha_i, alpha_e [rad];
        speed [m/s].
        """
        n = self.n_stations
        f_x, f_z, am_z = np.empty(n), np.empty(n), np.empty(n)
        out = dict(gamma=np.empty(n), alpha_i=np.empty(n), alpha_e=np.empty(n), speed=np.empty(n))
        hddot = self.span_y_m * phi_ddot_radps2
        loads.strip_loads(np.ascontiguousarray(u_x, dtype=float), np.ascontiguousarray(u_z, dtype=float),
                          np.ascontiguousarray(twist_rad, dtype=float), self.G_halves, self.w_per_gamma,
                          self.chord_m, self.width_m, self.rho, self.cd0, hddot,
                          f_x, f_z, am_z, out["gamma"], out["alpha_i"], out["alpha_e"], out["speed"])
        out["f_aero"] = np.column_stack([f_x, f_z])
        out["f_am"] = np.column_stack([np.zeros(n), am_z])
        out["section_cl"] = 2.0 * out["gamma"] / (out["speed"] * self.chord_m)   # L' = rho V Gamma = q c c_l
        return out

    def reset(self) -> None:
        """Forget the history of held-fixed samples (none: quasi-steady)."""

    def held_loads(self, t_s: float, speed_mps: float, aoa_rad: float) -> dict[str, np.ndarray]:
        """evaluate() with the body held at speed and AoA, at time t_s (s)."""
        phi, phi_dot, phi_ddot = self.kinematics.state(t_s)
        u_x, u_z = held_fixed_strip_air_velocity(speed_mps, aoa_rad, phi, phi_dot, self.span_y_m)
        return self.evaluate(u_x, u_z, self.twist_rad(t_s), phi_ddot)
