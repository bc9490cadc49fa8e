"""Foxglove well-known messages for the 3D view (foxglove-schemas-protobuf).

/tf: foxglove.FrameTransforms; /scene: one frame-locked foxglove.SceneUpdate
with each body's visual geoms as triangle lists (Foxglove's 3D panel does
not read MJCF). Quaternions: MuJoCo (w, x, y, z) -> Foxglove (x, y, z, w),
converted here and nowhere else.
"""
from __future__ import annotations

import math

import mujoco
import numpy as np
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

# FrameTransforms written in protobuf's wire format directly (foxglove/FrameTransforms.proto:
# transforms = 1; FrameTransform: timestamp = 1, parent_frame_id = 2, child_frame_id = 3,
# translation = 4 (Vector3 x, y, z = 1..3), rotation = 5 (Quaternion x, y, z, w = 1..4), doubles
# as fixed64): four times faster than building the message objects, for the same decoded
# messages (tests/logs compare them); every double is written, zeros included.
_VECTOR3 = np.dtype([("t1", "u1"), ("x", "<f8"), ("t2", "u1"), ("y", "<f8"), ("t3", "u1"), ("z", "<f8")])
_QUATERNION = np.dtype([("t1", "u1"), ("x", "<f8"), ("t2", "u1"), ("y", "<f8"), ("t3", "u1"), ("z", "<f8"),
                        ("t4", "u1"), ("w", "<f8")])
_TRANSLATION_TAG = bytes((0x22, _VECTOR3.itemsize))
_ROTATION_TAG = bytes((0x2A, _QUATERNION.itemsize))


def _varint(n: int) -> bytes:
    """A non-negative int as a protobuf varint."""
    out = bytearray()
    while n > 0x7F:
        out.append((n & 0x7F) | 0x80)
        n >>= 7
    out.append(n)
    return bytes(out)


def _length_delimited(tag: int, payload: bytes) -> bytes:
    return bytes((tag,)) + _varint(len(payload)) + payload


def _packed(dtype: np.dtype, tags: tuple[int, ...], columns: list[np.ndarray]) -> bytes:
    """The fields' tag bytes and doubles of n sub-messages, each itemsize bytes, back to back."""
    rec = np.empty(columns[0].shape[0], dtype)
    for k, (tag, col) in enumerate(zip(tags, columns)):
        rec[f"t{k + 1}"] = tag
        rec[dtype.names[2 * k + 1]] = col
    return rec.tobytes()


def frame_transforms(t_ns: np.ndarray, frames: list[tuple[str, str, np.ndarray, np.ndarray]]) -> list[bytes]:
    """Serialized FrameTransforms, one per time.

    t_ns: (n,) log times; frames: [(parent, child, positions (n, 3) m,
    quaternions (n, 4) MuJoCo w-first)]. Each transform's timestamp is its
    message's log time.
    """
    parts = []
    for parent, child, pos, q in frames:
        ids = _length_delimited(0x12, parent.encode()) + _length_delimited(0x1A, child.encode())
        translation = _packed(_VECTOR3, (0x09, 0x11, 0x19), [pos[:, 0], pos[:, 1], pos[:, 2]])
        rotation = _packed(_QUATERNION, (0x09, 0x11, 0x19, 0x21), [q[:, 1], q[:, 2], q[:, 3], q[:, 0]])
        parts.append((ids, translation, rotation))
    nv, nq = _VECTOR3.itemsize, _QUATERNION.itemsize
    out = []
    for i, t in enumerate(np.asarray(t_ns).tolist()):
        seconds, nanos = divmod(t, 1_000_000_000)
        stamp = _length_delimited(0x0A, (b"\x08" + _varint(seconds) if seconds else b"")
                                  + (b"\x10" + _varint(nanos) if nanos else b""))
        msg = bytearray()
        for ids, translation, rotation in parts:
            body = (stamp + ids + _TRANSLATION_TAG + translation[nv * i:nv * (i + 1)]
                    + _ROTATION_TAG + rotation[nq * i:nq * (i + 1)])
            msg += _length_delimited(0x0A, body)
        out.append(bytes(msg))
    return out


def scene_update(model: mujoco.MjModel) -> SceneUpdate:
    """One frame-locked SceneUpdate drawing each body's visual geoms (indexed
    triangle lists: the vertices and, three per triangle, their indices), each
    entity in its body's frame (frame_id = body name)."""
    scene = SceneUpdate()
    for b in range(1, model.nbody):
        ent = scene.entities.add()
        ent.frame_id = model.body(b).name
        ent.id = model.body(b).name
        ent.frame_locked = True
        for g in range(model.ngeom):
            if model.geom_bodyid[g] != b:
                continue
            verts, faces = geom_triangles(model, g)
            tri = ent.triangles.add()
            tri.pose.orientation.w = 1.0
            rgba = model.geom_rgba[g] if model.geom_matid[g] < 0 else model.mat_rgba[model.geom_matid[g]]
            tri.color.r, tri.color.g, tri.color.b, tri.color.a = (float(x) for x in rgba)
            for v in verts.tolist():   # each vertex once; the faces index them
                p = tri.points.add()
                p.x, p.y, p.z = v
            tri.indices.extend(faces.ravel().tolist())
    return scene


def geom_triangles(model: mujoco.MjModel, g: int) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (k, 3) in the body frame and faces (f, 3) of a mesh or capsule geom."""
    R = np.empty(9)
    mujoco.mju_quat2Mat(R, model.geom_quat[g])
    R = R.reshape(3, 3)
    if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
        mid = model.geom_dataid[g]
        v0, nv = model.mesh_vertadr[mid], model.mesh_vertnum[mid]
        f0, nf = model.mesh_faceadr[mid], model.mesh_facenum[mid]
        verts = model.mesh_vert[v0:v0 + nv]
        faces = model.mesh_face[f0:f0 + nf]
    else:  # capsule or cylinder along local z: a 12-sided prism over its full length
        radius, half = model.geom_size[g][0], model.geom_size[g][1] + model.geom_size[g][0]
        ang = np.linspace(0, 2 * math.pi, 12, endpoint=False)
        ring = np.stack([radius * np.cos(ang), radius * np.sin(ang)], axis=1)
        verts = np.concatenate([np.c_[ring, np.full(12, -half)], np.c_[ring, np.full(12, half)]])
        faces = np.array([f for i in range(12)
                          for f in ((i, (i + 1) % 12, 12 + i), ((i + 1) % 12, 12 + (i + 1) % 12, 12 + i))])
    return verts @ R.T + model.geom_pos[g], faces
