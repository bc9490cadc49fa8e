"""The aerodynamic objects of a vehicle, built from its vehicle file.

``aero`` takes plain numbers; this module is where the vehicle file's
sections become a chord law, a flap law, a twist table and a wing pair.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from aero.geometry import ChordLaw, TableChordLaw
from aero.kinematics import FlapKinematics
from aero.twist import TwistTable, prescribed_twist, read_twist_csv
from aero.unsteady import N_STATES
from aero.unsteady_wing import UnsteadyWingPair
from aero.wing import WingPair
from fwuav_mj.vehicle.planform import read_planform_csv
from fwuav_mj.vehicle.schema import Vehicle


def chord_law(vehicle: Vehicle) -> ChordLaw:
    """The vehicle's wing planform: eqs 3.3 and 3.4, or its planform table."""
    w = vehicle.wing
    if w.planform_csv:
        path = Path(w.planform_csv)
        y, chord, le_x = read_planform_csv(path if path.is_absolute() else Path(vehicle.path).parent / path)
        return TableChordLaw(y, chord, w.fit_strip_count, le_x)
    return ChordLaw(w.span_fit_A_m, w.span_fit_B, w.span_fit_C, w.chord_poly_m, w.fit_strip_count)


def flap_kinematics(vehicle: Vehicle, freq_hz: float) -> FlapKinematics:
    """The eq 3.1 flap law of the vehicle at ``freq_hz`` (Hz)."""
    k = vehicle.kinematics
    return FlapKinematics(tuple(k.fourier_a_rad), tuple(k.fourier_b_rad), float(freq_hz))


def twist_table(vehicle: Vehicle, station_y_m: np.ndarray, semi_span_m: float) -> TwistTable:
    """The vehicle's twist table: prescribed at its design point (thesis
    §3.4.1, docs/model.md) or read from its measured CSV.

    station_y_m: (N,) strip distances from the wing root, m; semi_span_m: m.
    """
    tw = vehicle.twist
    kin_design = flap_kinematics(vehicle, tw.design_freq_hz)
    if tw.source == "table":
        path = Path(tw.table_csv)
        if not path.is_absolute():
            path = Path(vehicle.path).parent / path
        return read_twist_csv(path, kin_design.reversal_phases(), tw.blend_fraction)
    rad = np.radians
    return prescribed_twist(
        kin_design, station_y_m, tw.design_speed_mps, rad(tw.design_aoa_deg),
        ((rad(tw.down_root_aoa_deg), rad(tw.down_tip_aoa_deg)),
         (rad(tw.up_root_aoa_deg), rad(tw.up_tip_aoa_deg))),
        tw.compliance, semi_span_m, tw.table_phi_points, tw.blend_fraction)


def wing_pair(vehicle: Vehicle, freq_hz: float, strips_per_wing: int | None = None) -> WingPair:
    """Both wings of the vehicle flapping at ``freq_hz`` (Hz), with
    ``strips_per_wing`` strips (default: the vehicle file's), under the
    vehicle's aerodynamic model (Vehicle.for_model): a WingPair for the
    thesis model, an UnsteadyWingPair for the unsteady one."""
    w = vehicle.wing
    n = int(strips_per_wing if strips_per_wing is not None else w.strips_per_wing)
    law = chord_law(vehicle)
    table = twist_table(vehicle, law.strips(n).y_m, law.semi_span_m)
    kin = flap_kinematics(vehicle, freq_hz)
    rho = vehicle.environment.air_density_kgpm3
    if vehicle.aero_model == "unsteady":
        u = vehicle.unsteady
        return UnsteadyWingPair(law, kin, table, n, u.polar(), u.wake_lag, u.stall_lag_tau1,
                                u.stall_lag_tau2, u.lifting_line_tolerance, u.lifting_line_max_iterations, rho,
                                w.mass_kg, w.cg_from_hinge_m, w.radius_of_gyration_m, u.lifting_line)
    return WingPair(law, kin, table, n, w.lift_slope_per_rad, rho, w.profile_drag_coeff, w.mass_kg,
                    w.cg_from_hinge_m, w.radius_of_gyration_m)


def aero_state_count(wing: WingPair) -> int:
    """How many aerodynamic states the wing's model has (0 for the thesis model)."""
    return N_STATES * wing.n_stations if isinstance(wing, UnsteadyWingPair) else 0
