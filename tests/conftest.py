"""Shared fixtures for the aero and CLI tests.

Reference numbers are taken from the thesis text (eqs 3.1-3.4,
3.11-3.18, 5.11-5.15) and docs/ever from the code's output.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fwuav_mj.vehicle import default_vehicle_path, load_vehicle, writer

# Thesis eq 3.1 (rad): a0, a1, b1, a2, b2, a3, b3.
THESIS_A = (-0.009228, 0.4244, 0.0668, -0.01609)   # a0, a1, a2, a3
THESIS_B = (0.04015, -0.0109, 0.004194)            # b1, b2, b3
# Thesis eq 3.3: y(s) = A sin(B s + C), s = 1..51.
THESIS_SPAN_FIT = (0.4544, 0.03142, -0.03142)
# Thesis eq 3.4: c(s) = A s^5 + B s^4 + C s^3 + D s^2 + E s + F (m).
THESIS_CHORD_POLY = (-2.768e-9, 6.048e-7, -4.051e-5, 0.0009567, -0.007621, 0.2105)


def thesis_phi(t, f):
    """Eq 3.1 written out term by term, rad."""
    w = 2.0 * np.pi * f
    t = np.asarray(t, dtype=float)
    a0, a1, a2, a3 = THESIS_A
    b1, b2, b3 = THESIS_B
    return (a0 + a1 * np.cos(w * t) + b1 * np.sin(w * t) + a2 * np.cos(2 * w * t)
            + b2 * np.sin(2 * w * t) + a3 * np.cos(3 * w * t) + b3 * np.sin(3 * w * t))


def thesis_phi_dot(t, f):
    """Analytic d/dt of eq 3.1, rad/s (differentiated by hand)."""
    w = 2.0 * np.pi * f
    t = np.asarray(t, dtype=float)
    _, a1, a2, a3 = THESIS_A
    b1, b2, b3 = THESIS_B
    return (w * (-a1 * np.sin(w * t) + b1 * np.cos(w * t))
            + 2 * w * (-a2 * np.sin(2 * w * t) + b2 * np.cos(2 * w * t))
            + 3 * w * (-a3 * np.sin(3 * w * t) + b3 * np.cos(3 * w * t)))


def thesis_phi_ddot(t, f):
    """Analytic d2/dt2 of eq 3.1, rad/s^2 (differentiated by hand)."""
    w = 2.0 * np.pi * f
    t = np.asarray(t, dtype=float)
    _, a1, a2, a3 = THESIS_A
    b1, b2, b3 = THESIS_B
    return (-w**2 * (a1 * np.cos(w * t) + b1 * np.sin(w * t))
            - 4 * w**2 * (a2 * np.cos(2 * w * t) + b2 * np.sin(2 * w * t))
            - 9 * w**2 * (a3 * np.cos(3 * w * t) + b3 * np.sin(3 * w * t)))


def thesis_chord_of_section(s):
    """Eq 3.4 written out, m."""
    A, B, C, D, E, F = THESIS_CHORD_POLY
    s = np.asarray(s, dtype=float)
    return A * s**5 + B * s**4 + C * s**3 + D * s**2 + E * s + F


def thesis_chord_of_y(y):
    """Chord at distance y from the root: invert eq 3.3 for s, then eq 3.4, m."""
    A, B, C = THESIS_SPAN_FIT
    s = (np.arcsin(np.clip(np.asarray(y, float) / A, 0.0, 1.0)) - C) / B
    return thesis_chord_of_section(s)


# ----------------------------------------------------------------- vehicle text

def edit_line(text: str, section: str, key: str, new_line: str | None) -> str:
    """Replace the line ``key = ...`` of ``[section]`` by new_line (None: delete)."""
    if new_line is None:
        return writer.delete_param(text, f"{section}.{key}")
    return writer.insert_line(writer.delete_param(text, f"{section}.{key}"), section, new_line)


def edit_field(text: str, section: str, key: str, field: str, new_text: str) -> str:
    """Set ``field = new_text`` (raw TOML) inside the inline table of [section] key."""
    return writer.set_fields(text, f"{section}.{key}", **{field: writer.Raw(new_text)})


def insert_after_header(text: str, section: str, new_line: str) -> str:
    """Insert new_line right after the [section] header."""
    return writer.insert_line(text, section, new_line)


@pytest.fixture(scope="session")
def vehicle_path() -> Path:
    return default_vehicle_path()


@pytest.fixture(scope="session")
def vehicle_text(vehicle_path) -> str:
    return vehicle_path.read_text()


@pytest.fixture(scope="session")
def vehicle(vehicle_path):
    return load_vehicle(vehicle_path)


# The prescribed sectional AoA of thesis section 3.4.1 (down +5/+5, up +5/-4
# deg, kappa = 1). The shipped vehicle file holds calibrated values instead, so
# tests of the twist construction set the thesis values themselves.
THESIS_TWIST = {"twist.down_root_aoa_deg": 5.0, "twist.down_tip_aoa_deg": 5.0,
                "twist.up_root_aoa_deg": 5.0, "twist.up_tip_aoa_deg": -4.0,
                "twist.compliance": 1.0}


@pytest.fixture(scope="session")
def thesis_vehicle(vehicle):
    """The vehicle with the thesis section 3.4.1 twist (THESIS_TWIST)."""
    return vehicle.replace(**THESIS_TWIST)


@pytest.fixture(scope="session")
def wing_design(thesis_vehicle):
    """The wing pair with the thesis twist at the validation frequency, 2.8 Hz (section 3.4.1)."""
    from fwuav_mj.vehicle.aero_model import wing_pair
    return wing_pair(thesis_vehicle, 2.8)
