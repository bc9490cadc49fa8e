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
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.Quaternion_pb2 import Quaternion
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from foxglove_schemas_protobuf.Vector3_pb2 import Vector3
from google.protobuf.timestamp_pb2 import Timestamp


def frame_transforms(t_ns: np.ndarray, frames: list[tuple[str, str, np.ndarray, np.ndarray]]) -> list[bytes]:
    """Serialized FrameTransforms, one per time.

    t_ns: (n,) log times; frames: [(parent, child, positions (n, 3) m,
    quaternions (n, 4) MuJoCo w-first)]. Each transform's timestamp is its
    message's log time.
    """
    out = []
    for i, t in enumerate(np.asarray(t_ns).tolist()):
        stamp = Timestamp(seconds=t // 1_000_000_000, nanos=t % 1_000_000_000)
        out.append(FrameTransforms(transforms=[
            FrameTransform(timestamp=stamp, parent_frame_id=parent, child_frame_id=child,
                           translation=Vector3(x=pos[i, 0], y=pos[i, 1], z=pos[i, 2]),
                           rotation=Quaternion(x=q[i, 1], y=q[i, 2], z=q[i, 3], w=q[i, 0]))
            for parent, child, pos, q in frames]).SerializeToString())
    return out


def scene_update(model: mujoco.MjModel) -> SceneUpdate:
    """One frame-locked SceneUpdate drawing each body's visual geoms (triangles),
    each entity in its body's frame (frame_id = body name)."""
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
            for i in faces.ravel():
                p = tri.points.add()
                p.x, p.y, p.z = (float(x) for x in verts[i])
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
