"""Flap kinematics (thesis eq 3.1) and wing strip geometry (eqs 3.2-3.4).

docs/model.md: phi_w range about -21.6 deg to +26.7 deg; the series starts
near its top; root chord about 0.204 m, tip 0.073 m, one wing's area about
0.0829 m^2, mean chord about 0.182 m, area centroid about 0.212 m.
"""
from __future__ import annotations

import numpy as np
import pytest
from conftest import (
    THESIS_A,
    THESIS_B,
    THESIS_CHORD_POLY,
    THESIS_SPAN_FIT,
    thesis_chord_of_section,
    thesis_phi,
    thesis_phi_ddot,
    thesis_phi_dot,
)

from aero.geometry import ChordLaw
from aero.kinematics import FlapKinematics
from fwuav_mj.vehicle.aero_model import flap_kinematics

F = 2.8  # Hz, thesis section 3.4.1 validation case


@pytest.fixture(scope="module")
def kin():
    return FlapKinematics(THESIS_A, THESIS_B, F)


@pytest.fixture(scope="module")
def law():
    A, B, C = THESIS_SPAN_FIT
    return ChordLaw(A, B, C, THESIS_CHORD_POLY, 50)


def test_vehicle_kinematics_are_eq_3_1(vehicle):
    """The vehicle file's flap law is eq 3.1: a0 = -0.009228, a1 = 0.4244,
    b1 = 0.04015, a2 = 0.0668, b2 = -0.0109, a3 = -0.01609, b3 = 0.004194 (exact)."""
    k = flap_kinematics(vehicle, F)
    assert tuple(k.fourier_a_rad) == THESIS_A
    assert tuple(k.fourier_b_rad) == THESIS_B


def test_flap_range(kin):
    """Over one cycle phi_w spans -21.6 deg ... +26.7 deg (docs/model.md,
    from eq 3.1), to 0.1 deg; the code's angle equals eq 3.1 written out to 1e-12 rad."""
    t = np.linspace(0.0, kin.period_s, 20001)
    phi = kin.angle_rad(t)
    np.testing.assert_allclose(phi, thesis_phi(t, F), rtol=0, atol=1e-12)
    assert np.degrees(phi.min()) == pytest.approx(-21.6, abs=0.1)
    assert np.degrees(phi.max()) == pytest.approx(26.7, abs=0.1)


def test_rate_and_accel_are_exact_derivatives(kin):
    """phi_w_dot and phi_w_ddot equal the analytic derivatives of eq 3.1 (written
    by hand) to 1e-12 relative to their peaks, and central differences of the
    angle (h = 1e-6 s, truncation ~ h^2 phi'''/6 < 1e-8) to 1e-6."""
    t = np.linspace(0.0, 2.0 * kin.period_s, 997)
    rate, acc = kin.rate_radps(t), kin.accel_radps2(t)
    r_ref, a_ref = thesis_phi_dot(t, F), thesis_phi_ddot(t, F)
    np.testing.assert_allclose(rate, r_ref, rtol=0, atol=1e-12 * np.abs(r_ref).max())
    np.testing.assert_allclose(acc, a_ref, rtol=0, atol=1e-12 * np.abs(a_ref).max())
    h = 1e-6
    fd_rate = (kin.angle_rad(t + h) - kin.angle_rad(t - h)) / (2 * h)
    fd_acc = (kin.rate_radps(t + h) - kin.rate_radps(t - h)) / (2 * h)
    np.testing.assert_allclose(rate, fd_rate, rtol=0, atol=1e-6 * np.abs(rate).max())
    np.testing.assert_allclose(acc, fd_acc, rtol=0, atol=1e-6 * np.abs(acc).max())
    phi, phi_dot, phi_ddot = kin.state(t)
    np.testing.assert_array_equal(phi_dot, rate)
    np.testing.assert_array_equal(phi_ddot, acc)


def _bisect(f, lo, hi, n=200):
    flo = f(lo)
    for _ in range(n):
        mid = 0.5 * (lo + hi)
        fm = f(mid)
        if np.sign(fm) == np.sign(flo):
            lo, flo = mid, fm
        else:
            hi = mid
    return 0.5 * (lo + hi)


def test_series_starts_at_top_of_stroke(kin):
    """docs/frames.md: at t = 0 the series is near its maximum. phi_w_dot(0)
    = w (b1 + 2 b2 + 3 b3) > 0 and changes sign + to - within the first 2 % of the
    cycle (top reversal, start of the downstroke phi_w_dot < 0); phi_w there is
    the cycle maximum (+26.7 deg, 0.1 deg). reversal_phases() gives this top and the
    bottom (- to +) crossing of the hand-written derivative to 1e-9 of a cycle."""
    T = kin.period_s
    w = 2 * np.pi * F
    assert kin.rate_radps(0.0) == pytest.approx(w * (THESIS_B[0] + 2 * THESIS_B[1] + 3 * THESIS_B[2]), rel=1e-12)
    assert kin.rate_radps(0.0) > 0.0 and kin.rate_radps(0.02 * T) < 0.0
    t_top = _bisect(lambda t: thesis_phi_dot(t, F), 0.0, 0.02 * T)
    assert np.degrees(thesis_phi(t_top, F)) == pytest.approx(26.7, abs=0.1)
    tt = np.linspace(0.0, T, 20001)
    assert thesis_phi(t_top, F) >= thesis_phi(tt, F).max() - 1e-12
    # bottom: the - to + crossing of phi_dot, searched on a grid then bisected
    r = thesis_phi_dot(tt, F)
    i = np.nonzero((r[:-1] < 0) & (r[1:] >= 0))[0]
    assert i.size == 1
    t_bot = _bisect(lambda t: thesis_phi_dot(t, F), tt[i[0]], tt[i[0] + 1])
    assert np.degrees(thesis_phi(t_bot, F)) == pytest.approx(-21.6, abs=0.1)
    top, bottom = kin.reversal_phases()
    assert top == pytest.approx(t_top / T, abs=1e-9)
    assert bottom == pytest.approx(t_bot / T, abs=1e-9)
    # between the reversals the wing goes down (phi_dot < 0), then up
    mid_down = 0.5 * (top + bottom) * T
    mid_up = (0.5 * (bottom + top + 1.0) % 1.0) * T
    assert kin.rate_radps(mid_down) < 0.0 < kin.rate_radps(mid_up)


def test_flap_law_scales_with_frequency():
    """Eq 3.1 depends on t only through w t = 2 pi f t: phi at f = 3.5 Hz and time
    t equals phi at 2.8 Hz and time 3.5 t / 2.8 (to 1e-12 rad); rates scale with f."""
    k1 = FlapKinematics(THESIS_A, THESIS_B, 2.8)
    k2 = FlapKinematics(THESIS_A, THESIS_B, 3.5)
    t = np.linspace(0.0, 0.3, 101)
    np.testing.assert_allclose(k2.angle_rad(t), k1.angle_rad(t * 3.5 / 2.8), rtol=0, atol=1e-12)
    np.testing.assert_allclose(k2.rate_radps(t), k1.rate_radps(t * 3.5 / 2.8) * 3.5 / 2.8,
                               rtol=1e-10, atol=1e-10)


def test_root_and_tip_chord(law):
    """Eq 3.4 by hand: c(1) = A + B + C + D + E + F = 0.20380 m (root) and
    c(51) = 0.07308 m (tip); docs/model.md: root about 0.2038, tip about 0.0731 (1e-4 m).
    The chord law gives them at sections 1 and 51 to 1e-12 m, and at y = 0 and
    y = y(51) (eq 3.3 inverted) to 1e-12 m and 1e-4 m: 50 B = 1.571 lies 2e-4 rad
    past pi/2, so y(s) is not invertible at s = 51 and the inverse returns
    s = 50.987 (chord 1.5e-5 m off), below the 4 digits the thesis gives."""
    A, B, C, D, E, F_ = THESIS_CHORD_POLY
    root = A + B + C + D + E + F_
    tip = A * 51**5 + B * 51**4 + C * 51**3 + D * 51**2 + E * 51 + F_
    assert root == pytest.approx(0.2038, abs=1e-4)
    assert tip == pytest.approx(0.0731, abs=1e-4)
    assert law.chord_of_section(1.0) == pytest.approx(root, abs=1e-12)
    assert law.chord_of_section(51.0) == pytest.approx(tip, abs=1e-12)
    sa, sb, sc = THESIS_SPAN_FIT
    assert law.chord_of_y(0.0) == pytest.approx(root, abs=1e-12)
    assert law.chord_of_y(sa * np.sin(sb * 51 + sc)) == pytest.approx(tip, abs=1e-4)


def test_strip_edges_are_eq_3_3_at_50(law):
    """At N = 50 the strip edges are eq 3.3, y(s) = 0.4544 sin(0.03142 s - 0.03142),
    at s = 1 ... 51 (to 1e-15 m): the thesis numbers exactly. Root at 0, tip at
    0.4544 m (to 1e-7 m, since 50 B = 1.571 is 2e-4 rad past pi/2)."""
    A, B, C = THESIS_SPAN_FIT
    g = law.strips(50)
    s = np.arange(1, 52, dtype=float)
    np.testing.assert_allclose(g.edges_m, A * np.sin(B * s + C), rtol=0, atol=1e-15)
    assert g.edges_m[0] == 0.0
    assert g.edges_m[-1] == pytest.approx(0.4544, abs=1e-7)
    np.testing.assert_allclose(g.width_m, np.diff(g.edges_m), rtol=0, atol=1e-15)
    # chords are eq 3.4 at each station's section number (eq 3.3 inverted)
    s_station = (np.arcsin(g.y_m / A) - C) / B
    np.testing.assert_allclose(g.chord_m, thesis_chord_of_section(s_station), rtol=0, atol=1e-12)


def test_wing_area_mean_chord_centroid(law):
    """One wing's area at 50 strips: 0.0829 m^2 (docs/model.md) within 0.5 %,
    and within 0.5 % of the integral of c dy from eqs 3.3-3.4 (independent
    trapezoid quadrature over s, 20 001 points); mean chord 0.182 m and area
    centroid 0.212 m (docs/model.md) within 0.5 %."""
    A, B, C = THESIS_SPAN_FIT
    g = law.strips(50)
    s = np.linspace(1.0, 51.0, 20001)
    dyds = A * B * np.cos(B * s + C)
    c = thesis_chord_of_section(s)
    area_ref = np.trapezoid(c * dyds, s)
    centroid_ref = np.trapezoid(c * dyds * A * np.sin(B * s + C), s) / area_ref
    assert g.area_m2 == pytest.approx(0.0829, rel=5e-3)
    assert g.area_m2 == pytest.approx(area_ref, rel=5e-3)
    assert g.mean_chord_m == pytest.approx(0.182, rel=5e-3)
    assert g.centroid_m == pytest.approx(0.212, rel=5e-3)
    assert g.centroid_m == pytest.approx(centroid_ref, rel=5e-3)


@pytest.mark.parametrize("n", [20, 200])
def test_other_strip_counts_same_wing(law, n):
    """Other strip counts are the same wing (docs/model.md, normalised section
    coordinate): area within 1 % of the 50-strip area, same root (0) and tip
    (eq 3.3 at s = 51) to 1e-15 m, N strips, widths summing to the semi-span."""
    A, B, C = THESIS_SPAN_FIT
    g50, g = law.strips(50), law.strips(n)
    assert g.area_m2 == pytest.approx(g50.area_m2, rel=1e-2)
    assert g.y_m.shape == g.width_m.shape == g.chord_m.shape == (n,)
    assert g.edges_m[0] == pytest.approx(0.0, abs=1e-15)
    assert g.edges_m[-1] == pytest.approx(A * np.sin(51 * B + C), abs=1e-15)
    assert np.sum(g.width_m) == pytest.approx(A * np.sin(51 * B + C), rel=1e-12)
