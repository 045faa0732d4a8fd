"""The ROS 2 message types: REP 2016 hashes from the carried Lyrical definitions, DDS names, CDR."""

from __future__ import annotations

import re

import pytest
from rosbags.typesys import Stores, get_typestore

from ros2_wire import types
from ros2_wire.errors import MessageTypeError
from tests.conftest import REPO_ROOT

# RIHS01 hashes as ROS 2 publishes them: the values a Jazzy install generates
# (share/<package>/msg/<Name>.json, "type_hashes") and shows in `ros2 topic info -v` ("Topic type
# hash", e.g. std_msgs/String in the roc documentation,
# https://bresilla.github.io/roc/implementation/topic_info.html) and in rmw_zenoh key expressions
# captured from Jazzy graphs, as public projects carry them. The definitions of these types are
# byte-identical in common_interfaces 5.3.7 (Jazzy) and 5.9.2 (what Lyrical branched from; see
# ros2_wire/msg/README.md), so Lyrical publishes the same values.
PUBLISHED = {
    types.JOINT_STATE: "RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e",
    types.TF_MESSAGE: "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087",
    types.STRING: "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18",
    types.FLOAT64_MULTI_ARRAY: (
        "RIHS01_1025ddc6b9552d191f89ef1a8d2f60f3d373e28b283d8891ddcc974e8c55397f"
    ),
    types.DIAGNOSTIC_ARRAY: (
        "RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e"
    ),
    types.MARKER_ARRAY: "RIHS01_86cb8800b6fb05b5eff1abd7a56f62a5641d3ae9a1c29e78e67e704f1d067dcf",
    # Kilted's generated share/trajectory_msgs/msg/JointTrajectory.json (ros-trajectory-msgs 5.5.1)
    types.JOINT_TRAJECTORY: (
        "RIHS01_179b33eba59d676f6d967ac71fe35e7ca2f64b2f3928f4a018cec115e213796e"
    ),
    # dependencies
    "std_msgs/msg/Header": (
        "RIHS01_f49fb3ae2cf070f793645ff749683ac6b06203e41c891e17701b1cb597ce6a01"
    ),
    "builtin_interfaces/msg/Time": (
        "RIHS01_b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197"
    ),
    "std_msgs/msg/MultiArrayLayout": (
        "RIHS01_4c66e6f78e740ac103a94cf63259f968e48c617e7699e829b63c21a5cb50dac6"
    ),
    "std_msgs/msg/MultiArrayDimension": (
        "RIHS01_5e773a60a4c7fc8a54985f307c7837aa2994252a126c301957a24e31282c9cbe"
    ),
    "diagnostic_msgs/msg/DiagnosticStatus": (
        "RIHS01_b0e3e692ea2d54a8af2f4ef1930e81556a2db55216b771f8a7d2724ed47bf0e4"
    ),
    "diagnostic_msgs/msg/KeyValue": (
        "RIHS01_d68081eaa540288c5440753baecef0c4e16e81a5f78ad68902ded5100413bb42"
    ),
    "trajectory_msgs/msg/JointTrajectoryPoint": (
        "RIHS01_de8907036d8bd45aac6f30cc9044a3d4a329c42cbf719aff7d95a584cfa532d7"
    ),
    "builtin_interfaces/msg/Duration": (
        "RIHS01_e8d009f659816f758b75334ee1a9ca5b5c0b859843261f14c7f937349599d93b"
    ),
    "visualization_msgs/msg/Marker": (
        "RIHS01_45b13ccf791f225962bf74e746f9644518855d783a6f42ba0cc14fde2b4f3ce0"
    ),
}


@pytest.mark.parametrize("name", sorted(PUBLISHED))
def test_hash_computed_from_the_carried_definition_is_the_published_one(name: str) -> None:
    assert types.type_hashes()[name] == PUBLISHED[name]


def test_hashes_agree_with_rosbags_own_lyrical_typestore() -> None:
    store = get_typestore(Stores.ROS2_LYRICAL)
    ours = types.type_hashes()
    assert ours == {name: store.hash_rihs01(name) for name in ours}


def test_every_dependency_of_the_seven_types_is_carried() -> None:
    carried = set(types.type_hashes())
    assert len(carried) == 26
    for name in (
        types.JOINT_STATE, types.TF_MESSAGE, types.STRING, types.FLOAT64_MULTI_ARRAY,
        types.DIAGNOSTIC_ARRAY, types.MARKER_ARRAY, types.JOINT_TRAJECTORY,
    ):  # fmt: skip
        assert types.message_type(name).type_hash == PUBLISHED[name]


def test_dds_name_is_rmw_zenohs_mangled_type_name() -> None:
    assert types.dds_name(types.JOINT_STATE) == "sensor_msgs::msg::dds_::JointState_"
    assert types.message_type(types.TF_MESSAGE).dds_name == "tf2_msgs::msg::dds_::TFMessage_"


@pytest.mark.parametrize("bad", ["JointState", "sensor_msgs/JointState", "a//b", ""])
def test_a_type_name_that_is_not_pkg_msg_name_is_refused(bad: str) -> None:
    with pytest.raises(MessageTypeError):
        types.dds_name(bad)


def test_an_uncarried_type_is_refused_with_its_name() -> None:
    with pytest.raises(MessageTypeError, match="nav_msgs/msg/Odometry"):
        types.message_type("nav_msgs/msg/Odometry")


def test_cdr_has_the_little_endian_encapsulation_header_and_rosbags_decodes_it() -> None:
    mtype = types.message_type(types.FLOAT64_MULTI_ARRAY)
    cdr = mtype.encode({"layout": {"dim": [], "data_offset": 0}, "data": [0.5, -1.0]})
    assert cdr[:4] == b"\x00\x01\x00\x00"
    decoded = get_typestore(Stores.ROS2_LYRICAL).deserialize_cdr(cdr, types.FLOAT64_MULTI_ARRAY)
    assert list(decoded.data) == [0.5, -1.0]


def test_the_schema_text_starts_with_the_type_and_names_its_dependencies() -> None:
    definition = types.message_type(types.JOINT_STATE).definition
    assert definition.startswith("std_msgs/Header header")
    assert "MSG: std_msgs/Header" in definition and "MSG: builtin_interfaces/Time" in definition


@pytest.mark.parametrize("data", [b"", b"\x00\x01\x00\x00", b"\x00\x01\x00\x00\xff\xff\xff\xff"])
def test_bytes_that_are_no_message_are_a_message_type_error(data: bytes) -> None:
    with pytest.raises(MessageTypeError):
        types.decode(types.FLOAT64_MULTI_ARRAY, data)


def test_the_readme_s_hashes_are_the_computed_ones() -> None:
    """The README's table of types and hashes (a user copies them) stays true."""
    readme = (REPO_ROOT / "README.md").read_text("utf-8")
    rows = re.findall(r"\| `([a-z_0-9]+/msg/[A-Za-z0-9]+)` \| `([0-9a-f]{64})` \|", readme)
    assert {name for name, _ in rows} == {
        types.JOINT_STATE,
        types.TF_MESSAGE,
        types.STRING,
        types.FLOAT64_MULTI_ARRAY,
        types.DIAGNOSTIC_ARRAY,
        types.MARKER_ARRAY,
        types.JOINT_TRAJECTORY,
    }
    for name, digest in rows:
        assert types.type_hashes()[name] == f"RIHS01_{digest}", name
