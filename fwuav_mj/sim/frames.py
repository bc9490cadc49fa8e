"""The one place where frames and reporting conventions are converted.

MuJoCo world: x forward, y left, z up. Fuselage body: x nose, y left, z up.
Quaternions are MuJoCo's (w, x, y, z). Reports use aerospace terms that do not
depend on the axis convention (docs/frames.md): roll phi (right wing down
+), pitch theta (nose up +), yaw psi (nose right +), airspeed V, angle of
attack alpha (nose up +), sideslip beta, flight-path angle gamma (climb +),
altitude h (up +). The thesis' NED frames are x, -y, -z of ours:
R_NED = D R D with D = diag(1, -1, -1).
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

_D = np.diag([1.0, -1.0, -1.0])


def rotation_from_quat(quat_wxyz: Sequence[float] | np.ndarray) -> np.ndarray:
    """Body-to-world rotation matrix (3, 3) of a MuJoCo quaternion."""
    mat = np.empty(9)
    mujoco.mju_quat2Mat(mat, np.asarray(quat_wxyz, dtype=float))
    return mat.reshape(3, 3)


def quat_from_euler(roll_rad: float, pitch_rad: float, yaw_rad: float = 0.0) -> np.ndarray:
    """MuJoCo quaternion (w, x, y, z) of aerospace 3-2-1 Euler angles."""
    cr, sr = np.cos(roll_rad), np.sin(roll_rad)
    cp, sp = np.cos(pitch_rad), np.sin(pitch_rad)
    cy, sy = np.cos(yaw_rad), np.sin(yaw_rad)
    r_ned = (np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
             @ np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
             @ np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]]))
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, (_D @ r_ned @ _D).ravel())
    return quat


def euler_from_rotation(R: np.ndarray) -> tuple[float, float, float]:
    """Aerospace (roll, pitch, yaw) in rad of a body-to-world rotation (z-up world)."""
    return tuple(float(a[0]) for a in eulers_from_rotations(np.asarray(R, float)[None]))


def euler_from_quat(quat_wxyz: Sequence[float] | np.ndarray) -> tuple[float, float, float]:
    """Aerospace (roll, pitch, yaw), rad, of a MuJoCo quaternion."""
    return euler_from_rotation(rotation_from_quat(quat_wxyz))


def pitch_from_quat(quat_wxyz: Sequence[float] | np.ndarray) -> float:
    """Pitch theta, rad (nose up +), of a MuJoCo quaternion: asin R[2, 0] as
    in eulers_from_rotations, in scalar math for a per-step controller."""
    w, x, y, z = (float(c) for c in quat_wxyz)
    return math.asin(max(-1.0, min(1.0, 2.0 * (x * z - w * y))))


def air_data(vel_w: Sequence[float] | np.ndarray, R_b_to_w: np.ndarray,
             wind_w: Sequence[float] | np.ndarray = (0.0, 0.0, 0.0)) -> dict:
    """Airspeed, AoA, sideslip and flight-path angle of a velocity.

    vel_w: (3,) velocity of the vehicle (m/s, world); R_b_to_w: (3, 3) body
    attitude; wind_w: (3,) wind velocity, world. Angles in rad.
    alpha = atan2(-w_b, u_b) (air from below the nose is positive),
    beta = asin(v_air_b_y_right / V), gamma = asin(climb / V) (ground path,
    equal to the air path with no wind). The one-sample case of air_data_batch.
    """
    out = air_data_batch(np.asarray(vel_w, float)[None], np.asarray(R_b_to_w, float)[None], wind_w)
    out.pop("vel_b_mps")
    return {k: float(v[0]) for k, v in out.items()}


# -- batches (n samples at once), for the recorder and the logs -------------

def rotations_from_quats(quats_wxyz: np.ndarray) -> np.ndarray:
    """(n, 3, 3) body-to-world rotations of (n, 4) unit quaternions (w, x, y, z).

    The same matrix as mju_quat2Mat, vectorised (a test checks them equal).
    """
    w, x, y, z = np.array(np.asarray(quats_wxyz, dtype=float).T)    # contiguous components (a recorder column is strided)
    R = np.empty((9, w.shape[0]))
    R[0] = w * w + x * x - y * y - z * z
    R[1] = 2 * (x * y - w * z)
    R[2] = 2 * (x * z + w * y)
    R[3] = 2 * (x * y + w * z)
    R[4] = w * w - x * x + y * y - z * z
    R[5] = 2 * (y * z - w * x)
    R[6] = 2 * (x * z - w * y)
    R[7] = 2 * (y * z + w * x)
    R[8] = w * w - x * x - y * y + z * z
    return np.ascontiguousarray(R.T).reshape(-1, 3, 3)


def eulers_from_rotations(R: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Aerospace (roll, pitch, yaw), each (n,), rad, of (n, 3, 3) rotations."""
    # R_NED = D R D flips the signs of the (0,1), (0,2), (1,0), (2,0) entries.
    pitch = np.arcsin(np.clip(R[:, 2, 0], -1.0, 1.0))
    roll = np.arctan2(R[:, 2, 1], R[:, 2, 2])
    yaw = np.arctan2(-R[:, 1, 0], R[:, 0, 0])
    return roll, pitch, yaw


def world_to_body_batch(R: np.ndarray, v_w: np.ndarray) -> np.ndarray:
    """R^T v for (n, 3, 3) rotations and (n, 3) vectors, elementwise so that
    each result does not depend on memory alignment (BLAS or einsum kernels
    may round differently at different addresses)."""
    return np.stack([R[:, 0, i] * v_w[:, 0] + R[:, 1, i] * v_w[:, 1] + R[:, 2, i] * v_w[:, 2]
                     for i in range(3)], axis=1)


def air_data_batch(vel_w: np.ndarray, R: np.ndarray, wind_w: Sequence[float] | np.ndarray = (0.0, 0.0, 0.0)) -> dict:
    """air_data for (n, 3) velocities and (n, 3, 3) attitudes; arrays (n,).

    Also returns vel_b_mps (n, 3), the air-relative velocity in body axes.
    """
    v_air = np.asarray(vel_w, float) - np.asarray(wind_w, float)
    v_b = world_to_body_batch(R, v_air)
    speed = np.sqrt(v_air[:, 0] ** 2 + v_air[:, 1] ** 2 + v_air[:, 2] ** 2)
    ground = np.sqrt(vel_w[:, 0] ** 2 + vel_w[:, 1] ** 2 + vel_w[:, 2] ** 2)
    with np.errstate(invalid="ignore", divide="ignore"):
        beta = np.where(speed > 0, np.arcsin(np.clip(-v_b[:, 1] / np.where(speed > 0, speed, 1), -1, 1)), 0.0)
        gamma = np.where(ground > 0, np.arcsin(np.clip(vel_w[:, 2] / np.where(ground > 0, ground, 1), -1, 1)), 0.0)
    return dict(airspeed_mps=speed, aoa_rad=np.arctan2(-v_b[:, 2], v_b[:, 0]),
                sideslip_rad=beta, flight_path_rad=gamma, vel_b_mps=v_b)


def quat_mul_batch(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Quaternion products a * b of (n, 4) or (4,) arrays (w, x, y, z), as mju_mulQuat."""
    a = np.broadcast_to(np.asarray(a, float), np.broadcast_shapes(np.shape(a), np.shape(b)))
    b = np.broadcast_to(np.asarray(b, float), a.shape)
    w1, x1, y1, z1 = np.moveaxis(a, -1, 0)
    w2, x2, y2, z2 = np.moveaxis(b, -1, 0)
    return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                     w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                     w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], axis=-1)


def axis_angle_quats(axis: Sequence[float] | np.ndarray, angles_rad: np.ndarray) -> np.ndarray:
    """(n, 4) quaternions of rotations by angles (n,) about a unit axis (3,),
    as mju_axisAngle2Quat."""
    half = 0.5 * np.asarray(angles_rad, float)
    return np.concatenate([np.cos(half)[:, None], np.sin(half)[:, None] * np.asarray(axis, float)[None, :]],
                          axis=1)
