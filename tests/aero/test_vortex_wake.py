"""The unsteady model's vortex wake (aero.wake): the one-panel ring lattice
and its two-filter reduction."""
from __future__ import annotations

import math

import numpy as np
import pytest

from aero.geometry import TableChordLaw
from aero.lag import LAG_B1, LAG_B2
from aero.lifting_line import LiftingLine, mirror_full
from aero.wake import (
    N_FILTERS,
    WAKE_START_CHORDS,
    WakeLattice,
    filter_response,
    kept_matrix,
    vortex_wake,
    wake_upwash,
)
from aero.wake_2d import two_dimensional_response, two_dimensional_step_start
from fwuav_mj.vehicle.aero_model import wing_pair


def _rectangle(semi_span_m: float, chord_m: float, strips: int):
    """A flat rectangular wing pair: its chord law, strips and lifting line."""
    law = TableChordLaw([0.0, semi_span_m], [chord_m, chord_m])
    strips = law.strips(strips)
    return law, strips, LiftingLine.from_strips(strips)


def _lattice(law, strips, line):
    e, y = strips.edges_m, line.y_m
    return WakeLattice.of_wing(e, law.chord_of_y(e), law.quarter_chord_x_of_y(e), y, line.chord_m,
                               law.quarter_chord_x_of_y(np.abs(y)))


@pytest.fixture(scope="module")
def cleo_wing(vehicle):
    """The shipped vehicle's unsteady wing pair (2 x 50 strips), vortex wake."""
    w = wing_pair(vehicle.replace(**{"unsteady.wake_lag": "vortex-wake"}).for_model("unsteady"), 4.7)
    assert w.wake_v.size > 0
    return w


def test_at_rest_the_vortex_wake_is_the_lifting_line(cleo_wing):
    """With every filter at the circulation (z_m = Gamma, the wake at rest),
    Gamma = G' (alpha V + sum_m C_m z_m) is the quasi-steady lifting line's
    G alpha V, for any load (random alpha V), to 1e-12 of its scale: the
    wake's upwash is relative to a frozen wake, whose steady part is the
    lifting line's own."""
    w = cleo_wing
    G = w.line.G
    G_wake = mirror_full(w.solve_halves[0].T, w.solve_halves[1].T)
    C = sum(kept_matrix(w.wake_v[m], w.wake_ut[m]) for m in range(N_FILTERS))
    rhs = np.random.default_rng(3).uniform(-1.0, 1.0, G.shape[0])
    gamma_ll = G @ rhs
    gamma = G_wake @ (rhs + C @ gamma_ll)
    np.testing.assert_allclose(gamma, gamma_ll, rtol=0, atol=1e-12 * np.abs(gamma_ll).max())


def test_upwash_is_the_kept_matrices_times_the_states(cleo_wing):
    """wake_upwash (registers, low-rank mirror factors) equals the dense
    sum_m C_m z_m of the same kept matrices to 1e-14 of its scale, for
    random, asymmetric states."""
    w = cleo_wing
    n2 = w.n_stations
    states = np.random.default_rng(5).uniform(-0.2, 0.3, (3, n2))
    out, scratch = np.empty(n2), np.empty(n2)
    wake_upwash(w.wake_v, w.wake_ut, states, out, scratch)
    dense = sum(kept_matrix(w.wake_v[m], w.wake_ut[m]) @ states[m] for m in range(N_FILTERS))
    np.testing.assert_allclose(out, dense, rtol=0, atol=1e-14 * np.abs(dense).max())


def test_a_step_starts_at_the_lattices_own_phi0():
    """A step in angle of attack gives at once the lattice's phi(0): its new
    circulation sees only its starting vortex, WAKE_START_CHORDS behind the
    trailing edge. In 2-D (two_dimensional_step_start) that is 0.43,
    between the wake starting at the trailing edge (1/3) and Katz and
    Plotkin's quarter chord behind it (Wagner's 1/2). A long rectangular wing
    approaches it from above as its aspect ratio grows (its trailing
    vortices add downwash of their own): at mid-span, AR 10 and 40."""
    phi0 = two_dimensional_step_start()
    assert phi0 == pytest.approx(0.43, abs=0.01)
    assert two_dimensional_step_start(wake_start_chords=0.0) == pytest.approx(1 / 3, abs=0.01)
    assert two_dimensional_step_start(wake_start_chords=0.25) == pytest.approx(0.5, abs=0.01)
    initial = []
    for semi in (0.5, 2.0):
        law, strips, line = _rectangle(semi, 0.1, 20)
        rows = _lattice(law, strips, line).influence()
        G, n = line.G, line.n_per_wing
        steady = G @ np.ones(G.shape[0])
        at_once = np.linalg.solve(np.eye(G.shape[0]) + G @ rows.sum(axis=0), steady)
        initial.append(at_once[n - 1] / steady[n - 1])
    assert initial[0] > initial[1] > phi0
    assert initial[1] == pytest.approx(phi0, abs=0.02)


def test_the_wake_start_is_nearest_theodorsen_over_the_flapping_band():
    """WAKE_START_CHORDS is the wake start whose 2-D C(k) is nearest
    Theodorsen's over k = 0.05-0.8 (the largest |C / C_T - 1|): 7.6 % there,
    less than a hundredth of a chord either side gives, and less than the
    quarter chord's 11 % or the trailing edge's 15 %."""
    from aero.wagner import theodorsen

    k = np.geomspace(0.05, 0.8, 40)

    def worst(start):
        return np.abs(two_dimensional_response(k, wake_start_chords=start) / theodorsen(k) - 1.0).max()

    chosen = worst(WAKE_START_CHORDS)
    assert chosen == pytest.approx(0.076, abs=0.002)
    assert chosen <= worst(WAKE_START_CHORDS - 0.01) and chosen <= worst(WAKE_START_CHORDS + 0.01)
    assert worst(0.25) > 0.10 and worst(0.0) > 0.14


def test_the_filters_reproduce_the_lattice_over_the_flapping_band(cleo_wing, vehicle):
    """The two filters' upwash for a uniform circulation oscillating at
    kappa = omega / U from 1 to 20 1/m (a slow body mode to the flap law's
    third harmonic at 4.7 Hz and 7 m/s) is the lattice's own within 11 % of
    the lattice's largest there, at every station, on the Cleo wing
    (two filters, fitted relative to the response at each frequency; against
    the lattice itself the validation's thrust moves by at most 2.7 % of the
    UVLM's, docs/validation.md)."""
    w = cleo_wing
    law, strips = w.chord_law, w.strips
    kappa = np.geomspace(1.0, 20.0, 9)
    lattice = _lattice(law, strips, w.line).response(kappa) @ np.ones(w.n_stations)
    lengths = 1.0 / w.lag[[LAG_B1, LAG_B2]]
    C = [kept_matrix(w.wake_v[m], w.wake_ut[m]) @ np.ones(w.n_stations) for m in range(N_FILTERS)]
    filters = sum(filter_response(kappa, lengths[m:m + 1]) * C[m][None, :] for m in range(N_FILTERS))
    err = np.abs(filters - lattice).max(axis=1) / np.abs(lattice).max(axis=1)
    assert err.max() < 0.11, err


def test_the_wake_is_built_once_per_geometry(cleo_wing):
    """A second wing of the same geometry shares the first one's read-only
    arrays (a sweep or an ensemble builds the same wing many times)."""
    w = cleo_wing
    law, line = w.chord_law, w.line
    e = w.strips.edges_m
    again = vortex_wake(e, law.chord_of_y(e), law.quarter_chord_x_of_y(e), line.y_m, w.chord_m,
                        law.quarter_chord_x_of_y(np.abs(line.y_m)), line.G)
    assert again[1] is w.wake_v and not again[1].flags.writeable
    assert math.isfinite(again[4]) and again[4] < 0.1


def test_two_dimensional_limit_against_theodorsen():
    """A sinusoidal angle of attack on a long rectangle (AR 40, mid-span):
    the lattice's circulation relative to its steady value against
    Theodorsen's C(k) at k = 0.1 and 0.3. With its wake starting
    WAKE_START_CHORDS behind the trailing edge the one-panel lattice is a
    little stiff: |C| 4.8 % and 8.2 % high (in 2-D 2.2 % and 5.0 %; the rest is
    the AR 40 wing's own trailing wake), the phase within 1.4 deg
    (docs/model.md); held to 6 % / 10 % and 2 deg, and |C| always between
    Theodorsen's and no lag at all, so that a sign or a delay error in the
    wake would show."""
    from aero.wagner import theodorsen

    law, strips, line = _rectangle(2.0, 0.1, 20)
    lattice = _lattice(law, strips, line)
    G, mid = line.G, line.n_per_wing - 1
    steady = G @ np.ones(G.shape[0])
    for k, tol in ((0.1, 0.06), (0.3, 0.10)):
        H = lattice.response(np.array([2.0 * k / 0.1]))[0]
        c = np.linalg.solve(np.eye(G.shape[0]) - G @ H, steady)[mid] / steady[mid]
        ck = theodorsen(k)
        assert abs(ck) < abs(c) < 1.0 and abs(c) == pytest.approx(abs(ck), rel=tol)
        assert np.angle(c) < 0.0
        assert abs(math.degrees(np.angle(c) - np.angle(ck))) < 2.0
