"""The ROS 2 message types the bridge speaks, from the definitions in ``msg/`` (ROS 2 Lyrical).

For each type: its ROS name (``sensor_msgs/msg/JointState``), the name rmw_zenoh puts in key
expressions (``sensor_msgs::msg::dds_::JointState_``, rmw_zenoh_cpp
``src/detail/type_support_common.cpp`` ``_create_type_name``), its REP 2016 type hash
(``RIHS01_<sha256>``, computed from the definitions by rosbags' implementation of REP 2016), the
concatenated definition text (the ``ros2msg`` schema MCAP and Foxglove read) and a CDR encoder
(mcap-ros2-support's serializer: little-endian CDR with its 4-byte encapsulation header
``00 01 00 00``, what rmw_zenoh, rosbag2 and MCAP carry).

The definitions are read from the ``.msg`` files shipped with the package, not from a ROS
installation or a typestore of rosbags' own: the tests check the hashes against the values the
ROS 2 distribution publishes and against rosbags' ``ROS2_LYRICAL`` store.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ros2_wire.errors import MessageTypeError

__all__ = [
    "DIAGNOSTIC_ARRAY",
    "DISTRIBUTION",
    "FLOAT64_MULTI_ARRAY",
    "JOINT_STATE",
    "JOINT_TRAJECTORY",
    "MARKER_ARRAY",
    "MSG_DIR",
    "STRING",
    "TF_MESSAGE",
    "MessageType",
    "message_type",
]

DISTRIBUTION = "lyrical"
"""ROS 2 Lyrical Luth (May 2026), the LTS distribution the definitions come from."""
MSG_DIR = Path(__file__).with_name("msg")

JOINT_STATE = "sensor_msgs/msg/JointState"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
STRING = "std_msgs/msg/String"
FLOAT64_MULTI_ARRAY = "std_msgs/msg/Float64MultiArray"
DIAGNOSTIC_ARRAY = "diagnostic_msgs/msg/DiagnosticArray"
MARKER_ARRAY = "visualization_msgs/msg/MarkerArray"
JOINT_TRAJECTORY = "trajectory_msgs/msg/JointTrajectory"

Encoder = Callable[[Any], bytes]


@dataclass(frozen=True, slots=True, kw_only=True)
class MessageType:
    """One ROS 2 message type as the bridge puts it on the wire."""

    name: str
    dds_name: str
    type_hash: str
    definition: str
    encode: Encoder

    @property
    def package(self) -> str:
        return self.name.split("/", 1)[0]


def dds_name(name: str) -> str:
    """``pkg/msg/Name`` as rmw_zenoh names it in key expressions: ``pkg::msg::dds_::Name_``."""
    parts = name.split("/")
    if len(parts) != 3 or not all(parts):
        raise MessageTypeError(f"{name!r} is not a ROS 2 type name pkg/msg/Name")
    package, kind, short = parts
    return f"{package}::{kind}::dds_::{short}_"


@functools.cache
def _typestore() -> Any:
    """A rosbags typestore holding exactly the definitions in ``msg/``."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.EMPTY)
    types: dict[str, Any] = {}
    for path in sorted(MSG_DIR.glob("*/msg/*.msg")):
        name = f"{path.parent.parent.name}/msg/{path.stem}"
        try:
            types.update(get_types_from_msg(path.read_text(encoding="utf-8"), name))
        except Exception as exc:  # rosbags raises its own parser errors
            raise MessageTypeError(f"{path.name}: cannot read the definition: {exc}") from exc
    store.register(types)
    return store


def type_hashes() -> Mapping[str, str]:
    """Every carried type's RIHS01 hash, by ROS name."""
    store = _typestore()
    return {name: str(store.hash_rihs01(name)) for name in sorted(store.fielddefs)}


@functools.cache
def message_type(name: str) -> MessageType:
    """The type `name` (``pkg/msg/Name``); MessageTypeError if its definition is not carried."""
    from mcap_ros2._dynamic import serialize_dynamic

    store = _typestore()
    if name not in store.fielddefs:
        raise MessageTypeError(f"no definition of {name} in {MSG_DIR.name}/")
    definition = str(store.generate_msgdef(name, ros_version=2)[0])
    encoders = serialize_dynamic(name, definition)
    return MessageType(
        name=name,
        dds_name=dds_name(name),
        type_hash=str(store.hash_rihs01(name)),
        definition=definition,
        encode=encoders[name],
    )


def decode(name: str, data: bytes | memoryview) -> Any:
    """A CDR message of type `name` decoded by rosbags (an independent decoder, for readers and
    tests); MessageTypeError when the bytes are not one."""
    try:
        return _typestore().deserialize_cdr(bytes(data), name)
    except Exception as exc:  # rosbags raises struct, index and its own errors
        raise MessageTypeError(f"not a CDR {name}: {exc}") from exc
