"""The static section polar of the unsteady model (aero.polar).

A user gives the polar by what one measures on a section (a0, alpha0,
c_l,max and its angle, c_n90, eta_s, c_d0). The section's force in its
zero-lift line's axes is the attached thin section's normal force and
leading-edge suction (weight f) plus the separated flat plate's normal force
(weight 1 - f), with profile drag along the flow:

    f_static(a') = (1 + e^(-a1/S)) / (1 + e^((|a'| - a1)/S)),
    c_n = f a0 sin a' cos a' + (1 - f) c_n90 sin a',  c_c = f eta_s a0 sin^2 a',
    c_l = c_n cos a' + c_c sin a',  c_d = c_n sin a' - c_c cos a' + c_d0.

These fix c_l(alpha0) = 0, dc_l/dalpha(alpha0) = a0, c_d(alpha0) = c_d0; with
full suction the attached section is the inviscid thin section (Kutta-
Joukowski lift a0 sin a' normal to the flow, no drag); separated at 90 deg
from the zero-lift line it is Hoerner's flat plate, c_l = 0, c_d = c_d0 +
c_n90. MembranePolar must find a separation angle a1 and width S that put the
static maximum at the given (stall angle, c_l,max). The parameter sets are
inside the ranges of thin cambered plates at Re 6e4-1.2e5 (a0 4.5-6.3 /rad,
alpha0 -7..0 deg, c_l,max 1.0-1.5, stall 10-16 deg, c_n90 1.6-2.0, eta_s
0.5-1, c_d0 0.015-0.05, inside the vehicle file's [unsteady] bounds); a late
stall at a low c_l,max is outside the family (the attached branch would have
to bend over far before the stall angle), and so is any c_l,max below
c_n90 / 2, so the sets are combinations that construct.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from aero.errors import ParameterError
from aero.polar import MembranePolar, attached_fraction

# (a0 /rad, alpha0 deg, c_l,max, stall deg from the chord, c_n90, eta_s, c_d0)
SETS = [
    (5.9, -3.0, 1.2, 12.0, 1.98, 0.9, 0.025),     # the vehicle file's section
    (4.5, -7.0, 1.0, 10.0, 1.98, 0.9, 0.025),     # low slope, strong camber, early stall
    (5.4, -7.0, 1.5, 16.0, 1.6, 0.5, 0.05),       # high c_l,max at a late stall
    (6.3, 0.0, 1.0, 13.0, 1.6, 1.0, 0.015),       # flat plate
    (6.3, -7.0, 1.5, 10.0, 2.0, 0.75, 0.02),      # steep slope, early stall
    (4.5, -3.0, 1.2, 16.0, 1.98, 0.9, 0.03),
    (5.4, -3.0, 1.0, 10.0, 1.8, 0.9, 0.025),
    (6.3, -3.0, 1.5, 16.0, 2.0, 0.6, 0.04),
]
IDS = [f"a0={s[0]:g}-alpha0={s[1]:g}-clmax={s[2]:g}-stall={s[3]:g}" for s in SETS]


def _polar(a0, alpha0_deg, cl_max, stall_deg, cn90, eta, cd0, stall=True):
    return MembranePolar(a0, math.radians(alpha0_deg), cl_max, math.radians(stall_deg), cn90, eta, cd0, stall)


@pytest.fixture(scope="module", params=SETS, ids=IDS)
def case(request):
    s = request.param
    return s, _polar(*s)


def _cl(p, alpha_rad):
    return float(p.coefficients(alpha_rad)[0][0])


def _cd(p, alpha_rad):
    return float(p.coefficients(alpha_rad)[1][0])


def test_peak_is_at_the_stall_angle_with_cl_max(case):
    """The static maximum is where the user put it: peak() at stall_aoa_rad
    to 0.01 deg with c_l = c_l,max to 1e-6. Checked also without peak()'s
    own grid: a bounded scalar maximisation of c_l within +-3 deg of the
    stall angle finds it to 0.01 deg, and on a 0.01 deg grid over the whole
    circle, -180 ... 180 deg, no angle has c_l above c_l,max + 1e-9 (the
    separated plate's own maximum, c_n90/2 at 45 deg, stays below)."""
    (a0, alpha0, cl_max, stall, *_), p = case
    a_peak, cl_peak = p.peak()
    assert math.degrees(a_peak) == pytest.approx(stall, abs=0.01)
    assert cl_peak == pytest.approx(cl_max, abs=1e-6)
    s = math.radians(stall)
    r = minimize_scalar(lambda a: -_cl(p, a), bounds=(s - math.radians(3.0), s + math.radians(3.0)),
                        method="bounded", options={"xatol": 1e-10})
    assert math.degrees(r.x) == pytest.approx(stall, abs=0.01)
    assert -r.fun == pytest.approx(cl_max, abs=1e-6)
    cl, _ = p.coefficients(np.radians(np.arange(-180.0, 180.0, 0.01)))
    assert cl.max() <= cl_max + 1e-9


def test_zero_lift_line(case):
    """At alpha0 the section carries no lift, c_l = 0 exactly (sin 0 = 0),
    and its drag is the profile drag, c_d = c_d0 exactly."""
    (_, alpha0, _, _, _, _, cd0), p = case
    a = math.radians(alpha0)
    assert _cl(p, a) == 0.0
    assert _cd(p, a) == cd0


def test_lift_slope_at_zero_lift_is_a0(case):
    """dc_l/dalpha at alpha0 = a0 (the attached thin section, f = 1 there),
    by a central difference with h = 1e-8 rad: to 1e-6 relative. The error
    budget: h^2/6 = 2e-17 from the sine; f_static has a kink at a' = 0 of
    slope |f'(0)| < 2 /rad, weighted by sin h, an O(h) = 2e-8 error; rounding
    of alpha0 + h, eps |alpha0| / h ~ 1e-9."""
    (a0, alpha0, *_), p = case
    a, h = math.radians(alpha0), 1e-8
    slope = (_cl(p, a + h) - _cl(p, a - h)) / (2.0 * h)
    assert slope == pytest.approx(a0, rel=1e-6)


def test_separated_flat_plate_at_ninety_degrees(case):
    """At 90 deg from the zero-lift line the flow is separated (f_static < 1e-4
    there, checked) and the section is Hoerner's flat plate normal to the flow:
    no lift and drag c_d0 + c_n90. The attached part left, f = f_static(90 deg),
    bounds the deviations: its force is at most f a0 (normal force and
    suction), and it replaces f c_n90 of the plate's, so |c_l| <= f a0 and
    |c_d - (c_d0 + c_n90)| <= f (a0 + c_n90), each + 1e-12 for rounding
    (cos 90 deg = 6e-17)."""
    (a0, alpha0, _, _, cn90, _, cd0), p = case
    f90 = attached_fraction(math.pi / 2.0, p.separation_aoa_rad, p.separation_width_rad)
    assert 0.0 <= f90 < 1e-4
    a = math.radians(alpha0) + math.pi / 2.0
    assert abs(_cl(p, a)) <= f90 * a0 + 1e-12
    assert abs(_cd(p, a) - (cd0 + cn90)) <= f90 * (a0 + cn90) + 1e-12


@pytest.mark.parametrize("s", SETS[:4], ids=IDS[:4])
def test_unstalled_section_with_full_suction_is_the_inviscid_thin_section(s):
    """stall=False, eta_s = 1: the attached thin section of potential flow at
    every angle, -180 ... 180 deg: lift a0 sin(alpha - alpha0) normal to the
    flow (Kutta-Joukowski; the flat plate's 2 pi sin alpha for a0 = 2 pi) and
    no drag but the profile drag, c_d = c_d0, to 1e-12."""
    a0, alpha0, cl_max, stall_deg, cn90, _, cd0 = s
    p = _polar(a0, alpha0, cl_max, stall_deg, cn90, 1.0, cd0, stall=False)
    alpha = np.radians(np.linspace(-180.0, 180.0, 3601))
    cl, cd = p.coefficients(alpha)
    sp = np.sin(alpha - math.radians(alpha0))
    np.testing.assert_allclose(cl, a0 * sp, rtol=0, atol=1e-12)
    np.testing.assert_allclose(cd, cd0, rtol=0, atol=1e-12)


@pytest.mark.parametrize("s", SETS[:4], ids=IDS[:4])
def test_unstalled_section_loses_the_suction_it_lacks(s):
    """stall=False, eta_s < 1: the attached normal force a0 sin a' cos a' with
    only eta_s of the leading-edge suction a0 sin^2 a' (DeLaurier 1993's
    attached section): the suction lost, (1 - eta_s) a0 sin^2 a' along the
    chord, takes (1 - eta_s) a0 sin^3 a' off the lift and adds
    (1 - eta_s) a0 sin^2 a' cos a' to the drag:
    c_l = a0 sin a' (cos^2 a' + eta_s sin^2 a'),
    c_d = c_d0 + (1 - eta_s) a0 sin^2 a' cos a', at every angle, to 1e-12.
    (For small a' the drag is (1 - eta_s) c_l^2 / a0, the lost-suction drag.)"""
    a0, alpha0, cl_max, stall_deg, cn90, eta, cd0 = s
    eta = min(eta, 0.8)
    p = _polar(a0, alpha0, cl_max, stall_deg, cn90, eta, cd0, stall=False)
    alpha = np.radians(np.linspace(-180.0, 180.0, 3601))
    cl, cd = p.coefficients(alpha)
    ap = alpha - math.radians(alpha0)
    sp, cp = np.sin(ap), np.cos(ap)
    np.testing.assert_allclose(cl, a0 * sp * (cp ** 2 + eta * sp ** 2), rtol=0, atol=1e-12)
    np.testing.assert_allclose(cd, cd0 + (1.0 - eta) * a0 * sp ** 2 * cp, rtol=0, atol=1e-12)


@pytest.mark.parametrize("s", [
    (6.3, -7.0, 1.0, 16.0, 1.98, 0.9, 0.025),     # late stall, low c_l,max: no smooth stall reaches it
    (5.4, -3.0, 1.0, 16.0, 1.98, 0.9, 0.025),
    (4.5, -3.0, 1.5, 10.0, 1.98, 0.9, 0.025),     # c_l,max above 0.97 a0 sin(stall - alpha0): unreachable
    (6.3, 0.0, 1.5, 10.0, 1.98, 0.9, 0.025),
], ids=["late-low-1", "late-low-2", "high-early-1", "high-early-2"])
def test_unreachable_polar_is_a_one_line_parameter_error(s):
    """A combination the family cannot construct raises aero.errors.ParameterError
    whose message is one line (the command line shows it as it is) naming the
    polar."""
    with pytest.raises(ParameterError) as e:
        _polar(*s)
    text = str(e.value)
    assert "\n" not in text and text.strip() == text and "polar" in text


@pytest.mark.parametrize("stall_deg", [8.0, 12.0, 16.0])
def test_cl_max_below_the_separated_plates_maximum_is_unreachable(stall_deg):
    """c_l,max = 0.9 < c_n90 / 2 = 0.99: the fully separated plate alone,
    c_n90 sin a' cos a', reaches c_n90 / 2 at 45 deg, so no stall angle or
    camber can make 0.9 the static maximum: a one-line ParameterError (a0
    5.9 /rad, alpha0 -3 deg, the vehicle file's section otherwise)."""
    with pytest.raises(ParameterError) as e:
        _polar(5.9, -3.0, 0.9, stall_deg, 1.98, 0.9, 0.025)
    assert "\n" not in str(e.value)


def test_attached_fraction_is_one_at_zero_and_falls_with_angle(case):
    """f_static = 1 at a' = 0 exactly (Kirchhoff: fully attached), symmetric in
    a', strictly decreasing in |a'| on 0 ... 180 deg (0.05 deg grid, wherever it
    is above 1e-300), within [0, 1], and 0.5 (1 + e^(-a1/S)) at |a'| = a1 (the
    module docstring's half-way point), to 1e-14."""
    _, p = case
    a1, S = p.separation_aoa_rad, p.separation_width_rad
    assert attached_fraction(0.0, a1, S) == 1.0
    a = np.radians(np.arange(0.0, 180.0, 0.05))
    f = np.array([attached_fraction(x, a1, S) for x in a])
    f_neg = np.array([attached_fraction(-x, a1, S) for x in a])
    np.testing.assert_array_equal(f, f_neg)
    assert np.all((f >= 0.0) & (f <= 1.0))
    live = f[:-1] > 1e-300
    assert np.all(np.diff(f)[live] < 0.0)
    assert attached_fraction(a1, a1, S) == pytest.approx(0.5 * (1.0 + math.exp(-a1 / S)), rel=1e-14)
