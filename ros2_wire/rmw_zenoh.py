"""rmw_zenoh_cpp's wire conventions, sans-IO: key expressions, liveliness tokens, QoS strings, the
entity GID and the sample attachment.

Target: rmw_zenoh_cpp 0.10.5, the release ROS 2 Lyrical Luth ships (ros/rosdistro
``lyrical/distribution.yaml``; sources at ros2-gbp/rmw_zenoh-release tag
``release/lyrical/rmw_zenoh_cpp/0.10.5-1``). Each rule names the file of that tag it follows.

- Data key expression (``src/detail/liveliness_utils.cpp``, ``TopicInfo::TopicInfo``):
  ``<domain>/<topic without its outer slashes>/<dds type name>/<type hash>``, e.g.
  ``0/joint_states/sensor_msgs::msg::dds_::JointState_/RIHS01_a13e…``.
- Liveliness token (same file, ``Entity::Entity``):
  ``@ros2_lv/<domain>/<zid>/<node id>/<entity id>/<NN|MP|MS>/<enclave>/<namespace>/<node>``
  and for a publisher (``MP``) or subscription (``MS``) ``/<topic>/<type>/<hash>/<qos>``; every
  name has its ``/`` replaced by ``%`` (``mangle_name``), so the root namespace is ``%``.
- QoS string (``qos_to_keyexpr``): ``reliability:durability:history,depth:deadline_s,deadline_ns:
  lifespan_s,lifespan_ns:liveliness,lease_s,lease_ns``, each field empty when it equals
  rmw_zenoh's default (``src/detail/qos.cpp``: reliable, volatile, keep-last 42, infinite).
- GID: the 128-bit XXH3 hash of the entity's liveliness key expression, low 64 bits then high
  64 bits, little-endian (``Entity::Entity``, ``simplified_xxhash3.cpp``).
- Attachment (``src/detail/attachment_helpers.cpp``, ``serialize_to_zbytes``): zenoh-ext
  serialization of ``int64 sequence_number`` (from 1, +1 per publication,
  ``rmw_publisher_data.cpp``), ``int64 source_timestamp`` (the wall clock in ns,
  ``get_system_time_in_ns``) and ``std::array<uint8_t, 16> gid`` (a sequence: LEB128 length 16,
  then the bytes): 33 bytes. A subscriber drops a sample without one.
"""

from __future__ import annotations

import enum
import struct
from dataclasses import dataclass

import xxhash

from ros2_wire.types import MessageType

__all__ = [
    "ADMIN_SPACE",
    "ATTACHMENT_SIZE",
    "GID_SIZE",
    "Attachment",
    "Durability",
    "EntityKind",
    "NodeName",
    "QosProfile",
    "Reliability",
    "decode_attachment",
    "encode_attachment",
    "entity_gid",
    "liveliness_key",
    "mangle",
    "qos_string",
    "topic_key",
]

ADMIN_SPACE = "@ros2_lv"
GID_SIZE = 16
"""RMW_GID_STORAGE_SIZE of rmw (``rmw/types.h``) since Iron."""
_ATTACHMENT = struct.Struct(f"<qqB{GID_SIZE}s")
ATTACHMENT_SIZE = _ATTACHMENT.size
DEFAULT_ENCLAVE = "/"
"""rcl's enclave when none is configured."""
DEFAULT_DEPTH = 42
"""rmw_zenoh's default history depth (``qos.cpp``); a field equal to it is left empty."""


class EntityKind(enum.StrEnum):
    NODE = "NN"
    PUBLISHER = "MP"
    SUBSCRIPTION = "MS"


class Reliability(enum.IntEnum):
    """``rmw_qos_reliability_policy_e``."""

    RELIABLE = 1
    BEST_EFFORT = 2


class Durability(enum.IntEnum):
    """``rmw_qos_durability_policy_e``."""

    TRANSIENT_LOCAL = 1
    VOLATILE = 2


class History(enum.IntEnum):
    """``rmw_qos_history_policy_e``."""

    KEEP_LAST = 1
    KEEP_ALL = 2


@dataclass(frozen=True, slots=True, kw_only=True)
class QosProfile:
    """The QoS of one endpoint (deadline, lifespan and liveliness lease are infinite)."""

    reliability: Reliability = Reliability.RELIABLE
    durability: Durability = Durability.VOLATILE
    history: History = History.KEEP_LAST
    depth: int = 10

    def __post_init__(self) -> None:
        if not 1 <= self.depth <= 1_000_000:
            raise ValueError(f"QoS depth must be in 1 … 1000000, got {self.depth}")


@dataclass(frozen=True, slots=True, kw_only=True)
class NodeName:
    """A node's place in the graph: domain, namespace (``/`` or ``/a/b``), name, enclave."""

    domain_id: int
    namespace: str
    name: str
    enclave: str = DEFAULT_ENCLAVE

    def __post_init__(self) -> None:
        if not 0 <= self.domain_id <= 232:
            raise ValueError(f"ROS domain id must be in 0 … 232, got {self.domain_id}")
        ns = self.namespace
        if not ns.startswith("/") or (ns != "/" and (ns.endswith("/") or "//" in ns)):
            raise ValueError(f"namespace must be / or /name[/name…], got {ns!r}")
        if not self.name or "/" in self.name:
            raise ValueError(f"node name must be one name without /, got {self.name!r}")

    def resolve(self, topic: str) -> str:
        """A topic name as ROS resolves it in this namespace: absolute names stay."""
        if topic.startswith("/"):
            return topic
        return f"/{topic}" if self.namespace == "/" else f"{self.namespace}/{topic}"


def mangle(name: str) -> str:
    """A name inside a liveliness token: every ``/`` becomes ``%`` (``mangle_name``)."""
    return name.replace("/", "%")


def topic_key(domain_id: int, topic: str, mtype: MessageType) -> str:
    """The data key expression of `topic` (fully qualified) carrying `mtype`."""
    return f"{domain_id}/{topic.strip('/')}/{mtype.dds_name}/{mtype.type_hash}"


def qos_string(qos: QosProfile) -> str:
    """`qos` as rmw_zenoh writes it in a token (``qos_to_keyexpr``)."""
    reliability = "" if qos.reliability == Reliability.RELIABLE else str(int(qos.reliability))
    durability = "" if qos.durability == Durability.VOLATILE else str(int(qos.durability))
    history = "" if qos.history == History.KEEP_LAST else str(int(qos.history))
    depth = "" if qos.depth == DEFAULT_DEPTH else str(qos.depth)
    # deadline, lifespan and the liveliness lease: infinite, the default, so empty.
    return f"{reliability}:{durability}:{history},{depth}:,:,:,,"


def liveliness_key(
    *,
    node: NodeName,
    zid: str,
    node_id: int,
    entity_id: int,
    kind: EntityKind,
    topic: str | None = None,
    mtype: MessageType | None = None,
    qos: QosProfile | None = None,
) -> str:
    """The liveliness token of a node (`kind` NODE, no topic) or of one of its endpoints."""
    parts = [
        ADMIN_SPACE,
        str(node.domain_id),
        zid,
        str(node_id),
        str(entity_id),
        str(kind),
        mangle(node.enclave),
        mangle(node.namespace),
        mangle(node.name),
    ]
    if kind != EntityKind.NODE:
        if topic is None or mtype is None or qos is None:
            raise ValueError("an endpoint's token needs its topic, type and QoS")
        parts += [mangle(topic), mangle(mtype.dds_name), mangle(mtype.type_hash), qos_string(qos)]
    return "/".join(parts)


def entity_gid(token: str) -> bytes:
    """The 16-byte GID rmw_zenoh derives from an entity's liveliness token."""
    digest = xxhash.xxh3_128_intdigest(token.encode())
    return struct.pack("<QQ", digest & 0xFFFF_FFFF_FFFF_FFFF, digest >> 64)


@dataclass(frozen=True, slots=True, kw_only=True)
class Attachment:
    """What rmw_zenoh attaches to every sample."""

    sequence_number: int
    source_timestamp_ns: int
    gid: bytes


def encode_attachment(sequence_number: int, source_timestamp_ns: int, gid: bytes) -> bytes:
    """The 33-byte attachment (zenoh-ext serialization, see the module docstring)."""
    return _ATTACHMENT.pack(sequence_number, source_timestamp_ns, GID_SIZE, gid)


def decode_attachment(data: bytes | memoryview) -> Attachment:
    """An attachment from its bytes; ValueError when they are not one."""
    if len(data) != ATTACHMENT_SIZE:
        raise ValueError(f"an rmw_zenoh attachment is {ATTACHMENT_SIZE} bytes, got {len(data)}")
    seq, stamp, length, gid = _ATTACHMENT.unpack(data)
    if length != GID_SIZE:
        raise ValueError(f"attachment GID length {length}, not {GID_SIZE}")
    return Attachment(sequence_number=seq, source_timestamp_ns=stamp, gid=gid)
