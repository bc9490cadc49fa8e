"""Full-span lifting line (aero.lifting_line), docs/model.md item 3.

References: Prandtl's lifting-line theory for an elliptic planform (e.g.
Anderson, Fundamentals of Aerodynamics, sec. 5.3): uniform downwash,
CL_alpha = a0 / (1 + a0 / (pi AR)), CDi = CL^2 / (pi AR), with AR = b^2 / S and
S = pi b c0 / 4. Glauert's collocation (thesis eq 3.2).
"""
from __future__ import annotations

import numpy as np
import pytest

from aero.lifting_line import LiftingLine

SEMI = 0.45          # m, semi span of the test wings (about Cleo's 0.4544 m)
C0 = 0.20            # m, root chord of the elliptic wing
A0 = 2.0 * np.pi     # 1/rad, thin-aerofoil section lift slope
RHO = 1.225          # kg/m^3
V = 7.0              # m/s
ALPHA = np.radians(5.0)


def elliptic(y):
    return C0 * np.sqrt(1.0 - (np.asarray(y) / SEMI) ** 2)


def elliptic_coefficients(n):
    """CL and CDi of the elliptic wing from the strip forces, and the analytic ones.

    Lift per span rho V Gamma, induced drag per span rho w Gamma (w = alpha_i V),
    summed with the strip widths; S = pi b c0 / 4 analytic.
    """
    ll = LiftingLine.from_chord(SEMI, elliptic, n, A0)
    gamma, alpha_i = ll.solve(ALPHA, V)
    w = alpha_i * V
    lift = np.sum(RHO * V * gamma * ll.width_m)
    drag_i = np.sum(RHO * w * gamma * ll.width_m)
    b = 2.0 * SEMI
    S = np.pi * b * C0 / 4.0
    AR = b * b / S
    q = 0.5 * RHO * V * V
    CL, CDi = lift / (q * S), drag_i / (q * S)
    CL_exact = A0 / (1.0 + A0 / (np.pi * AR)) * ALPHA
    return CL, CDi, CL_exact, CL ** 2 / (np.pi * AR), AR, alpha_i


def test_elliptic_wing_lift_and_induced_drag_at_50_strips():
    """Elliptic planform, 50 strips per wing: CL_alpha = a0/(1 + a0/(pi AR)) and
    CDi = CL^2/(pi AR) (Prandtl) within 0.5 %; the induced angle is uniform and
    equal to CL/(pi AR) (elliptic loading) within 0.5 %."""
    CL, CDi, CL_exact, CDi_exact, AR, alpha_i = elliptic_coefficients(50)
    assert CL == pytest.approx(CL_exact, rel=5e-3)
    assert CDi == pytest.approx(CDi_exact, rel=5e-3)
    assert CDi == pytest.approx(CL_exact ** 2 / (np.pi * AR), rel=5e-3)
    np.testing.assert_allclose(alpha_i, CL_exact / (np.pi * AR), rtol=5e-3)


def test_elliptic_wing_error_decreases_with_strips():
    """The CL and CDi errors against Prandtl's elliptic-wing result fall
    monotonically for 10, 25, 50, 100 strips per wing (convergent discretisation),
    and are below 0.5 % from 50 strips on."""
    errs_cl, errs_cd = [], []
    for n in (10, 25, 50, 100):
        CL, CDi, CL_exact, CDi_exact, _, _ = elliptic_coefficients(n)
        errs_cl.append(abs(CL / CL_exact - 1.0))
        errs_cd.append(abs(CDi / CDi_exact - 1.0))
    assert all(b < a for a, b in zip(errs_cl, errs_cl[1:])), errs_cl
    assert all(b < a for a, b in zip(errs_cd, errs_cd[1:])), errs_cd
    assert max(errs_cl[2:]) < 5e-3 and max(errs_cd[2:]) < 5e-3


def tapered(y):
    return 0.20 - 0.12 * np.abs(np.asarray(y)) / SEMI


def direct_solve(theta, chord, alpha, speed, a0, semi, U=8.0):
    """Independent Glauert collocation solve, written from the equations.

    At each station k: Gamma_k = 0.5 a0 c_k (alpha_k V_k - w_k), with
    Gamma = 2 b U sum_n A_n sin(n theta), w = U sum_n n A_n sin(n theta)/sin(theta),
    2N terms; U is an arbitrary reference speed (the result must not depend on it).
    """
    b = 2.0 * semi
    m = theta.size
    n = np.arange(1, m + 1)
    sin_nt = np.sin(np.outer(theta, n))
    gamma_rows = 2.0 * b * U * sin_nt                                # Gamma = rows @ A
    w_rows = U * sin_nt * n[None, :] / np.sin(theta)[:, None]        # w = rows @ A
    lhs = gamma_rows + 0.5 * a0 * chord[:, None] * w_rows
    rhs = 0.5 * a0 * chord * alpha * speed
    coeffs = np.linalg.solve(lhs, rhs)
    return gamma_rows @ coeffs, w_rows @ coeffs


@pytest.mark.parametrize("U", [3.0, 8.0])
def test_solve_matches_direct_collocation_with_spanwise_speed(U):
    """Rolling/flapping wing: V_k = 7 + 3 y_k/s (4 ... 10 m/s across the span) and
    a spanwise-varying alpha on a tapered wing. solve() equals an independent
    collocation solve (numpy.linalg.solve of Gamma_k = 0.5 a0 c_k (alpha_k V_k - w_k)
    with the Glauert series, 2N terms) to 1e-9 relative to the peak. The
    reference speed U of the series must not matter."""
    n = 20
    ll = LiftingLine.from_chord(SEMI, tapered, n, 5.5)
    y = ll.y_m
    theta = np.arccos(y / SEMI)
    chord = tapered(y)
    speed = 7.0 + 3.0 * y / SEMI
    alpha = np.radians(4.0) + np.radians(3.0) * y / SEMI + 0.02 * np.cos(3.0 * theta)
    gamma_ref, w_ref = direct_solve(theta, chord, alpha, speed, 5.5, SEMI, U)
    gamma, alpha_i = ll.solve(alpha, speed)
    np.testing.assert_allclose(gamma, gamma_ref, rtol=0, atol=1e-9 * np.max(np.abs(gamma_ref)))
    np.testing.assert_allclose(alpha_i * speed, w_ref, rtol=0, atol=1e-9 * np.max(np.abs(w_ref)))
    # The solution obeys the local section law Gamma = 0.5 a0 c (alpha V - w).
    np.testing.assert_allclose(gamma, 0.5 * 5.5 * chord * (alpha * speed - alpha_i * speed),
                               rtol=0, atol=1e-9 * np.max(np.abs(gamma)))


def test_antisymmetric_load_gives_no_net_lift():
    """A rolling wing at zero mean AoA (alpha proportional to y, uniform V) carries
    an antisymmetric circulation: Gamma(-y) = -Gamma(y) to 1e-12 relative, net lift
    zero (symmetry of the lifting-line equations)."""
    ll = LiftingLine.from_chord(SEMI, tapered, 30, A0)
    alpha = 0.1 * ll.y_m / SEMI
    gamma, _ = ll.solve(alpha, 7.0)
    scale = np.max(np.abs(gamma))
    assert scale > 0.0
    np.testing.assert_allclose(gamma[::-1], -gamma, rtol=0, atol=1e-12 * scale)
    assert abs(np.sum(gamma * ll.width_m)) < 1e-12 * scale * 2 * SEMI


@pytest.mark.parametrize("n", [4, 10, 50])
def test_station_layout(n):
    """2N stations, all attributes (2N,); stations at uniform Glauert angles
    theta_k = (k + 1/2) pi / (2N) (eq 3.2, midpoints of N equal steps per wing),
    y_m = (b/2) cos theta_k symmetric about the centre line, left (+y) first;
    widths sum to the full span b = 2 s."""
    ll = LiftingLine.from_chord(SEMI, elliptic, n, A0)
    for name in ("y_m", "chord_m", "width_m", "theta_rad"):
        assert getattr(ll, name).shape == (2 * n,), name
    assert ll.G.shape == ll.W.shape == (2 * n, 2 * n)
    theta = (np.arange(2 * n) + 0.5) * np.pi / (2 * n)
    np.testing.assert_allclose(ll.theta_rad, theta, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ll.y_m, SEMI * np.cos(theta), rtol=0, atol=1e-12)
    np.testing.assert_allclose(ll.y_m[::-1], -ll.y_m, rtol=0, atol=1e-12)
    assert np.all(ll.y_m[:n] > 0) and np.all(ll.y_m[n:] < 0)
    assert np.sum(ll.width_m) == pytest.approx(2.0 * SEMI, rel=1e-12)
    np.testing.assert_allclose(ll.chord_m, elliptic(ll.y_m), rtol=1e-12)
    # root-to-tip index lists run from the centre line outwards on each side
    np.testing.assert_allclose(np.abs(ll.y_m[ll.left_root_to_tip]), np.sort(np.abs(ll.y_m[:n])))
    np.testing.assert_allclose(np.abs(ll.y_m[ll.right_root_to_tip]), np.sort(np.abs(ll.y_m[n:])))


@pytest.mark.parametrize("n", [4, 13, 50])
def test_downwash_follows_from_the_section_law(n):
    """W = I - diag(2 / (a0 c)) G: each station's section law
    Gamma = 0.5 a0 c (alpha_g V - w), so the kernels take w from G alone
    (LiftingLine.downwash_per_circulation). Equal to round-off for a tapered
    wing and any right-hand side."""
    ll = LiftingLine.from_chord(SEMI, lambda y: 0.25 - 0.15 * y / SEMI, n, 5.9)
    rhs = np.random.default_rng(n).standard_normal(2 * n)
    w = ll.W @ rhs
    w_from_gamma = rhs - ll.downwash_per_circulation * (ll.G @ rhs)
    np.testing.assert_allclose(w_from_gamma, w, rtol=0, atol=1e-12 * np.abs(rhs).max())
    np.testing.assert_allclose(ll.downwash_per_circulation, 2.0 / (5.9 * ll.chord_m), rtol=1e-15)
