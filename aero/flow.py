"""Air velocity at wing strips in held-fixed flight (thesis section 3.4).

Frames (docs/frames.md): body x nose, y left, z up. Each wing frame has
its origin at the hinge, x along the body x axis (chordwise, forward), y
outboard along the span, z the wing normal (up at phi_w = 0). With phi_w up
positive for both wings, a strip at distance y from the root moves with
+y * phi_w_dot along its wing's z axis on either side.
"""
from __future__ import annotations

import numpy as np


def body_air_velocity_b(speed_mps: float, aoa_rad: float) -> np.ndarray:
    """Air velocity relative to a body flying at speed and AoA, body frame, (3,) m/s.

    Symmetric flight (no sideslip): the body moves along
    (cos a, 0, -sin a) * V, so the air comes at it along (-cos a, 0, sin a) * V.
    """
    return speed_mps * np.array([-np.cos(aoa_rad), 0.0, np.sin(aoa_rad)])


def held_fixed_strip_air_velocity(speed_mps: float, aoa_rad: float, phi_rad: float | np.ndarray,
                                  phi_dot_radps: float | np.ndarray,
                                  y_m: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Chordwise and normal air velocity (u_x, u_z) at strips, wing frame, m/s.

    The body is held at constant speed and AoA; the wing flaps at phi_w with
    rate phi_w_dot. y_m is the distance from the root (any shape; broadcast
    against phi). The spanwise component is dropped (strip theory).
    """
    u_b = body_air_velocity_b(speed_mps, aoa_rad)
    phi = np.asarray(phi_rad, dtype=float)
    u_x = np.full(np.broadcast(phi, np.asarray(y_m)).shape, u_b[0])
    # Rotating body z into the wing frame by phi about x; the strip itself moves
    # up with y * phi_dot, so the air seen by it moves down by that much.
    u_z = u_b[2] * np.cos(phi) - np.asarray(phi_dot_radps) * np.asarray(y_m)
    return u_x, u_z


def inflow_angle_rad(u_x: float | np.ndarray, u_z: float | np.ndarray) -> float | np.ndarray:
    """Angle of the air flow from the chord plane, rad: positive from below."""
    return np.arctan2(u_z, -np.asarray(u_x))
