"""fwuav_mj.fly_many: many flights at once on threads of one process.

Each flight's arithmetic is its own (the native callbacks serve each MjData
from its own buffers), so the results must be bit for bit those of the
same flights flown one by one, for any number of threads.
"""
from __future__ import annotations

import numpy as np
import pytest

import fwuav_mj
from fwuav_mj.errors import InputError
from fwuav_mj.sim.config import FlightConfig
from fwuav_mj.sim.simulation import Simulation


@pytest.fixture(scope="module")
def configs(vehicle):
    return [FlightConfig.from_case(vehicle, "trim-3hz", duration_s=0.4),
            FlightConfig.from_case(vehicle, "climb-3.5hz", duration_s=0.4, aero_model="unsteady"),
            FlightConfig.from_case(vehicle, "trim-3hz", duration_s=0.4, inertia="rigid"),
            FlightConfig.from_case(vehicle, "trim-3hz", duration_s=0.4, turbulence="light", seed=5),
            FlightConfig.from_case(vehicle, "tailless", duration_s=0.3)]


def test_threads_give_the_flights_flown_alone(vehicle, configs):
    """1, 2 and 3 threads give, in order, bit for bit the rows of each
    flight flown alone with Simulation.run."""
    alone = [Simulation(vehicle, c).run(progress=False).raw for c in configs]
    for threads in (1, 2, 3):
        results = fwuav_mj.fly_many(configs, vehicle, threads=threads)
        assert [r.status for r in results] == ["ok"] * len(configs)
        for r, ref in zip(results, alone):
            np.testing.assert_array_equal(r.raw, ref)


def test_one_vehicle_per_config(vehicle, configs):
    """A vehicle per config flies each config with its own vehicle: a
    heavier fuselage changes that flight only."""
    heavy = vehicle.replace(**{"fuselage.mass_kg": 1.2 * vehicle.fuselage.mass_kg})
    pair = configs[:2]
    mixed = fwuav_mj.fly_many(pair, [heavy, vehicle], threads=2)
    np.testing.assert_array_equal(mixed[1].raw, Simulation(vehicle, pair[1]).run(progress=False).raw)
    assert not np.array_equal(mixed[0].raw, Simulation(vehicle, pair[0]).run(progress=False).raw)


@pytest.mark.parametrize("threads", [0, 257, 1.5, True])
def test_bad_thread_count_is_refused(vehicle, configs, threads):
    with pytest.raises(InputError, match=r"threads: a whole number in \[1, 256\]"):
        fwuav_mj.fly_many(configs[:1], vehicle, threads=threads)


def test_vehicle_count_must_match(vehicle, configs):
    with pytest.raises(InputError, match=r"vehicle: one per config \(2\), got 1"):
        fwuav_mj.fly_many(configs[:2], [vehicle])
