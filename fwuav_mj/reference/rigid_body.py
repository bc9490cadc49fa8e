"""Reference rigid-body flight: thesis eqs 4.1, 4.2, 4.8 and 4.12 with RK4.

An independent check of the MuJoCo rigid model (``fwuav verify-rigid``): a
fixed-step fourth-order Runge-Kutta integration in numpy of the thesis'
6-DOF equations, in the thesis' own NED frames, with the same aero functions
(aero.wing, aero.loads) and no MuJoCo.

State (NED, thesis section 4): x (3) inertial position, v_b = (u, v, w) body
velocity, (phi, theta, psi) Euler angles, omega_b = (p, q, r) body rates.
  eq 4.1:  x_dot = R2 v_b
  eq 4.2:  Euler rates from (p, q, r)
  eq 4.8:  v_b_dot = F_b / m + R2^T (0, 0, g) - omega_b x v_b
  eq 4.12: omega_b_dot = I^-1 (M - omega_b x I omega_b)
Loads are formed in the vehicle's z-up body axes (x nose, y left, z up; the
axes of the vehicle file) and turned into NED body axes by D = diag(1, -1, -1)
in one place (``_loads_ned``). They are: wing strips (lifting line, added
mass) with the eq 5.7 CG shift in their moment arms (eq 5.5), the eq 3.18
wing inertia force (force equation only, eqs 5.2 and 5.16), tail lift
(eqs 5.11-5.15 from the tail's local flow), fuselage drag (eq 5.1) and
gravity.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from aero.loads import fuselage_drag, tail_lift, wing_inertia_force_n
from fwuav_mj.vehicle.mass import rot_y, vehicle_inertia

if TYPE_CHECKING:
    from aero.wing import WingPair
    from fwuav_mj.vehicle import Vehicle

D = np.diag([1.0, -1.0, -1.0])   # z-up body axes <-> NED body axes


def _rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def r2_body_to_ned(phi: float, theta: float, psi: float) -> np.ndarray:
    """Body-to-inertial rotation of 3-2-1 Euler angles (thesis R2, eq 3.8)."""
    cf, sf, ct, st, cp, sp = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
    return np.array([[ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
                     [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp],
                     [-st, sf * ct, cf * ct]])


@dataclass
class ReferenceResult:
    """Time series (n,) of the reference run: t_s, airspeed_mps, pitch_rad,
    q_radps (NED pitch rate, nose up +), altitude_m, aoa_rad; state (n, 12)."""
    t_s: np.ndarray
    airspeed_mps: np.ndarray
    pitch_rad: np.ndarray
    q_radps: np.ndarray
    altitude_m: np.ndarray
    aoa_rad: np.ndarray
    state: np.ndarray
    wall_time_s: float = 0.0


class RigidBodyReference:
    """The thesis' rigid vehicle: wing pair, tail, fuselage drag, constant inertia.

    wing: aero.wing.WingPair at the run's frequency; with_tail; tail_setting_rad.
    """

    def __init__(self, vehicle: Vehicle, wing: WingPair, with_tail: bool = True, tail_setting_rad: float | None = None):
        self.v = vehicle
        self.wing = wing
        self.with_tail = with_tail
        w, t = vehicle.wing, vehicle.tail
        self.mass = vehicle.total_mass_kg
        self.g = vehicle.environment.gravity_mps2
        self.rho = vehicle.environment.air_density_kgpm3
        self.inertia_ned = D @ vehicle_inertia(vehicle) @ D
        self.inertia_inv = np.linalg.inv(self.inertia_ned)
        # Wings: hinge (z-up body axes) and flap axis; phi_w up for both.
        self.hinges = [np.array([w.hinge_x_m, w.hinge_y_m, w.hinge_z_m]),
                       np.array([w.hinge_x_m, -w.hinge_y_m, w.hinge_z_m])]
        self.sides = (+1.0, -1.0)   # left, right
        left = wing.side > 0
        self.station_masks = [left, ~left]
        self.tail_R = rot_y(-(tail_setting_rad if tail_setting_rad is not None else math.radians(t.setting_deg)))
        self.tail_hinge = np.array([-t.arm_m, 0.0, 0.0])
        self.cg_shift_m_per_rad = vehicle.rigid.cg_shift_slope_cm_per_deg * 0.01 * 180.0 / math.pi

    def _loads_zup(self, t: float, v_b: np.ndarray, w_b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Force and moment about the CG in z-up body axes (no gravity)."""
        kin = self.wing.kinematics
        phi, phi_dot, phi_ddot = kin.state(t)
        y = self.wing.span_y_m
        F = np.zeros(3)
        M = np.zeros(3)
        u_x = np.empty(y.size)
        u_z = np.empty(y.size)
        frames = []
        for side, hinge, mask in zip(self.sides, self.hinges, self.station_masks):
            R = _rot_x(side * phi)            # wing frame -> body; right axis mirrored
            r_local = np.zeros((mask.sum(), 3))
            r_local[:, 1] = side * y[mask]
            r = hinge + r_local @ R.T         # strip points, body axes, about the CG
            omega_wing = w_b + side * phi_dot * np.array([1.0, 0.0, 0.0])
            vel = v_b + np.cross(w_b, hinge) + np.cross(omega_wing, r - hinge)
            u_wing = (-vel) @ R               # air relative, into the wing frame
            u_x[mask], u_z[mask] = u_wing[:, 0], u_wing[:, 2]
            frames.append((R, r, hinge, side))
        loads = self.wing.evaluate(u_x, u_z, self.wing.twist_rad(t), phi_ddot)
        f_wing = loads["f_aero"] + loads["f_am"]        # (2N, 2): (x, z) in each wing frame
        dz = self.cg_shift_m_per_rad * phi
        for (R, r, _hinge, _side), mask in zip(frames, self.station_masks):
            f_local = np.zeros((mask.sum(), 3))
            f_local[:, 0] = f_wing[mask, 0]
            f_local[:, 2] = f_wing[mask, 1]
            f_b = f_local @ R.T
            Fw = f_b.sum(axis=0)
            Mw = np.cross(r, f_b).sum(axis=0)
            # eq 5.7: the CG rises by dz, the aerodynamic forces' arms about it shrink (eq 5.5)
            Mw = Mw - np.cross(np.array([0.0, 0.0, dz]), Fw)
            # eq 3.18 along body z, in the force equation only (eqs 5.2, 5.16)
            Fw = Fw + np.array([0.0, 0.0, float(wing_inertia_force_n(self.v.wing.mass_kg,
                                                                      self.v.wing.cg_from_hinge_m, phi_ddot))])
            F += Fw
            M += Mw
        if self.with_tail:
            t_ = self.v.tail
            ac = self.tail_hinge + self.tail_R @ np.array([-t_.ac_from_hinge_m, 0.0, 0.0])
            u_t = self.tail_R.T @ (-(v_b + np.cross(w_b, ac)))
            f2 = np.empty(2)
            tail_lift(u_t[0], u_t[2], self.rho, t_.area_m2, t_.lift_coeff_zero, t_.lift_slope_per_rad,
                      t_.wake_factor, f2)
            f_t = self.tail_R @ np.array([f2[0], 0.0, f2[1]])
            F += f_t
            M += np.cross(ac, f_t)
        fd = np.empty(3)
        fuselage_drag(-v_b, self.rho, self.v.fuselage.drag_area_m2, fd)
        F += fd
        return F, M

    def _loads_ned(self, t: float, v_ned: np.ndarray, w_ned: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The one conversion: NED body state in, NED body loads out."""
        F, M = self._loads_zup(t, D @ v_ned, D @ w_ned)
        return D @ F, D @ M

    def derivative(self, t: float, s: np.ndarray) -> np.ndarray:
        v = s[3:6]
        phi, theta, psi = s[6:9]
        w = s[9:12]
        R2 = r2_body_to_ned(phi, theta, psi)
        F, M = self._loads_ned(t, v, w)
        p, q, r = w
        tt, sec = math.tan(theta), 1.0 / math.cos(theta)
        euler_rates = np.array([p + (q * math.sin(phi) + r * math.cos(phi)) * tt,
                                q * math.cos(phi) - r * math.sin(phi),
                                (q * math.sin(phi) + r * math.cos(phi)) * sec])            # eq 4.2
        out = np.empty(12)
        out[0:3] = R2 @ v                                                                   # eq 4.1
        out[3:6] = F / self.mass + R2.T @ np.array([0.0, 0.0, self.g]) - np.cross(w, v)    # eq 4.8
        out[6:9] = euler_rates
        out[9:12] = self.inertia_inv @ (M - np.cross(w, self.inertia_ned @ w))             # eq 4.12
        return out

    @staticmethod
    def initial_state(speed_mps: float, aoa_rad: float, pitch_rad: float, altitude_m: float) -> np.ndarray:
        """Thesis initial conditions: flight path gamma = theta - alpha, no rates."""
        gamma = pitch_rad - aoa_rad
        s = np.zeros(12)
        s[2] = -altitude_m
        v_ned = speed_mps * np.array([math.cos(gamma), 0.0, -math.sin(gamma)])
        s[3:6] = r2_body_to_ned(0.0, pitch_rad, 0.0).T @ v_ned
        s[7] = pitch_rad
        return s

    def run(self, state0: np.ndarray, duration_s: float, dt_s: float) -> ReferenceResult:
        import time
        n = int(round(duration_s / dt_s))
        states = np.empty((n + 1, 12))
        states[0] = state0
        s = state0.copy()
        wall0 = time.perf_counter()
        f = self.derivative
        for i in range(n):
            t = i * dt_s
            k1 = f(t, s)
            k2 = f(t + 0.5 * dt_s, s + 0.5 * dt_s * k1)
            k3 = f(t + 0.5 * dt_s, s + 0.5 * dt_s * k2)
            k4 = f(t + dt_s, s + dt_s * k3)
            s = s + dt_s / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            states[i + 1] = s
        wall = time.perf_counter() - wall0
        t_s = np.arange(n + 1) * dt_s
        speed = np.linalg.norm(states[:, 3:6], axis=1)
        return ReferenceResult(t_s, speed, states[:, 7], states[:, 10], -states[:, 2],
                               np.arctan2(states[:, 5], states[:, 3]), states, wall)
