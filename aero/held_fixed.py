"""Wing forces with the body held fixed (thesis section 3.4, Figs 3.11-3.18).

The body flies at constant airspeed V and angle of attack alpha; the wings flap
with eq 3.1 at frequency f. Forces are reported in the body frame (x nose,
z up, the thesis' wing frame F3) and in wind axes (lift normal to V, thrust
along the flight direction). Per wing, the flap torque the drive must supply is
tau = I_hinge phi_ddot - M_hinge(aero + added mass), with I_hinge = m k^2 the
wing's inertia about its hinge, and the flapping power is P = 2 tau phi_dot.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from aero.errors import check_range
from aero.loads import wing_inertia_force_n

if TYPE_CHECKING:
    from aero.wing import WingPair


@dataclass
class HeldFixedResult:
    """Time series of a held-fixed run. Arrays are (nt,) unless noted.

    t_s, phi_rad, phi_dot_radps: time and flap state.
    fz_aero_N, fz_am_N, fz_inertia_N, fx_aero_N, fx_am_N, fx_inertia_N:
        both wings' force along body z (up) and x (nose), by source, N.
    lift_N, thrust_N: total wing force normal to and along the flight
        direction (wind axes), N.
    fv_per_span_Npm, ft_per_span_Npm: (nt, N) left wing's normal (FV) and
        chordwise (FT) strip force per span, root to tip, N/m.
    strip_y_m: (N,) left wing stations from the root, m.
    torque_Nm: flap torque per wing, N m; power_W: both wings, W.
    section_cl_max, section_cl_min: largest and smallest section lift
        coefficient c_l = 2 Gamma / (V c) over both wings at each sample.
    alpha_e_max_rad, alpha_e_min_rad: the same of the effective angle, rad.
    """
    t_s: np.ndarray
    phi_rad: np.ndarray
    phi_dot_radps: np.ndarray
    fz_aero_N: np.ndarray
    fz_am_N: np.ndarray
    fz_inertia_N: np.ndarray
    fx_aero_N: np.ndarray
    fx_am_N: np.ndarray
    fx_inertia_N: np.ndarray
    lift_N: np.ndarray
    thrust_N: np.ndarray
    fv_per_span_Npm: np.ndarray
    ft_per_span_Npm: np.ndarray
    strip_y_m: np.ndarray
    torque_Nm: np.ndarray
    power_W: np.ndarray
    section_cl_max: np.ndarray
    section_cl_min: np.ndarray
    alpha_e_max_rad: np.ndarray
    alpha_e_min_rad: np.ndarray
    freq_hz: float
    speed_mps: float
    aoa_rad: float
    samples_per_cycle: int

    @property
    def fz_total_N(self) -> np.ndarray:
        return self.fz_aero_N + self.fz_am_N + self.fz_inertia_N

    @property
    def fx_total_N(self) -> np.ndarray:
        return self.fx_aero_N + self.fx_am_N + self.fx_inertia_N

    def section_extremes(self) -> dict:
        """Over the whole run: max |c_l| of any strip and max |alpha_e| (deg),
        the numbers to hold against a section's stall (a physical check)."""
        return dict(max_section_cl=float(max(self.section_cl_max.max(), -self.section_cl_min.min())),
                    max_effective_aoa_deg=float(np.degrees(max(self.alpha_e_max_rad.max(),
                                                               -self.alpha_e_min_rad.min()))))

    def cycle_means(self) -> list[dict]:
        """Per-cycle means of lift, thrust and power (one dict per cycle)."""
        n = self.samples_per_cycle
        cycles = self.t_s.size // n
        out = []
        for c in range(cycles):
            sl = slice(c * n, (c + 1) * n)
            out.append(dict(cycle=c, mean_lift_N=float(self.lift_N[sl].mean()),
                            mean_thrust_N=float(self.thrust_N[sl].mean()),
                            mean_power_W=float(self.power_W[sl].mean()),
                            mean_fz_body_N=float(self.fz_total_N[sl].mean()),
                            mean_fx_body_N=float(self.fx_total_N[sl].mean())))
        return out


def held_fixed_forces(wing: WingPair, speed_mps: float, aoa_rad: float, cycles: int = 1,
                      samples_per_cycle: int = 200) -> HeldFixedResult:
    """Evaluate ``wing`` (an aero.wing.WingPair) held fixed at V and alpha.

    Samples t = (c + j / samples_per_cycle) / f for each cycle c, so every
    cycle sees the same flap phases.
    """
    speed = check_range("speed", speed_mps, 0.0, 100.0, "m/s", low_open=True)
    check_range("aoa", np.degrees(aoa_rad), -30.0, 30.0, "deg")
    cycles = int(check_range("cycles", cycles, 1, 10000))
    kin = wing.kinematics
    nt = cycles * samples_per_cycle
    t = (np.arange(nt) / samples_per_cycle) / kin.freq_hz
    phi, phi_dot, phi_ddot = kin.state(t)
    n = wing.n_per_wing
    left = wing.line.left_root_to_tip
    hinge_inertia = wing.hinge_inertia_kgm2
    res = {k: np.empty(nt) for k in ("fz_aero", "fz_am", "fx_aero", "fx_am", "torque", "cl_max", "cl_min",
                                     "ae_max", "ae_min")}
    fv = np.empty((nt, n))
    ft = np.empty((nt, n))
    y = wing.span_y_m
    wing.reset()
    for i in range(nt):
        loads = wing.held_loads(float(t[i]), speed, aoa_rad)
        fa, fm = loads["f_aero"], loads["f_am"]
        c = np.cos(phi[i])
        res["fz_aero"][i] = fa[:, 1].sum() * c
        res["fz_am"][i] = fm[:, 1].sum() * c
        if "am_y" in loads:     # the unsteady model's added mass along the span (outward), raised by phi_w
            res["fz_am"][i] += loads["am_y"].sum() * np.sin(phi[i])
        res["fx_aero"][i] = fa[:, 0].sum()
        res["fx_am"][i] = fm[:, 0].sum()
        # Hinge moment of one wing (left), about its flap axis: sum y * f_z.
        m_hinge = np.sum(y[left] * (fa[left, 1] + fm[left, 1]))
        res["torque"][i] = hinge_inertia * phi_ddot[i] - m_hinge
        cl = loads["section_cl"]
        res["cl_max"][i], res["cl_min"][i] = cl.max(), cl.min()
        res["ae_max"][i], res["ae_min"][i] = loads["alpha_e"].max(), loads["alpha_e"].min()
        fv[i] = fa[left, 1] / wing.width_m[left]
        ft[i] = fa[left, 0] / wing.width_m[left]
    fz_wi = 2.0 * wing_inertia_force_n(wing.mass_kg, wing.cg_from_hinge_m, phi_ddot)
    fz = res["fz_aero"] + res["fz_am"] + fz_wi
    fx = res["fx_aero"] + res["fx_am"]
    ca, sa = np.cos(aoa_rad), np.sin(aoa_rad)
    return HeldFixedResult(
        t_s=t, phi_rad=phi, phi_dot_radps=phi_dot,
        fz_aero_N=res["fz_aero"], fz_am_N=res["fz_am"], fz_inertia_N=fz_wi,
        fx_aero_N=res["fx_aero"], fx_am_N=res["fx_am"], fx_inertia_N=np.zeros(nt),
        lift_N=fz * ca + fx * sa, thrust_N=fx * ca - fz * sa,
        fv_per_span_Npm=fv, ft_per_span_Npm=ft, strip_y_m=y[left].copy(),
        torque_Nm=res["torque"], power_W=2.0 * res["torque"] * phi_dot,
        section_cl_max=res["cl_max"], section_cl_min=res["cl_min"],
        alpha_e_max_rad=res["ae_max"], alpha_e_min_rad=res["ae_min"],
        freq_hz=kin.freq_hz, speed_mps=speed, aoa_rad=float(aoa_rad),
        samples_per_cycle=samples_per_cycle)
