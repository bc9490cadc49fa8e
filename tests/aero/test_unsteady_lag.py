"""The unsteady model's wake lag and nonlinear lifting line (aero.lag,
aero.unsteady).

References: Theodorsen's function C(k) = H1(k) / (H1(k) + i H0(k)) (Hankel
functions of the second kind, aero.wagner.theodorsen); Jones' (1938)
exponential Wagner function phi(s) = 1 - 0.165 e^(-0.0455 s) - 0.335 e^(-0.3 s),
s = 2 V t / c; Jones' (1940) finite-span form as DeLaurier (1993, "An
aerodynamic model for flapping-wing flight", Aeronautical J. 97) writes it,
C'(k) = AR / (2 + AR) (F' + i G') with
    F' = 1 - C1 k^2 / (k^2 + C2^2),  G' = -C1 C2 k / (k^2 + C2^2),
    C1 = 0.5 AR / (2.32 + AR),  C2 = 0.181 + 0.772 / AR;
and the thesis model's linear lifting line (aero.lifting_line), which the
nonlinear one must reproduce for an attached section at small angles. The
constants are written out here, not imported.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from aero.lag import lag_coefficients, lag_transfer
from aero.polar import PL_ALPHA0, static_fraction
from aero.unsteady import N_SCRATCH_ROWS, N_STATES, U_MAX_ITER, U_TAU1, U_TOL, X_ATTACHED, X_LAG1, X_LAG2, unsteady_strip_loads
from aero.wagner import theodorsen
from fwuav_mj.vehicle.aero_model import wing_pair

JONES_2D = (0.165, 0.335, 0.0455, 0.3)      # A1, A2, b1, b2 (Jones 1938)
ANGLE_LAG = 0.0                              # the lag vector's last entry: not the vortex wake
V = 7.0                                      # m/s, Cleo's airspeed
SCRATCH_ROWS = N_SCRATCH_ROWS + 2     # rows of the kernel's scratch: more than it uses
RHO = 1.225


def _delaurier(ar):
    return 0.5 * ar / (2.32 + ar), 0.181 + 0.772 / ar


@pytest.fixture(scope="module")
def unsteady_vehicle(vehicle):
    return vehicle.for_model("unsteady")


@pytest.fixture(scope="module")
def wing(unsteady_vehicle):
    """The shipped vehicle's unsteady wing pair (2 x 50 strips) at 3 Hz."""
    return wing_pair(unsteady_vehicle, 3.0)


def _uniform(wing, alpha_rad, speed=V):
    """Uniform flow at alpha from the chord, no twist, pitch rate or heave."""
    n = wing.n_stations
    u_x = np.full(n, -speed * math.cos(alpha_rad))
    u_z = np.full(n, speed * math.sin(alpha_rad))
    return u_x, u_z, np.zeros(n), np.zeros(n), np.zeros(n)


def _loads(wing, flow, states, polar, lag, solver, correction=None):
    """aero.unsteady.unsteady_strip_loads called directly; returns
    (iterations, outputs dict, rates (N_STATES, 2N), correction)."""
    n = wing.n_stations
    u_x, u_z, twist, pitch_rate, hddot = flow
    corr = np.zeros(n) if correction is None else correction
    o = {k: np.empty(n) for k in ("f_x", "f_z", "am_z", "am_y", "gamma", "alpha_i", "alpha_e", "speed", "alpha_qs",
                                  "cl")}
    rates = np.empty((N_STATES, n))
    it = unsteady_strip_loads(u_x, u_z, twist, pitch_rate, hddot, np.zeros(4), np.ascontiguousarray(states),
                              wing.solve_halves, wing.line.tilt_halves, wing.wake_v, wing.wake_ut, wing.w_per_gamma,
                              wing.chord_m, wing.width_m, RHO, polar, lag, solver, corr, o["f_x"], o["f_z"], o["am_z"],
                              o["am_y"], o["gamma"],
                              o["alpha_i"], o["alpha_e"], o["speed"], o["alpha_qs"], o["cl"], rates,
                              np.zeros((SCRATCH_ROWS, n)))
    return it, o, rates, corr


# ------------------------------------------------------------ frequency domain

@pytest.mark.parametrize("k", [0.1, 0.3])
def test_jones_2d_lag_is_theodorsen(k):
    """The "jones-2d" lag is the 2-D limit: lag_transfer(k) = Theodorsen's
    C(k) within 2 % in magnitude and 2 deg in phase at k = 0.1 and 0.3 (Jones'
    fit is good to about 1 % there), and its coefficients are Jones' (1938)
    A = (0.165, 0.335), b = (0.0455, 0.3) exactly."""
    lag = lag_coefficients("jones-2d", 5.0)
    np.testing.assert_array_equal(lag, (*JONES_2D, ANGLE_LAG))
    H, C = lag_transfer(lag, k), theodorsen(k)
    assert abs(H) == pytest.approx(abs(C), rel=0.02)
    assert math.degrees(np.angle(H)) == pytest.approx(math.degrees(np.angle(C)), abs=2.0)


@pytest.mark.parametrize("ar", [3.0, 5.0, 8.0, 20.0])
def test_finite_span_lag_is_delauriers_f_and_g(ar):
    """"finite-span": one state with A1 = C1 = 0.5 AR / (2.32 + AR),
    b1 = C2 = 0.181 + 0.772 / AR, A2 = 0 (DeLaurier 1993), to 1e-15, and
    lag_transfer(k) = F' + i G' to 1e-14 for k = 0.01 ... 2."""
    c1, c2 = _delaurier(ar)
    lag = lag_coefficients("finite-span", ar)
    assert lag[0] == pytest.approx(c1, rel=1e-15) and lag[2] == pytest.approx(c2, rel=1e-15)
    assert lag[1] == 0.0
    k = np.geomspace(0.01, 2.0, 41)
    F = 1.0 - c1 * k ** 2 / (k ** 2 + c2 ** 2)
    G = -c1 * c2 * k / (k ** 2 + c2 ** 2)
    np.testing.assert_allclose(lag_transfer(lag, k), F + 1j * G, rtol=0, atol=1e-14)


def test_quasi_steady_lag_has_no_lag_and_unknown_kind_is_refused():
    """"quasi-steady": alpha_circ = alpha_qs at every k (transfer 1 exactly);
    an unknown kind is a ValueError naming the kinds."""
    lag = lag_coefficients("quasi-steady", 5.0)
    np.testing.assert_array_equal(lag_transfer(lag, np.geomspace(1e-3, 1e3, 13)), 1.0)
    with pytest.raises(ValueError, match="jones-2d"):
        lag_coefficients("theodorsen", 5.0)


# ------------------------------------------------------------- time domain

@pytest.mark.parametrize("kind", ["jones-2d", "finite-span"])
def test_strip_rates_are_the_lag_and_stall_equations(wing, kind):
    """At arbitrary states (x1, x2, f) in uniform flow V = 7 m/s at alpha = 4
    deg, no twist, pitch rate or heave, unsteady_strip_loads returns
    alpha_qs = alpha (the 3/4-chord angle of a non-pitching section, to
    1e-15), the lag rates dx_i/dt = b_i (2V/c) (A_i alpha_qs - x_i) with the
    kind's coefficients written out (Jones 1938; DeLaurier 1993), and the
    Goman-Khrabrov rate df/dt = (2V/c) / tau1 (f_static(alpha_e') - f) (no
    alpha_dot), each to 1e-12 relative to the rate scale."""
    n = wing.n_stations
    alpha = math.radians(4.0)
    if kind == "jones-2d":
        A1, A2, b1, b2 = JONES_2D
    else:
        (A1, b1), A2, b2 = _delaurier(wing.aspect_ratio), 0.0, 1.0
    lag = lag_coefficients(kind, wing.aspect_ratio)
    rng = np.random.default_rng(7)
    states = np.vstack([rng.uniform(-0.05, 0.05, n), rng.uniform(-0.05, 0.05, n), rng.uniform(0.2, 1.0, n)])
    _, o, rates, _ = _loads(wing, _uniform(wing, alpha), states, wing.polar_vec, lag, wing.solver)
    np.testing.assert_allclose(o["alpha_qs"], alpha, rtol=0, atol=1e-15)
    rate = 2.0 * V / wing.chord_m
    scale = rate * 0.1
    np.testing.assert_allclose(rates[X_LAG1], b1 * rate * (A1 * alpha - states[X_LAG1]), rtol=0, atol=1e-12 * scale.max())
    np.testing.assert_allclose(rates[X_LAG2], b2 * rate * (A2 * alpha - states[X_LAG2]), rtol=0, atol=1e-12 * scale.max())
    f_static = np.array([static_fraction(a - wing.polar_vec[PL_ALPHA0], wing.polar_vec) for a in o["alpha_e"]])
    expected = rate / wing.solver[U_TAU1] * (f_static - states[X_ATTACHED])
    np.testing.assert_allclose(rates[X_ATTACHED], expected, rtol=0, atol=1e-12 * rate.max())


@pytest.mark.parametrize("kind", ["jones-2d", "finite-span"])
def test_step_response_is_wagners_function(wing, kind):
    """A step to alpha = 4 deg at t = 0 from rest (lag states 0, f = 1): the
    strip states integrated in time with the rates unsteady_strip_loads
    returns (classic RK4, h = 2.5e-4 s, 0.6 s; the rates are evaluated at each
    stage's states) give a circulatory angle alpha_circ = alpha_e + alpha_i
    (the angle before the induced one is taken off) that follows the indicial
    response alpha phi(s) at every strip, s = 2 V t / c (up to 116 at the
    tip): jones-2d Jones' phi(s) = 1 - 0.165 e^(-0.0455 s) - 0.335 e^(-0.3 s),
    finite-span 1 - C1 e^(-C2 s) (the indicial function of F' + i G'). To
    1e-9 rad: RK4's global error on a decaying exponential is at most
    z^4 / (120 e) relative, z = b (2V/c) h <= 0.0145, i.e. 1.4e-10 x A alpha
    < 1e-11 rad.
    Also phi(0) = 1 - A1 - A2 at t = 0 (0.5 for jones-2d, Wagner's value)."""
    n = wing.n_stations
    alpha = math.radians(4.0)
    flow = _uniform(wing, alpha)
    lag = lag_coefficients(kind, wing.aspect_ratio)
    if kind == "jones-2d":
        A1, A2, b1, b2 = JONES_2D
    else:
        (A1, b1), A2, b2 = _delaurier(wing.aspect_ratio), 0.0, 1.0

    def phi(s):
        return 1.0 - A1 * np.exp(-b1 * s) - A2 * np.exp(-b2 * s)

    def rates(x):
        return _loads(wing, flow, x, wing.polar_vec, lag, wing.solver)[2]

    def circulatory(x):
        o = _loads(wing, flow, x, wing.polar_vec, lag, wing.solver)[1]
        return o["alpha_e"] + o["alpha_i"]

    x = np.zeros((N_STATES, n))
    x[X_ATTACHED] = 1.0
    np.testing.assert_allclose(circulatory(x), alpha * phi(0.0), rtol=0, atol=1e-15)
    if kind == "jones-2d":
        assert phi(0.0) == pytest.approx(0.5, abs=1e-15)
    h, steps = 2.5e-4, 2400
    worst = 0.0
    for i in range(1, steps + 1):
        k1 = rates(x)
        k2 = rates(x + 0.5 * h * k1)
        k3 = rates(x + 0.5 * h * k2)
        k4 = rates(x + h * k3)
        x = x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if i % 20 == 0:
            s = 2.0 * V * (i * h) / wing.chord_m
            worst = max(worst, float(np.abs(circulatory(x) - alpha * phi(s)).max()))
    assert worst < 1e-9


# ------------------------------------------------------- the lifting line

@pytest.fixture(scope="module", params=[(1.0, "weissinger"), (0.9, "weissinger"), (1.0, "prandtl")],
                ids=["full-suction", "suction-0.9", "full-suction-prandtl"])
def attached_wing(vehicle, request):
    """The shipped vehicle with the section attached (stall = false), no wake
    lag (quasi-steady), alpha0 = -3 deg, suction efficiency eta_s and a
    lifting line: the inviscid-like setting of the model."""
    eta, lifting_line = request.param
    v = vehicle.replace(**{"unsteady.stall": False, "unsteady.wake_lag": "quasi-steady", "unsteady.zero_lift_aoa_deg": -3.0,
                           "unsteady.suction_efficiency": eta, "unsteady.lifting_line": lifting_line}).for_model("unsteady")
    return wing_pair(v, 3.0)


@pytest.mark.parametrize("tight", [False, True], ids=["shipped-solver", "tolerance-1e-12"])
def test_small_angle_lifting_line_is_the_linear_one(attached_wing, tight):
    """Uniform flow at alpha = 2 deg from the chord (alpha' = alpha - alpha0 =
    5 deg from the zero-lift line, alpha0 = -3 deg as in the vehicle file), V
    = 7 m/s, no pitch rate or heave, attached section, no lag. The nonlinear
    lifting line converges: its iteration count stays below the cap (the loop
    left by the residual test, not the cap), with the vehicle file's solver
    (tolerance 1e-3, 12 iterations) and with tolerance 1e-12 (100
    iterations). Its circulation matches its own lifting line's linear
    solution (LiftingLine.solve, built with a0 = the polar's a0) to the
    difference between the section's c_l and a0 alpha_e': with full suction
    c_l = a0 sin alpha_e', the sin x vs x difference, at most alpha'^2 / 6 =
    1.27e-3 relative (1e-3 would need alpha' < 4.4 deg); with eta_s < 1,
    c_l = a0 sin a' (cos^2 a' + eta_s sin^2 a') adds (1 - eta_s) alpha'^2 (7.6e-4
    at eta_s = 0.9). The nonlinear Gamma is the smaller (plus 1e-12 for
    rounding). With the tight tolerance, the returned angle corrections also
    solve the nonlinear lifting line: the linear line at alpha' + correction
    gives Gamma and alpha_i with c_l(alpha' - alpha_i) = 2 Gamma / (V c) to
    1e-10."""
    w = attached_wing
    polar, a0, eta = w.polar_vec, w.polar.lift_slope_per_rad, w.polar.suction_efficiency
    solver = w.solver.copy()
    if tight:
        solver[U_TOL], solver[U_MAX_ITER] = 1e-12, 100
    alpha = math.radians(2.0)
    states = np.zeros((N_STATES, w.n_stations))
    states[X_ATTACHED] = 1.0
    it, o, _, corr = _loads(w, _uniform(w, alpha), states, polar, w.lag, solver)
    assert 1 <= it < solver[U_MAX_ITER]
    ap = alpha - w.polar.zero_lift_aoa_rad
    assert math.degrees(ap) == pytest.approx(5.0, abs=1e-12)
    line = w.line
    assert line.lift_slope_per_rad == a0
    g_lin, _ = line.solve(ap, V)
    rel = o["gamma"] / g_lin - 1.0
    assert rel.max() <= 1e-12
    assert rel.min() >= -(ap ** 2 / 6.0 + (1.0 - eta) * ap ** 2) - 1e-12
    if tight:
        g_c, ai_c = line.solve(ap + corr, V)
        ae = ap - ai_c
        residual = a0 * np.sin(ae) * (np.cos(ae) ** 2 + eta * np.sin(ae) ** 2) - 2.0 * g_c / (V * w.chord_m)
        assert np.abs(residual).max() < 1e-10
