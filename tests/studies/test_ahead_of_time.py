"""studies.parallel.ahead_of_time, and the calibration's first simplex flown on threads."""
import threading

import numpy as np

from fwuav_mj.studies.parallel import ahead_of_time


def test_points_ahead_are_computed_once_on_threads_and_others_when_asked():
    calls, names = [], set()

    def fn(z):
        calls.append(np.asarray(z).tobytes())
        names.add(threading.current_thread().name)
        return float(np.sum(np.asarray(z) ** 2))

    points = [np.array([0.1, 0.2]), np.array([0.3, 0.4]), np.array([0.5, 0.6])]
    at = ahead_of_time(fn, points, threads=2)
    assert len(calls) == 3 and threading.current_thread().name not in names   # flown ahead, on the pool's threads
    assert at(np.array([0.3, 0.4])) == 0.3 ** 2 + 0.4 ** 2 and len(calls) == 3          # from the ones ahead
    assert at(np.array([0.3, 0.4])) == 0.3 ** 2 + 0.4 ** 2 and len(calls) == 4          # once only: then computed
    near = np.array([0.3, np.nextafter(0.4, 1.0)])
    assert at(near) == float(np.sum(near ** 2)) and len(calls) == 5                     # not bit for bit: computed
    assert at(points[0]) == 0.1 ** 2 + 0.2 ** 2 and len(calls) == 5


def test_nothing_ahead_on_one_thread():
    calls = []
    at = ahead_of_time(lambda z: calls.append(1) or 1.0, [np.zeros(2), np.ones(2)], threads=1)
    assert calls == [] and at(np.zeros(2)) == 1.0 and len(calls) == 1


def test_calibration_search_is_the_same_on_two_threads(vehicle):
    """The first simplex's flights ahead on two threads: the same flights, in
    the same order, with the same values and summaries as one at a time."""
    from fwuav_mj.studies.calibration import calibrate
    one = calibrate(vehicle, 14, log=lambda *a: None, threads=1)
    two = calibrate(vehicle, 14, log=lambda *a: None, threads=2)
    tuned = len(one.history[0]["values"])
    assert len(one.history) == 14 > tuned + 1          # past the simplex: the search's own steps too
    assert one.history == two.history and one.values == two.values
