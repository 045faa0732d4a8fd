"""rmw_zenoh_cpp 0.10.5's naming, GID and attachment (ros2_wire.rmw_zenoh), sans-IO."""

from __future__ import annotations

import contextlib
import struct

import pytest
import xxhash
import zenoh
import zenoh.ext
from hypothesis import given
from hypothesis import strategies as st

from ros2_wire import types
from ros2_wire.rmw_zenoh import (
    ATTACHMENT_SIZE,
    Durability,
    EntityKind,
    NodeName,
    QosProfile,
    Reliability,
    decode_attachment,
    encode_attachment,
    entity_gid,
    liveliness_key,
    mangle,
    qos_string,
    topic_key,
)

JOINT_STATE = types.message_type(types.JOINT_STATE)
ZID = "bc73285da9c871a85252f8ead24df9a"


def test_data_key_is_domain_topic_type_hash() -> None:
    assert topic_key(0, "/joint_states", JOINT_STATE) == (
        "0/joint_states/sensor_msgs::msg::dds_::JointState_/"
        "RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e"
    )
    assert topic_key(7, "/robot1/c5g/target", JOINT_STATE).startswith("7/robot1/c5g/target/")


def test_names_in_tokens_have_slashes_replaced() -> None:
    assert mangle("/") == "%"
    assert mangle("/robot1/joint_states") == "%robot1%joint_states"


@pytest.mark.parametrize(
    ("qos", "text"),
    [
        (QosProfile(), "::,10:,:,:,,"),  # reliable, volatile, keep last 10
        (QosProfile(durability=Durability.TRANSIENT_LOCAL, depth=1), ":1:,1:,:,:,,"),
        (QosProfile(reliability=Reliability.BEST_EFFORT, depth=42), "2::,:,:,:,,"),
    ],
)
def test_qos_string_leaves_rmw_zenohs_defaults_empty(qos: QosProfile, text: str) -> None:
    assert qos_string(qos) == text


def test_node_token_has_enclave_namespace_and_name() -> None:
    node = NodeName(domain_id=0, namespace="/", name="teleop_bridge")
    token = liveliness_key(node=node, zid=ZID, node_id=0, entity_id=0, kind=EntityKind.NODE)
    assert token == f"@ros2_lv/0/{ZID}/0/0/NN/%/%/teleop_bridge"


def test_publisher_token_in_a_namespace() -> None:
    node = NodeName(domain_id=3, namespace="/robot1", name="teleop_bridge")
    token = liveliness_key(
        node=node, zid=ZID, node_id=0, entity_id=4, kind=EntityKind.PUBLISHER,
        topic=node.resolve("joint_states"), mtype=JOINT_STATE, qos=QosProfile(),
    )  # fmt: skip
    assert token == (
        f"@ros2_lv/3/{ZID}/0/4/MP/%/%robot1/teleop_bridge/%robot1%joint_states/"
        f"sensor_msgs::msg::dds_::JointState_/{JOINT_STATE.type_hash}/::,10:,:,:,,"
    )
    assert len(token.split("/")) == 13  # what rmw_zenoh's Entity::make(keyexpr) requires


def test_an_endpoint_token_needs_its_topic() -> None:
    node = NodeName(domain_id=0, namespace="/", name="n")
    with pytest.raises(ValueError, match="topic"):
        liveliness_key(node=node, zid=ZID, node_id=0, entity_id=1, kind=EntityKind.SUBSCRIPTION)


@pytest.mark.parametrize(
    ("namespace", "name", "domain"),
    [("robot1", "n", 0), ("/robot1/", "n", 0), ("/a//b", "n", 0), ("/", "a/b", 0), ("/", "", 0),
     ("/", "n", 233), ("/", "n", -1)],
)  # fmt: skip
def test_bad_node_names_are_refused(namespace: str, name: str, domain: int) -> None:
    with pytest.raises(ValueError):
        NodeName(domain_id=domain, namespace=namespace, name=name)


def test_relative_topics_resolve_in_the_namespace() -> None:
    assert NodeName(domain_id=0, namespace="/", name="n").resolve("tf") == "/tf"
    assert (
        NodeName(domain_id=0, namespace="/r1", name="n").resolve("c5g/target") == "/r1/c5g/target"
    )
    assert NodeName(domain_id=0, namespace="/r1", name="n").resolve("/tf") == "/tf"


def test_gid_is_xxh3_128_of_the_token_low_half_first() -> None:
    token = f"@ros2_lv/0/{ZID}/0/1/MP/%/%/teleop_bridge/%tf/x/y/::,10:,:,:,,"
    digest = xxhash.xxh3_128(token.encode()).intdigest()
    gid = entity_gid(token)
    assert struct.unpack("<QQ", gid) == (digest & (2**64 - 1), digest >> 64)
    assert entity_gid(token + "x") != gid


def test_attachment_is_zenoh_ext_serialization_of_seq_stamp_and_gid_sequence() -> None:
    gid = bytes(range(16))
    data = encode_attachment(5, 1_700_000_000_123_456_789, gid)
    assert len(data) == ATTACHMENT_SIZE == 33
    seq, stamp, raw = zenoh.ext.z_deserialize(
        tuple[zenoh.ext.Int64, zenoh.ext.Int64, list[zenoh.ext.UInt8]], zenoh.ZBytes(data)
    )
    assert (seq, stamp, bytes(raw)) == (5, 1_700_000_000_123_456_789, gid)
    again = zenoh.ext.z_serialize(
        (zenoh.ext.Int64(5), zenoh.ext.Int64(1_700_000_000_123_456_789),
         [zenoh.ext.UInt8(b) for b in gid])
    )  # fmt: skip
    assert again.to_bytes() == data


def test_attachment_decodes_whole_and_refuses_short_long_and_bad_lengths() -> None:
    data = encode_attachment(1, 2, b"\xaa" * 16)
    got = decode_attachment(data)
    assert (got.sequence_number, got.source_timestamp_ns, got.gid) == (1, 2, b"\xaa" * 16)
    for bad in (data[:-1], data + b"\x00", data[:16] + b"\x0f" + data[17:]):
        with pytest.raises(ValueError):
            decode_attachment(bad)


@given(st.binary(max_size=64))
def test_decoding_arbitrary_bytes_is_an_attachment_or_a_value_error(data: bytes) -> None:
    with contextlib.suppress(ValueError):
        decode_attachment(data)


def test_gid_matches_rmw_zenohs_own_xxh3() -> None:
    """The expected digest: rmw_zenoh_cpp 0.10.5's ``src/detail/simplified_xxhash3.cpp``
    compiled and run on this token (high64 then low64 printed); the GID is low64, high64 LE."""
    token = (
        "@ros2_lv/0/bc73285da9c871a85252f8ead24df9a/0/1/MP/%/%/teleop_bridge/%robot_description/"
        "std_msgs::msg::dds_::String_/"
        "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18/:1:,1:,:,:,,"
    )
    assert entity_gid(token).hex() == "3e31491ce9ae77af728ce9e3819848e3"
    # digest e3489881e3e98c72 af77aee91c49313e (high, low)
