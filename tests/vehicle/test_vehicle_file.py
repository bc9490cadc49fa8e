"""The vehicle file (fwuav_mj.vehicle): the shipped Cleo 1.1 file and its validation.

docs/: every number in one file with unit, source and (for
estimates) calibration bounds; any unknown or missing key, wrong type, wrong
unit, out-of-range value or estimate outside its bounds is an InputError with a
one-line message naming the key.
"""
from __future__ import annotations

import math

import pytest
from conftest import THESIS_A, THESIS_B, THESIS_CHORD_POLY, THESIS_SPAN_FIT, edit_field, edit_line, insert_after_header

from fwuav_mj.errors import InputError
from fwuav_mj.vehicle import load_vehicle


def test_shipped_file_holds_the_thesis_numbers(vehicle):
    """The shipped file loads and holds the thesis numbers exactly: eq 3.1
    coefficients, eq 3.3 fit (0.4544, 0.03142, -0.03142) over 50 strips, eq 3.4
    polynomial, masses (section 1.1: wings 33 g each, fuselage with avionics 270 g,
    total 336 g ~ 335 g), tail setting -16 deg (section 5.2.3), the validation
    case 2.8 Hz / 7 m/s / 4 deg (section 3.4.1) and the trim case results
    (7.36 m/s, 5 deg, 5.42 deg, -10.9 deg; section 5.2.3)."""
    v = vehicle
    assert tuple(v.kinematics.fourier_a_rad) == THESIS_A
    assert tuple(v.kinematics.fourier_b_rad) == THESIS_B
    assert (v.wing.span_fit_A_m, v.wing.span_fit_B, v.wing.span_fit_C) == THESIS_SPAN_FIT
    assert tuple(v.wing.chord_poly_m) == THESIS_CHORD_POLY
    assert v.wing.fit_strip_count == 50 and v.wing.strips_per_wing == 50
    assert v.wing.mass_kg == 0.033 and v.fuselage.mass_kg == 0.270
    assert v.total_mass_kg == pytest.approx(0.336, abs=1e-12)
    assert v.tail.setting_deg == -16.0
    assert v.wing.lift_slope_per_rad == pytest.approx(2 * math.pi, rel=1e-15)
    f = v.cases["forces"]
    assert (f.freq_hz, f.speed_mps, f.aoa_deg) == (2.8, 7.0, 4.0)
    trim = v.cases["trim-3hz"]
    assert trim.freq_hz == 3.0 and trim.speed_mps == 6.0 and trim.aoa_deg == 4.0 and trim.tail
    assert (trim.thesis_airspeed_mps, trim.thesis_pitch_deg, trim.thesis_aoa_deg,
            trim.thesis_tail_angle_deg) == (7.36, 5.0, 5.42, -10.9)
    assert v.cases["freeflight-4.7hz"].thesis_airspeed_mps == 8.74
    assert v.cases["tailless"].freq_hz == 2.85 and not v.cases["tailless"].tail


def test_estimates_inside_their_bounds(vehicle):
    """docs/parameters.md: every estimate with bounds sits inside them, and the
    bounds are the table's: a0 4.5-6.3 (so 2 pi = 6.283 is inside), c_d0 0.01-0.06,
    wing CG 0.15-0.25 m, hinge x -0.08 ... +0.02 m, kappa 0-1, blend 0-0.15,
    sectional AoA -15 ... +20 deg, C_Lta 1.5-3.5, a_v 1.0-1.5, fuselage C_D A
    0.001-0.01 m^2, inertias +-50 %."""
    p = vehicle.params
    for name, param in p.items():
        if param.bounds is not None:
            lo, hi = param.bounds
            assert lo <= param.value <= hi, name
    expect = {"wing.lift_slope_per_rad": (4.5, 6.3), "wing.profile_drag_coeff": (0.01, 0.06),
              "wing.cg_from_hinge_m": (0.15, 0.25), "wing.hinge_x_m": (-0.08, 0.02),
              "twist.compliance": (0.0, 1.0), "twist.blend_fraction": (0.0, 0.15),
              "twist.down_root_aoa_deg": (-15.0, 20.0), "twist.up_tip_aoa_deg": (-15.0, 20.0),
              "tail.lift_slope_per_rad": (1.5, 3.5), "tail.wake_factor": (1.0, 1.5),
              "fuselage.drag_area_m2": (0.001, 0.01),
              "vehicle.inertia_xx_kgm2": (0.0049 * 0.5, 0.0049 * 1.5),
              "vehicle.inertia_yy_kgm2": (0.0039 * 0.5, 0.0039 * 1.5),
              "vehicle.inertia_zz_kgm2": (0.0083 * 0.5, 0.0083 * 1.5)}
    for name, (lo, hi) in expect.items():
        assert p[name].bounds == pytest.approx((lo, hi), rel=1e-12), name


def _load_text(tmp_path, text, name="vehicle.toml"):
    path = tmp_path / name
    path.write_text(text)
    return load_vehicle(path)


EDITS = {
    # case id: (edit function of the file text, key the message must name)
    "unknown-key": (lambda t: insert_after_header(
        t, "wing", 'wing_loading = { value = 1.0, unit = "1", source = "estimate: x" }'), "wing.wing_loading"),
    "unknown-section": (lambda t: t + '\n[propeller]\nx = { value = 1.0, unit = "1", source = "estimate: x" }\n',
                        "propeller"),
    "unknown-field": (lambda t: edit_field(t, "wing", "mass_kg", "source", '"thesis: 1.1", colour = "red"'),
                      "wing.mass_kg"),
    "missing-key": (lambda t: edit_line(t, "wing", "cg_from_hinge_m", None), "wing.cg_from_hinge_m"),
    "missing-value": (lambda t: edit_line(t, "tail", "area_m2",
                                          'area_m2 = { unit = "m^2", source = "estimate: x", bounds = [0.03, 0.07] }'),
                      "tail.area_m2"),
    "wrong-type-string": (lambda t: edit_field(t, "wing", "profile_drag_coeff", "value", '"0.02"'),
                          "wing.profile_drag_coeff"),
    "wrong-type-int": (lambda t: edit_field(t, "wing", "strips_per_wing", "value", "50.5"), "wing.strips_per_wing"),
    "wrong-type-bool": (lambda t: edit_field(t, "cases.tailless", "tail", "value", '"no"'), "cases.tailless.tail"),
    "wrong-length": (lambda t: edit_field(t, "kinematics", "fourier_b_rad", "value", "[0.04015, -0.0109]"),
                     "kinematics.fourier_b_rad"),
    "out-of-range": (lambda t: edit_field(t, "wing", "mass_kg", "value", "-1"), "wing.mass_kg"),
    "out-of-range-density": (lambda t: edit_field(t, "environment", "air_density_kgpm3", "value", "0.0"),
                             "environment.air_density_kgpm3"),
    "nan": (lambda t: edit_field(t, "fuselage", "drag_area_m2", "value", "nan"), "fuselage.drag_area_m2"),
    "outside-bounds": (lambda t: edit_field(t, "wing", "cg_from_hinge_m", "value", "0.30"), "wing.cg_from_hinge_m"),
    "outside-bounds-kappa": (lambda t: edit_field(t, "twist", "compliance", "bounds", "[0.5, 1.0]").replace(
        'compliance = { value = 1.0', 'compliance = { value = 0.2'), "twist.compliance"),
    "wrong-unit": (lambda t: edit_field(t, "wing", "span_fit_A_m", "unit", '"cm"'), "wing.span_fit_A_m"),
    "wrong-unit-deg": (lambda t: edit_field(t, "tail", "setting_deg", "unit", '"rad"'), "tail.setting_deg"),
    "bad-source": (lambda t: edit_field(t, "tail", "arm_m", "source", '"guess"'), "tail.arm_m"),
    "bad-twist-source": (lambda t: edit_field(t, "twist", "source", "value", '"measured"'), "twist.source"),
    "table-without-csv": (lambda t: edit_field(t, "twist", "source", "value", '"table"'), "twist.table_csv"),
    "cases-not-a-table": (lambda t: "cases = 3\n" + t[:t.index("[cases.")], "cases"),
}


@pytest.mark.parametrize("case", sorted(EDITS))
def test_bad_vehicle_file_is_one_line_input_error(tmp_path, vehicle_text, case):
    """An edited copy of the shipped file with one defect is an InputError whose
    message is a single line and names the offending key (docs/parameters.md;
    e.g. wing.mass_kg = -1 is outside (0, 1] kg, wing CG 0.30 m is outside its
    bounds 0.15-0.25 m, an A in cm is the wrong unit)."""
    edit, key = EDITS[case]
    text = edit(vehicle_text)
    assert text != vehicle_text
    with pytest.raises(InputError) as exc:
        _load_text(tmp_path, text)
    msg = str(exc.value)
    assert "\n" not in msg
    assert key in msg, msg


def test_edited_copy_that_is_valid_loads(tmp_path, vehicle_text):
    """Control for the edit helpers: a copy with a valid change (c_d0 = 0.03, inside
    0.01-0.06) loads and carries the new value exactly."""
    v = _load_text(tmp_path, edit_field(vehicle_text, "wing", "profile_drag_coeff", "value", "0.03"))
    assert v.wing.profile_drag_coeff == 0.03


def test_missing_file_is_input_error(tmp_path):
    """A vehicle file that does not exist: InputError, one line, naming the path."""
    path = tmp_path / "nope.toml"
    with pytest.raises(InputError) as exc:
        load_vehicle(path)
    assert "\n" not in str(exc.value) and "nope.toml" in str(exc.value)


def test_not_toml_is_input_error(tmp_path):
    """A file that is not TOML: InputError with a one-line message."""
    with pytest.raises(InputError) as exc:
        _load_text(tmp_path, "[wing\nmass = ")
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize("key,value", [("twist.compliance", 1.5), ("twist.compliance", -0.1),
                                       ("wing.profile_drag_coeff", 0.005), ("wing.mass_kg", -1.0),
                                       ("wing.no_such_key", 1.0), ("unsteady.lifting_line", "lattice"),
                                       ("unsteady.wake_lag", "none")])
def test_replace_validates_like_load(vehicle, key, value):
    """Vehicle.replace enforces the same ranges and calibration bounds as loading
    (kappa in [0, 1], c_d0 in 0.01-0.06, wing mass > 0): InputError naming the key."""
    with pytest.raises(InputError) as exc:
        vehicle.replace(**{key: value})
    assert key in str(exc.value) and "\n" not in str(exc.value)


def test_replace_changes_only_the_key(vehicle):
    """replace(**{"twist.compliance": 0.0}) gives kappa = 0 and leaves the shipped
    vehicle (its own kappa, read back from the file) unchanged."""
    shipped = load_vehicle(vehicle.path).twist.compliance
    assert shipped != 0.0
    v0 = vehicle.replace(**{"twist.compliance": 0.0})
    assert v0.twist.compliance == 0.0 and v0.params["twist.compliance"].value == 0.0
    assert vehicle.twist.compliance == shipped
    assert v0.wing == vehicle.wing
