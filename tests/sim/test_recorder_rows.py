"""The recorder's row buffers (fwuav_mj.sim.recorder.zeroed_rows): each in
its own private mapping, zeroed, writable, and as good as any numpy array
to a result that is pickled to another process."""
from __future__ import annotations

import pickle

import numpy as np

from fwuav_mj.sim.config import FlightConfig
from fwuav_mj.sim.recorder import WIDTH, Recorder, zeroed_rows
from fwuav_mj.sim.simulation import Simulation


def test_rows_are_zeroed_private_and_writable():
    a, b = zeroed_rows(1000), zeroed_rows(1000)
    assert a.shape == (1000, WIDTH) and a.dtype == np.float64 and a.flags.c_contiguous and a.flags.writeable
    assert not a.any()
    a[:] = 1.0
    assert not b.any()                       # a second buffer shares no memory with the first
    assert zeroed_rows(3, 2).shape == (3, 2) and zeroed_rows(0).shape == (0, WIDTH)
    assert not np.shares_memory(Recorder(10).data, Recorder(10).data)


def test_a_result_on_mapped_rows_pickles_to_equal_arrays(vehicle):
    result = Simulation(vehicle, FlightConfig.from_case(vehicle, "trim-3hz", duration_s=0.2)).run(progress=False)
    back = pickle.loads(pickle.dumps(result))
    np.testing.assert_array_equal(back.raw, result.raw)
    assert back.summary.mean_airspeed_mps == result.summary.mean_airspeed_mps
