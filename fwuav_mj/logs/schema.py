"""The project's own protobuf messages for the logs, and a fast batch encoder.

Each message holds only ``double`` scalars and ``repeated double`` arrays of
a length fixed for the run (proto3, packed), so that Foxglove can plot any
field and plot an array against its index. The descriptors are built here in
code, without protoc. A message with this shape has a fixed wire layout, so a
batch of samples is encoded at once with numpy (a few microseconds per
message, where building protobuf objects costs 12-17 us). Decoding uses
protobuf itself from the schema stored in the file.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import TYPE_CHECKING

import numpy as np
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

from fwuav_mj.sim.autopilot import TERMS as CONTROL_TERMS

if TYPE_CHECKING:
    from google.protobuf.message import Message

PACKAGE = "fwuav"
FILE_NAME = "fwuav/log.proto"

# message -> [(field, length)], length None for a scalar double. Array lengths
# that depend on the run ("strips", "nq") are filled in by MessageLayout.
def logged_name(term: str) -> str:
    """A controller term's field in the log: angles in degrees (``_rad`` -> ``_deg``)."""
    return term[:-4] + "_deg" if term.endswith("_rad") else term


MESSAGES = {
    "State": [
        ("t_s", None), ("position_w_m", 3), ("quat_wxyz", 4), ("euler_deg", 3),
        ("vel_w_mps", 3), ("vel_b_mps", 3), ("omega_b_radps", 3),
        ("airspeed_mps", None), ("aoa_deg", None), ("sideslip_deg", None),
        ("flight_path_deg", None), ("altitude_m", None), ("climb_rate_mps", None),
        ("force_b_N", 3), ("moment_b_Nm", 3), ("fuselage_position_w_m", 3), ("qpos", "nq"),
    ],
    "Wings": [
        ("t_s", None), ("phi_rad", None), ("phi_dot_radps", None), ("phi_ddot_radps2", None),
        ("downstroke_weight", None), ("flap_angle_rad", 2), ("flap_rate_radps", 2),
        ("force_left_b_N", 3), ("moment_left_b_Nm", 3), ("force_right_b_N", 3), ("moment_right_b_Nm", 3),
        ("actuator_torque_Nm", 2), ("actuator_power_W", 2), ("power_W", None),
    ],
    "WingStrips": [
        ("t_s", None), ("lift_per_span_Npm", "strips"), ("alpha_e_rad", "strips"),
        ("gamma_m2ps", "strips"), ("twist_rad", "strips"), ("section_cl", "strips"),
        ("lag_angle_rad", "strips"), ("attached_fraction", "strips"),
    ],
    "Tail": [
        ("t_s", None), ("angle_deg", None), ("joint_angle_deg", None), ("lift_N", None),
        ("moment_Nm", None), ("speed_mps", None), ("force_b_N", 3),
        ("command_deg", None), ("actuator_torque_Nm", None),
    ],
    "Wind": [
        ("t_s", None), ("wind_w_mps", 3), ("wind_b_mps", 3),
    ],
    # the autopilot's terms (fwuav_mj.sim.autopilot.TERMS), angles in degrees
    "Control": [("t_s", None)] + [(logged_name(n), None) for n in CONTROL_TERMS],
}


@cache
def file_descriptor() -> descriptor_pb2.FileDescriptorProto:
    fd = descriptor_pb2.FileDescriptorProto(name=FILE_NAME, package=PACKAGE, syntax="proto3")
    for name, fields in MESSAGES.items():
        msg = fd.message_type.add(name=name)
        for number, (field, length) in enumerate(fields, start=1):
            f = msg.field.add(name=field, number=number, type=descriptor_pb2.FieldDescriptorProto.TYPE_DOUBLE)
            f.label = (descriptor_pb2.FieldDescriptorProto.LABEL_OPTIONAL if length is None
                       else descriptor_pb2.FieldDescriptorProto.LABEL_REPEATED)
    return fd


@cache
def _pool():
    pool = descriptor_pool.DescriptorPool()
    pool.Add(file_descriptor())
    return pool


def message_class(name: str) -> type[Message]:
    """The protobuf message class fwuav.<name>."""
    return message_factory.GetMessageClass(_pool().FindMessageTypeByName(f"{PACKAGE}.{name}"))


def schema_data() -> bytes:
    """A serialized FileDescriptorSet holding our messages (MCAP schema data)."""
    return descriptor_pb2.FileDescriptorSet(file=[file_descriptor()]).SerializeToString()


def _varint(value: int) -> bytes:
    out = bytearray()
    while True:
        b = value & 0x7F
        value >>= 7
        if value:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


@dataclass
class MessageLayout:
    """Fixed wire layout of one message type for the run's array lengths.

    encode(columns) takes {field: (n,) or (n, length) float array} and returns
    an (n, size) uint8 array whose rows are the serialized messages.
    """
    name: str
    fields: list            # [(field, length or None)]
    size: int
    offsets: dict           # field -> byte offset of its first double
    header: np.ndarray      # (size,) uint8 with tags and lengths, zeros elsewhere

    @classmethod
    def build(cls, name: str, **lengths: int) -> MessageLayout:
        fields, chunks, offsets, pos = [], [], {}, 0
        for number, (field, length) in enumerate(MESSAGES[name], start=1):
            n = lengths[length] if isinstance(length, str) else length
            if n is None:
                tag = _varint(number << 3 | 1)           # wire type 1: 64-bit
                chunks.append(tag + bytes(8))
                offsets[field] = pos + len(tag)
            else:
                if n == 0:
                    fields.append((field, 0))
                    continue                             # an empty packed field is simply absent
                tag = _varint(number << 3 | 2) + _varint(8 * n)  # wire type 2: packed
                chunks.append(tag + bytes(8 * n))
                offsets[field] = pos + len(tag)
            fields.append((field, n))
            pos += len(chunks[-1])
        header = np.frombuffer(b"".join(chunks), dtype=np.uint8).copy()
        return cls(name, fields, pos, offsets, header)

    def encode(self, columns: dict) -> np.ndarray:
        n = len(next(iter(columns.values())))
        out = np.repeat(self.header[None, :], n, axis=0)
        for field, length in self.fields:
            if length == 0:
                continue
            o = self.offsets[field]
            width = 8 * (length or 1)
            values = np.ascontiguousarray(np.asarray(columns[field], dtype="<f8").reshape(n, length or 1))
            out[:, o:o + width] = values.view(np.uint8).reshape(n, width)
        return out
