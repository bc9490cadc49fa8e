"""The autopilot: its design on the one-cycle map and its flights
(fwuav_mj.studies.autopilot_design, fwuav_mj.sim.autopilot)."""
from __future__ import annotations

import math

import numpy as np
import pytest

import fwuav_mj
from fwuav_mj.sim.autopilot import U_FREQ, U_RUDDER, U_TAIL, Autopilot, AutopilotDesign, Targets
from fwuav_mj.sim.config import FlightConfig
from fwuav_mj.sim.flight_state import N_FLIGHT_STATE, X_H, X_PSI, X_R, X_V
from fwuav_mj.studies.autopilot_design import design_autopilot
from fwuav_mj.studies.trim import find_trim
from fwuav_mj.vehicle import load_vehicle


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle()


@pytest.fixture(scope="module")
def design(vehicle):
    return design_autopilot(vehicle, FlightConfig.from_case(vehicle, "trim-3hz", autopilot=True))


def test_cycle_model_holds_the_floquet_multipliers(design):
    """The body block of the identified cycle model is the trim's monodromy
    matrix: its eigenvalues are the 3 Hz multipliers of `fwuav trim --freq 3`
    (spiral 1.1533, phugoid 0.9647, Dutch roll 0.3664; README, to 1e-3),
    and the altitude and heading are neutral (exactly 1)."""
    mods = np.sort(np.abs(np.linalg.eigvals(design.A)))[::-1]
    assert mods[0] == pytest.approx(1.1533, abs=1e-3)
    assert mods[1] == mods[2] == 1.0
    assert mods[3] == pytest.approx(0.9647, abs=1e-3) and mods[4] == pytest.approx(0.9647, abs=1e-3)
    assert mods[5] == pytest.approx(0.3664, abs=1e-3)


def test_commands_act_with_their_physical_signs(design):
    """A positive rudder pushes the tail left: over a cycle the nose yaws
    right (r > 0, psi grows); a faster flap gives more airspeed; a more
    negative tail (trailing edge up) pitches the nose up and slows the
    vehicle (B's V entry of the tail positive)."""
    B = design.B
    assert B[X_R, U_RUDDER] > 0.0 and B[X_PSI, U_RUDDER] > 0.0
    assert B[X_V, U_FREQ] > 0.0
    assert B[X_V, U_TAIL] > 0.0


def test_design_stabilises_every_mode(design):
    """Open loop the spiral is outside the unit circle; the LQR with the
    altitude and airspeed integrators puts every closed-loop multiplier
    inside it."""
    assert np.max(np.abs(np.linalg.eigvals(design.A))) > 1.0
    assert np.max(np.abs(design.closed_loop)) < 1.0


def test_autopilot_holds_the_3hz_trim_for_ten_minutes(vehicle, design):
    """`fwuav fly --case hold-10min` (trim-3hz, autopilot, 600 s): status ok;
    over the last 60 s the altitude stays within 1 m of the start, the
    airspeed's mean within 3 % of the trim's cycle mean, the heading within
    5 deg and the bank within 3 deg (the issue's acceptance bands)."""
    res = fwuav_mj.fly(case="hold-10min")
    assert res.summary.status == "ok", res.summary.message
    trim = find_trim(vehicle, 3.0)
    last = res.t_s >= res.t_s[-1] - 60.0
    assert np.max(np.abs(res.altitude_m[last] - res.altitude_m[0])) < 1.0
    assert abs(res.airspeed_mps[last].mean() / trim.means["mean_airspeed_mps"] - 1.0) < 0.03
    assert np.max(np.abs(res.yaw_rad[last])) < math.radians(5.0)
    assert np.max(np.abs(res.roll_rad[last])) < math.radians(3.0)


def test_autopilot_holds_the_climb_case_level():
    """`climb-3.5hz --autopilot` holds its start altitude within 1 m after
    10 s (it climbs out of that band open loop: test_trim_stability)."""
    res = fwuav_mj.fly(case="climb-3.5hz", autopilot=True, duration_s=20.0)
    assert res.summary.status == "ok", res.summary.message
    after = res.t_s >= 10.0
    assert np.max(np.abs(res.altitude_m[after] - res.altitude_m[0])) < 1.0


def test_cycle_model_predicts_two_flown_cycles(vehicle, design):
    """The cycle model with the last command's share predicts consecutive
    flown cycles: from the trim, tail commands +2 mrad then -3 mrad (the
    second cycle's tail ramps from the first's) and a rudder of 2 mrad give
    the second cycle's deviation from the unperturbed flight as
    A dz1 + B du2 + B_prev du1 within 2 % of its size (linearisation error
    at these amplitudes)."""
    from fwuav_mj.sim.simulation import Simulation
    from fwuav_mj.studies.trim import exact_dt
    cfg = FlightConfig.from_case(vehicle, "trim-3hz", dt_s=exact_dt(3.0, 1e-3), duration_s=1.0)
    sim = Simulation(vehicle, cfg)
    x, u0 = design.trim_state, design.trim_inputs

    def two_cycles(du1, du2):
        sim.set_state(x[0], x[1], x[3], x[2], lateral=(0.0, 0.0, 0.0, 0.0))
        sim.hold_commands(*u0)
        sim.set_commands(*(u0 + du1))
        z1 = sim.sample_cycle()
        sim.set_commands(*(u0 + du2))
        return z1, sim.sample_cycle()

    du1, du2 = np.array([2e-3, 0.0, 2e-3]), np.array([-3e-3, 0.0, 2e-3])
    with sim:
        nominal1, nominal2 = two_cycles(np.zeros(3), np.zeros(3))
        z1, z2 = two_cycles(du1, du2)
    dz1, dz2 = z1 - nominal1, z2 - nominal2
    predicted = design.A @ dz1 + design.B @ du2 + design.B_prev @ du1
    assert np.linalg.norm(predicted - dz2) < 0.02 * np.linalg.norm(dz2)


def _toy_design(gain: float) -> AutopilotDesign:
    """A design with one gain, rudder per heading error, and unit limits."""
    K = np.zeros((3, N_FLIGHT_STATE + 3 + 2))
    K[U_RUDDER, X_PSI] = gain
    return AutopilotDesign(3.0, np.zeros(N_FLIGHT_STATE), np.array([0.0, 3.0, 0.0]), K,
                           np.array([-1.0, 2.8, -0.1]), np.array([1.0, 5.0, 0.1]), np.eye(N_FLIGHT_STATE),
                           np.zeros((N_FLIGHT_STATE, 3)), np.zeros((N_FLIGHT_STATE, 3)),
                           np.zeros(N_FLIGHT_STATE + 5))


def test_verdict_names_the_saturated_command():
    """A rudder at its limit for longer than SATURATION_LIMIT_S (5 s) makes
    the flight off-target, and the message names the rudder; within the
    limit the verdict is None."""
    ap = Autopilot(_toy_design(10.0), Targets(100.0, 7.0, 0.0), 1e-3)
    x = np.zeros(N_FLIGHT_STATE)
    x[X_H], x[X_V], x[X_PSI] = 100.0, 7.0, math.radians(10.0)     # 10 deg off: the rudder saturates
    for k in range(20):
        u = ap.update(x, k / 3.0)
        assert u[U_RUDDER] == pytest.approx(-0.1)
        if k / 3.0 < 5.0:
            assert ap.verdict() is None
    assert "rudder command at its limit" in ap.verdict()


def test_verdict_names_the_lost_target():
    """An altitude 10 m off (LOST_ALTITUDE_M) after having been within the
    band loses the target (never reached, it is not lost); the message says
    which target and when."""
    ap = Autopilot(_toy_design(0.0), Targets(100.0, 7.0, 0.0), 1e-3)
    x = np.zeros(N_FLIGHT_STATE)
    x[X_H], x[X_V] = 88.0, 7.0
    ap.update(x, 2.0)
    assert ap.verdict() is None                  # a target not yet reached is not lost
    x[X_H] = 95.0
    ap.update(x, 3.0)                            # inside the band: acquired
    x[X_H] = 88.0
    ap.update(x, 4.0)
    assert ap.verdict().startswith("autopilot lost its target: altitude off by -12.0 m at t = 4.0 s")
