"""/tf messages written in protobuf's wire format (fwuav_mj.logs.foxglove)
decode to the messages the protobuf classes build, field for field."""
import numpy as np
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.Quaternion_pb2 import Quaternion
from foxglove_schemas_protobuf.Vector3_pb2 import Vector3
from google.protobuf.timestamp_pb2 import Timestamp

from fwuav_mj.logs.foxglove import frame_transforms


def _built(t_ns, frames):
    out = []
    for i, t in enumerate(t_ns.tolist()):
        stamp = Timestamp(seconds=t // 1_000_000_000, nanos=t % 1_000_000_000)
        out.append(FrameTransforms(transforms=[
            FrameTransform(timestamp=stamp, parent_frame_id=parent, child_frame_id=child,
                           translation=Vector3(x=p[i, 0], y=p[i, 1], z=p[i, 2]),
                           rotation=Quaternion(x=q[i, 1], y=q[i, 2], z=q[i, 3], w=q[i, 0]))
            for parent, child, p, q in frames]))
    return out


def test_wire_format_decodes_to_the_built_messages():
    rng = np.random.default_rng(3)
    n = 300
    # times from 0 (no seconds, no nanos) past 2^31 ns and several seconds (multi-byte varints)
    t_ns = np.concatenate([[0, 1, 127, 128, 999_999_999, 1_000_000_000], rng.integers(0, 10**12, n - 6)])
    frames = [("world", "fuselage", rng.standard_normal((n, 3)), rng.standard_normal((n, 4))),
              ("fuselage", "wing_left", np.zeros((n, 3)), np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))),   # zeros
              ("fuselage", "tail_\u00e9", np.broadcast_to([-0.3, 0.0, 0.01], (n, 3)), rng.standard_normal((n, 4)))]
    ours = [FrameTransforms.FromString(b) for b in frame_transforms(t_ns, frames)]
    assert ours == _built(t_ns, frames)
    assert ours[4].transforms[0].timestamp.nanos == 999_999_999 and ours[5].transforms[0].timestamp.seconds == 1
