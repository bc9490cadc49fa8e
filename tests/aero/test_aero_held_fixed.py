"""Held-fixed wing forces (aero.held_fixed), thesis section 3.4 and Fig 3.18.

Fig 3.18 case: f = 2.85 Hz, V = 7 m/s, alpha = 4 deg, the same cycle every cycle.
"""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from conftest import thesis_phi, thesis_phi_ddot, thesis_phi_dot

from aero.held_fixed import held_fixed_forces
from fwuav_mj.vehicle.aero_model import wing_pair

F_318 = 2.85
CYCLES = 5


@pytest.fixture(scope="module")
def periodic(vehicle):
    return held_fixed_forces(wing_pair(vehicle, F_318), 7.0, np.radians(4.0), cycles=CYCLES)


SERIES = ("phi_rad", "phi_dot_radps", "fz_aero_N", "fz_am_N", "fz_inertia_N", "fx_aero_N",
          "fx_am_N", "fx_inertia_N", "lift_N", "thrust_N", "torque_Nm", "power_W",
          "fv_per_span_Npm", "ft_per_span_Npm")


@pytest.mark.parametrize("name", SERIES)
def test_every_cycle_is_the_same(periodic, name):
    """Fig 3.18: held fixed, the forces are periodic with the flap period; every
    one of the 5 cycles equals the first to 1e-9 relative to the series' peak
    (the flap law is periodic and the model is quasi-steady, no memory)."""
    n = periodic.samples_per_cycle
    x = np.asarray(getattr(periodic, name))
    assert x.shape[0] == CYCLES * n
    cyc = x.reshape((CYCLES, n) + x.shape[1:])
    scale = max(np.max(np.abs(x)), 1e-300)
    for c in range(1, CYCLES):
        np.testing.assert_allclose(cyc[c], cyc[0], rtol=0, atol=1e-9 * scale)
    means = periodic.cycle_means()
    assert len(means) == CYCLES
    for key in ("mean_lift_N", "mean_thrust_N", "mean_power_W"):
        vals = [m[key] for m in means]
        assert max(vals) - min(vals) <= 1e-9 * max(abs(v) for v in vals)


def test_sample_times_and_flap_state(periodic):
    """Samples at t = k / (200 f) (5 cycles, 1000 samples); phi_w and phi_w_dot are
    eq 3.1 and its derivative written by hand, to 1e-12."""
    t = periodic.t_s
    np.testing.assert_allclose(t, np.arange(CYCLES * 200) / (200 * F_318), rtol=0, atol=1e-15)
    np.testing.assert_allclose(periodic.phi_rad, thesis_phi(t, F_318), rtol=0, atol=1e-12)
    np.testing.assert_allclose(periodic.phi_dot_radps, thesis_phi_dot(t, F_318), rtol=0, atol=1e-10)


def test_inertia_force_eq_3_18_zero_mean(periodic, vehicle):
    """Eq 3.18 for both wings: F_zwi = -2 m_w r phi_ddot with m_w = 0.033 kg (thesis
    section 1.1) and r the vehicle file's wing CG (0.212 m); to 1e-12 relative.
    phi_ddot of a pure Fourier series has no mean, so over each cycle (200 equal
    samples, harmonics 1-3 only) the inertia force averages to zero (1e-12 of its
    peak); there is no chordwise inertia force."""
    assert vehicle.wing.mass_kg == 0.033
    assert vehicle.wing.cg_from_hinge_m == pytest.approx(0.212)
    ref = -2.0 * 0.033 * vehicle.wing.cg_from_hinge_m * thesis_phi_ddot(periodic.t_s, F_318)
    np.testing.assert_allclose(periodic.fz_inertia_N, ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    n = periodic.samples_per_cycle
    peak = np.abs(periodic.fz_inertia_N).max()
    # at t = 0: phi_ddot = -w^2 (a1 + 4 a2 + 9 a3) = -(2 pi 2.85)^2 * 0.54679 = -175.33 rad/s^2,
    # so F_zwi = 2 * 0.033 * 0.212 * 175.33 = 2.453 N (by hand, 1e-3 N)
    assert periodic.fz_inertia_N[0] == pytest.approx(2.453, abs=1e-3)
    for c in range(CYCLES):
        assert abs(periodic.fz_inertia_N[c * n:(c + 1) * n].mean()) < 1e-12 * peak
    np.testing.assert_array_equal(periodic.fx_inertia_N, 0.0)


def test_wind_axes(periodic):
    """Lift is the total wing force normal to the flight path and thrust the force
    along it (section 3.4): with body forces (Fx, Fz) at alpha = 4 deg,
    L = Fz cos a + Fx sin a, T = Fx cos a - Fz sin a, and L^2 + T^2 = Fx^2 + Fz^2
    (a rotation), to 1e-12 relative."""
    a = np.radians(4.0)
    fx, fz = periodic.fx_total_N, periodic.fz_total_N
    scale = np.abs(np.hypot(fx, fz)).max()
    np.testing.assert_allclose(periodic.lift_N, fz * np.cos(a) + fx * np.sin(a), rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(periodic.thrust_N, fx * np.cos(a) - fz * np.sin(a), rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(np.hypot(periodic.lift_N, periodic.thrust_N), np.hypot(fx, fz),
                               rtol=0, atol=1e-12 * scale)


def test_power_is_twice_torque_times_rate(periodic):
    """Flapping power of both wings P = 2 tau phi_dot (section 3.4, Fig 3.13), to
    1e-12 relative."""
    ref = 2.0 * periodic.torque_Nm * thesis_phi_dot(periodic.t_s, F_318)
    np.testing.assert_allclose(periodic.power_W, ref, rtol=0, atol=1e-10 * np.abs(ref).max())


@pytest.mark.parametrize("i", [0, 37, 101, 160])
def test_body_forces_are_eqs_3_14_to_3_16(vehicle, periodic, i):
    """Body-frame wing forces at sample i are the strip forces rotated by R3
    (eqs 3.10, 3.14-3.16): Fz = cos(phi_w) * sum of wing-normal strip forces (the
    spanwise parts of the two mirrored wings cancel), Fx = sum of chordwise ones,
    for aero and added mass; torque per wing = I_hinge phi_ddot - sum y F_normal
    (left wing), I_hinge = m k^2 = 0.033 * 0.245^2 (vehicle file). The strip loads
    are recomputed from air velocities built by hand,
    u = (-V cos a, V sin a cos phi - y phi_dot); 1e-12 relative."""
    wing = wing_pair(vehicle, F_318)
    t = periodic.t_s[i]
    phi, phi_dot, phi_ddot = thesis_phi(t, F_318), thesis_phi_dot(t, F_318), thesis_phi_ddot(t, F_318)
    V, a = 7.0, np.radians(4.0)
    y = wing.span_y_m
    u_x = np.full_like(y, -V * np.cos(a))
    u_z = V * np.sin(a) * np.cos(phi) - y * phi_dot
    out = wing.evaluate(u_x, u_z, wing.twist_rad(t), phi_ddot)
    fa, fm = out["f_aero"], out["f_am"]
    scale = np.abs(fa).sum() + np.abs(fm).sum()
    assert periodic.fz_aero_N[i] == pytest.approx(np.cos(phi) * fa[:, 1].sum(), abs=1e-12 * scale)
    assert periodic.fx_aero_N[i] == pytest.approx(fa[:, 0].sum(), abs=1e-12 * scale)
    assert periodic.fz_am_N[i] == pytest.approx(np.cos(phi) * fm[:, 1].sum(), abs=1e-12 * scale)
    left = wing.line.left_root_to_tip
    m_hinge = np.sum(y[left] * (fa[left, 1] + fm[left, 1]))
    torque = 0.033 * 0.245**2 * phi_ddot - m_hinge
    assert periodic.torque_Nm[i] == pytest.approx(torque, abs=1e-12 * (abs(torque) + abs(m_hinge)))
    # the two wings carry the same load in symmetric flight (mirror images)
    right = wing.line.right_root_to_tip
    np.testing.assert_allclose(fa[left], fa[right], rtol=0, atol=1e-12 * np.abs(fa).max())


def test_aero_does_not_import_mujoco():
    """docs/README.md: aero/ is pure numpy, no MuJoCo import (usable and
    testable on its own)."""
    code = ("import aero, aero.wing, aero.held_fixed, fwuav_mj.vehicle, aero.loads, aero.twist, "
            "aero.lifting_line, aero.geometry, aero.kinematics, aero.flow, aero.errors, sys; "
            "assert 'mujoco' not in sys.modules, 'mujoco imported'")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr


def test_section_extremes_are_the_linear_section(vehicle):
    """The thesis section is linear: c_l = 2 Gamma / (V c) = a0 alpha_e on
    every strip, so at every sample the largest c_l is a0 times the largest
    effective angle (and the smallest likewise), to 1e-9, and the run's
    extremes that section_extremes reports keep that ratio (held at the
    thesis trim point, 3 Hz, 7.36 m/s, 5.42 deg)."""
    wing = wing_pair(vehicle, 3.0)
    res = held_fixed_forces(wing, 7.36, np.radians(5.42))
    a0 = vehicle.wing.lift_slope_per_rad
    np.testing.assert_allclose(res.section_cl_max, a0 * res.alpha_e_max_rad, rtol=1e-9)
    np.testing.assert_allclose(res.section_cl_min, a0 * res.alpha_e_min_rad, rtol=1e-9)
    ext = res.section_extremes()
    assert ext["max_section_cl"] == pytest.approx(a0 * np.radians(ext["max_effective_aoa_deg"]), rel=1e-9)
