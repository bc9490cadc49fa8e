"""Vector strip loads, tail and fuselage (aero.loads), docs/.

References: thesis eqs 3.11-3.13 (section forces FV, FT and the relative-wind
angle theta_t), eq 3.17 (added mass), eqs 5.1 (fuselage drag), 5.11-5.15 (tail).
"""
from __future__ import annotations

import numpy as np
import pytest
from conftest import THESIS_SPAN_FIT, thesis_chord_of_section, thesis_chord_of_y

from aero import loads
from aero.flow import body_air_velocity_b, held_fixed_strip_air_velocity

V_INF = 7.0
ALPHA_S = np.radians(4.0)


@pytest.mark.parametrize("phi_dot", [-7.5, -2.0, 2.0, 7.5], ids=["down-fast", "down", "up", "up-fast"])
def test_vector_form_reduces_to_eqs_3_11_to_3_13(wing_design, phi_dot):
    """Pure longitudinal flight at phi_w = 0 (wing frame = body frame), V = 7 m/s,
    alpha_s = 4 deg, heave rate hdot = y phi_dot (phi_dot < 0 downstroke, > 0
    upstroke). With Le = rho V Gamma and De = rho Gamma w + 0.5 rho V^2 c cd0 per
    span (V the local relative speed, w = alpha_i V) and
    theta_t = atan(|hdot| cos a_s / (V_inf +- |hdot| sin a_s)) (eq 3.13, + downstroke),
    the strip force rotated from the wing frame into wind axes is
        FV (normal to V_inf, up)   = Le cos theta_t +- De sin theta_t   (eq 3.11)
        FT (along V_inf, forward) = +-Le sin theta_t - De cos theta_t  (eq 3.12)
    (upper signs downstroke). The thesis prints "+ De cos theta_t" in eq 3.12,
    treating the drag as a signed (negative) thrust contribution; with De > 0 as
    a magnitude along the relative wind the term is -De cos theta_t.
    Tolerance 1e-9 relative to the peak (pure trigonometry, no approximation).
    Also: local speed |V_r| = sqrt(V_inf^2 + hdot^2 + 2 V_inf |hdot| sin a_s (+-))
    by the law of cosines, to 1e-12."""
    w = wing_design
    y = w.span_y_m
    rho, cd0 = w.rho, w.cd0
    u_x, u_z = held_fixed_strip_air_velocity(V_INF, ALPHA_S, 0.0, phi_dot, y)
    twist = 0.03 + 0.05 * y / y.max()        # any twist: the resolution must hold
    out = w.evaluate(u_x, u_z, twist, 0.0)
    vr = out["speed"]
    hdot = np.abs(y * phi_dot)
    sgn = 1.0 if phi_dot < 0 else -1.0       # + downstroke, - upstroke
    np.testing.assert_allclose(
        vr, np.sqrt(V_INF**2 + hdot**2 + sgn * 2 * V_INF * hdot * np.sin(ALPHA_S)), rtol=1e-12)
    gamma = out["gamma"]
    w_down = out["alpha_i"] * vr
    le = rho * vr * gamma
    de = rho * gamma * w_down + 0.5 * rho * vr**2 * w.chord_m * cd0
    theta_t = np.arctan(hdot * np.cos(ALPHA_S) / (V_INF + sgn * hdot * np.sin(ALPHA_S)))
    fv_thesis = le * np.cos(theta_t) + sgn * de * np.sin(theta_t)
    ft_thesis = sgn * le * np.sin(theta_t) - de * np.cos(theta_t)
    # wing (= body, phi_w = 0) frame force per span, rotated into wind axes:
    # forward e_f = (cos a, -sin a), up e_n = (sin a, cos a) in body (x, z)
    f = out["f_aero"] / w.width_m[:, None]
    fv = f[:, 0] * np.sin(ALPHA_S) + f[:, 1] * np.cos(ALPHA_S)
    ft = f[:, 0] * np.cos(ALPHA_S) - f[:, 1] * np.sin(ALPHA_S)
    np.testing.assert_allclose(fv, fv_thesis, rtol=0, atol=1e-9 * np.abs(fv_thesis).max())
    np.testing.assert_allclose(ft, ft_thesis, rtol=0, atol=1e-9 * np.abs(ft_thesis).max())
    # and the same numbers in the thesis' variables: the relative wind is V_inf
    # turned by theta_t, lift normal to it, drag along it
    np.testing.assert_allclose(np.hypot(fv, ft), np.hypot(le, de), rtol=1e-9)


def test_air_velocity_at_strip_matches_flight_geometry():
    """Held fixed at V, alpha and phi_w: the air relative to a strip is the free
    stream rotated into the wing frame (body z component times cos phi_w, eq 3.10)
    minus the strip's own heave y phi_dot along the wing normal; chordwise part
    -V cos alpha, independent of phi_w and y (to 1e-12 m/s)."""
    u_b = body_air_velocity_b(V_INF, ALPHA_S)
    np.testing.assert_allclose(u_b, [-V_INF * np.cos(ALPHA_S), 0.0, V_INF * np.sin(ALPHA_S)], atol=1e-12)
    y = np.linspace(0.0, 0.45, 7)
    phi, phi_dot = np.radians(20.0), -6.0
    u_x, u_z = held_fixed_strip_air_velocity(V_INF, ALPHA_S, phi, phi_dot, y)
    # rotate body (x, y, z) into the wing frame: R3^T with R3 of eq 3.10
    c, s = np.cos(phi), np.sin(phi)
    R3 = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    u_w = R3.T @ u_b
    np.testing.assert_allclose(u_x, u_w[0], atol=1e-12)
    np.testing.assert_allclose(u_z, u_w[2] - y * phi_dot, atol=1e-12)


def test_added_mass_is_eq_3_17(wing_design):
    """Added mass per strip (eq 3.17): F_am = -(pi/4) rho c^2 hddot dy along the
    wing normal with hddot = y phi_ddot, chords from eqs 3.3-3.4 written by hand,
    no chordwise part (1e-12 relative). Summed per wing it is within 0.5 % of
    -(pi/4) rho phi_ddot * integral c^2 y dy (trapezoid over the eq 3.3 sections)."""
    w = wing_design
    phi_ddot = 150.0
    rho = w.rho
    n = w.n_stations
    u_x, u_z = held_fixed_strip_air_velocity(V_INF, ALPHA_S, 0.1, 0.0, w.span_y_m)
    out = w.evaluate(u_x, u_z, np.zeros(n), phi_ddot)
    y = w.span_y_m
    c = thesis_chord_of_y(y)
    ref = -(np.pi / 4.0) * rho * c**2 * y * phi_ddot * w.width_m
    np.testing.assert_allclose(out["f_am"][:, 1], ref, rtol=1e-12, atol=0)
    np.testing.assert_array_equal(out["f_am"][:, 0], 0.0)
    A, B, C = THESIS_SPAN_FIT
    s = np.linspace(1.0, 51.0, 20001)
    ys = A * np.sin(B * s + C)
    integral = np.trapezoid(thesis_chord_of_section(s) ** 2 * ys * A * B * np.cos(B * s + C), s)
    per_wing = out["f_am"][w.line.left_root_to_tip, 1].sum()
    assert per_wing == pytest.approx(-(np.pi / 4.0) * rho * phi_ddot * integral, rel=5e-3)
    assert out["f_am"][w.line.right_root_to_tip, 1].sum() == pytest.approx(per_wing, rel=1e-12)


def tail_air_velocity(V, alpha, q, theta_ti, arm_l, f_c):
    """Air velocity at the tail's aerodynamic centre in the tail frame, built from
    rigid-body kinematics (body axes x nose, z up).

    The body moves through the air at V with AoA alpha: v = V (cos a, 0, -sin a),
    so the body-frame vertical velocity of the thesis (z down) is w_b = V sin a.
    Nose-up pitch rate q is omega = (0, -q, 0) about the left-pointing y axis. The
    tail chord is pitched by theta_ti (leading edge up positive); its AC sits f_c
    behind the tail hinge along the chord, the hinge arm_l behind the CG.
    """
    x_t = np.array([np.cos(theta_ti), 0.0, np.sin(theta_ti)])     # tail chord, forward
    z_t = np.array([-np.sin(theta_ti), 0.0, np.cos(theta_ti)])    # tail normal
    r_ac = np.array([-arm_l, 0.0, 0.0]) - f_c * x_t
    omega = np.array([0.0, -q, 0.0])
    v_ac = V * np.array([np.cos(alpha), 0.0, -np.sin(alpha)]) + np.cross(omega, r_ac)
    u = -v_ac
    return float(u @ x_t), float(u @ z_t), V * np.sin(alpha)


@pytest.mark.parametrize("q,alpha_deg", [(0.0, 0.0), (0.5, 0.0), (0.0, 2.5), (0.5, 2.5),
                                         (-0.8, 1.5), (0.8, -2.0)])
def test_tail_angle_matches_eqs_5_13_to_5_15(q, alpha_deg):
    """Tail angle from the tail's own air velocity (body pitch rate q and heave
    w_b built by rigid-body kinematics) equals eq 5.15,
        theta_t = theta_ti + atan(q (l_T + f_c cos theta_t) / V) + atan(w_b / V),
    for small angles (|q arm / V|, |w_b / V| <= 0.05): the terms left out are third
    order (<= ~3 * 0.05^3), so 1e-3 rad; exactly theta_ti (1e-12) with q = w_b = 0.
    theta_ti = -16 deg (thesis section 5.2.3), l_T = 0.30 m, f_c = 0.05 m, V = 7.36 m/s."""
    V, theta_ti, arm_l, f_c = 7.36, np.radians(-16.0), 0.30, 0.05
    alpha = np.radians(alpha_deg)
    u_x, u_z, w_b = tail_air_velocity(V, alpha, q, theta_ti, arm_l, f_c)
    out = np.empty(2)
    theta_t = loads.tail_lift(u_x, u_z, 1.225, 0.05, 0.0, 2.4, 1.2, out)
    # eq 5.15 with eq 5.13's arm depending on theta_t: fixed-point iteration
    th = theta_ti
    for _ in range(50):
        th = theta_ti + np.arctan(q * (arm_l + f_c * np.cos(th)) / V) + np.arctan(w_b / V)
    assert abs(q * (arm_l + f_c) / V) <= 0.05 and abs(w_b / V) <= 0.05
    if q == 0.0 and alpha_deg == 0.0:
        assert theta_t == pytest.approx(theta_ti, abs=1e-12)
    assert theta_t == pytest.approx(th, abs=1e-3)


@pytest.mark.parametrize("cl0", [0.0, 0.05])
def test_tail_lift_eqs_5_11_5_12(cl0):
    """Tail lift L_T = 0.5 rho (a_v V)^2 A (C_Lt0 + C_Lta theta_t) (eqs 5.11, 5.12)
    with V = |u| the local speed, normal to the local flow (tail drag neglected,
    section 5.2.2), on the lift side for C_Lt > 0; tail angle = flow angle from
    the chord, theta_ti + atan of the body-frame flow angle (frame rotation).
    rho = 1.225, A = 0.05 m^2, C_Lta = 2.4 /rad, a_v = 1.2 (docs/parameters.md);
    tolerance 1e-12 relative (exact formulas)."""
    V, theta_ti = 7.36, np.radians(-10.9)
    u_x, u_z, _ = tail_air_velocity(V, np.radians(3.0), 0.4, theta_ti, 0.30, 0.05)
    out = np.empty(2)
    rho, area, cla, a_v = 1.225, 0.05, 2.4, 1.2
    theta_t = loads.tail_lift(u_x, u_z, rho, area, cl0, cla, a_v, out)
    v_loc = np.hypot(u_x, u_z)
    lift = 0.5 * rho * (a_v * v_loc) ** 2 * area * (cl0 + cla * theta_t)
    assert np.hypot(*out) == pytest.approx(abs(lift), rel=1e-12)
    assert out[0] * u_x + out[1] * u_z == pytest.approx(0.0, abs=1e-12 * abs(lift) * v_loc)
    e_lift = np.array([u_z, -u_x]) / v_loc          # up for air from ahead
    assert np.sign(out @ e_lift) == np.sign(lift)
    # the flow angle from the chord: tail frame = body frame turned by theta_ti
    x_t = np.array([np.cos(theta_ti), 0.0, np.sin(theta_ti)])
    z_t = np.array([-np.sin(theta_ti), 0.0, np.cos(theta_ti)])
    u_body = u_x * x_t + u_z * z_t
    assert theta_t == pytest.approx(theta_ti + np.arctan2(u_body[2], -u_body[0]), abs=1e-12)
    # a tail set at -10.9 deg with 3 deg AoA and a small pitch rate pushes down
    assert theta_t < 0.0 and out @ np.array([np.sin(theta_ti), np.cos(theta_ti)]) < 0.0


def test_tail_lift_zero_flow():
    """No air flow over the tail: no lift (eq 5.11 with V = 0), exactly."""
    out = np.full(2, np.nan)
    loads.tail_lift(0.0, 0.0, 1.225, 0.05, 0.05, 2.4, 1.2, out)
    np.testing.assert_array_equal(out, 0.0)


@pytest.mark.parametrize("v_body", [[7.36, 0.0, 0.0], [6.0, 0.5, -0.7], [-1.0, 2.0, 3.0]])
def test_fuselage_drag_eq_5_1(v_body):
    """Fuselage drag (eq 5.1): magnitude 0.5 rho V^2 (C_D A) with (C_D A) = 0.003 m^2
    (docs/parameters.md), directed opposite the fuselage's motion through the air
    (1e-12 relative). At 7.36 m/s: 0.5 * 1.225 * 7.36^2 * 0.003 = 0.09954 N."""
    v = np.asarray(v_body, dtype=float)
    out = np.empty(3)
    loads.fuselage_drag(-v, 1.225, 0.003, out)
    speed = np.linalg.norm(v)
    assert np.linalg.norm(out) == pytest.approx(0.5 * 1.225 * speed**2 * 0.003, rel=1e-12)
    np.testing.assert_allclose(out / np.linalg.norm(out), -v / speed, atol=1e-12)
    if v_body == [7.36, 0.0, 0.0]:
        assert np.linalg.norm(out) == pytest.approx(0.09954, abs=1e-5)


def test_wing_inertia_force_eq_3_18():
    """Eq 3.18: F_zwi = -m_w r phi_ddot; m_w = 0.033 kg (thesis 1.1), r = 0.212 m,
    phi_ddot = 100 rad/s^2 gives -0.6996 N (exact arithmetic, 1e-12)."""
    assert loads.wing_inertia_force_n(0.033, 0.212, 100.0) == pytest.approx(-0.6996, rel=1e-12)
