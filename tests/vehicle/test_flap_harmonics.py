"""Any Fourier flap law of 1 to 8 harmonics in the vehicle file (eq 3.1)."""
from __future__ import annotations

import numpy as np
import pytest

import fwuav_mj
from fwuav_mj.errors import InputError
from fwuav_mj.sim import layout as L
from fwuav_mj.vehicle import load_vehicle, writer


def _with_law(tmp_path, vehicle_text, a, b, name="v.toml"):
    text = writer.set_fields(vehicle_text, "kinematics.fourier_a_rad", value=list(a))
    text = writer.set_fields(text, "kinematics.fourier_b_rad", value=list(b))
    path = tmp_path / name
    path.write_text(text)
    return path


def test_zero_extra_harmonics_fly_the_same_flight(tmp_path, vehicle, vehicle_text):
    """The thesis law written with 8 harmonics (the 5 extra ones zero) flies
    the same 2 s of trim-3hz to the last bit: a zero term adds nothing."""
    k = vehicle.kinematics
    a, b = list(k.fourier_a_rad) + [0.0] * 5, list(k.fourier_b_rad) + [0.0] * 5
    path = _with_law(tmp_path, vehicle_text, a, b)
    assert len(load_vehicle(path).kinematics.fourier_b_rad) == 8
    ref = fwuav_mj.fly(duration_s=2.0).summary.to_dict()
    eight = fwuav_mj.fly(duration_s=2.0, vehicle=path).summary.to_dict()
    for key in ("wall_time_s", "realtime_factor"):
        ref.pop(key), eight.pop(key)
    assert eight == ref


def test_a_fourth_harmonic_drives_the_wings(tmp_path, vehicle, vehicle_text):
    """A 4th harmonic (a4 = 0.002, b4 = 0.001 rad, small enough to keep one
    reversal per stroke) reaches the kernel: its
    flap angle phi_w(t) = a0 + sum_k a_k cos(k w t) + b_k sin(k w t) at every
    recorded step equals the series evaluated here (1e-12 rad)."""
    k = vehicle.kinematics
    a, b = list(k.fourier_a_rad) + [0.002], list(k.fourier_b_rad) + [0.001]
    res = fwuav_mj.fly(duration_s=0.5, vehicle=_with_law(tmp_path, vehicle_text, a, b))
    w = 2 * np.pi * res.freq_hz
    t = res.t_s
    phi = a[0] + sum(a[n] * np.cos(n * w * t) + b[n - 1] * np.sin(n * w * t) for n in range(1, 5))
    logged = res.raw[:, fwuav_mj.sim.recorder.SLICES["aero_scalars"]][:, L.C_PHI]
    np.testing.assert_allclose(logged, phi, rtol=0, atol=1e-12)


@pytest.mark.parametrize("a_len,b_len,match", [(4, 4, "one entry fewer"), (9, 9, "1 to 8"), (10, 9, "2 to 9")])
def test_bad_flap_laws_are_one_line_errors(tmp_path, vehicle_text, a_len, b_len, match):
    """Lengths that do not pair (a0 ... an, b1 ... bn) or more than 8
    harmonics: an InputError naming the key."""
    path = _with_law(tmp_path, vehicle_text, [0.01] * a_len, [0.01] * b_len)
    with pytest.raises(InputError, match=match) as exc:
        load_vehicle(path)
    assert "kinematics.fourier_" in str(exc.value) and "\n" not in str(exc.value)
