"""`teleop-bridge`'s start and its bad input: one line each, a defined exit code; a state stream
that is not there or goes away is waited for and reconnected to, with a line each time."""

from __future__ import annotations

import contextlib
import dataclasses
import math
import socket
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from protocol.state import StateMessage, encode_state
from ros2_bridge.bridge import Bridge
from ros2_bridge.cli import main
from ros2_bridge.config import BridgeConfig
from ros2_wire.messages import skeleton_markers
from teleop_server.skeleton import SkeletonFrame
from teleop_server.sources.ros2.source import Ros2Source
from teleop_server.sources.spec import parse_source
from tests.conftest import ProcessGroup, free_port, read_until

HOME = (0.0, 0.0, -1.57, 0.0, 0.5, 0.0)


def state(tick: int) -> bytes:
    return encode_state(
        StateMessage(
            tick=tick, release_ns=time.monotonic_ns(), seq=tick, modality=1, holding=False,
            faulted=False, link_up=True, override_pct=100.0, deadline_misses=0,
            measured_rad=HOME, commanded_rad=HOME, velocity_rad_s=(0.0,) * 6, target_rad=HOME,
        )
    )  # fmt: skip


def serve_states(listener: socket.socket, count: int) -> None:
    """A state stream peer: one connection, `count` messages, then it goes away."""
    conn, _ = listener.accept()
    with conn, contextlib.suppress(BrokenPipeError, ConnectionResetError):  # the bridge stopped
        for tick in range(count):
            conn.sendall(state(tick))
            time.sleep(0.01)


def test_help_opens_with_a_sentence(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--help"]) == 0
    description = capsys.readouterr().out.split("\n\n")[1]
    assert description.startswith("Publish the emulated LPC's state stream as ROS 2 topics")


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        ([], "--client"),
        (["--client", "nowhere"], "HOST:PORT"),
        (["--client", "127.0.0.1:1", "--namespace", "robot1"], "namespace"),
        (["--client", "127.0.0.1:1", "--ros-domain-id", "300"], "--ros-domain-id"),
        (["--client", "127.0.0.1:1", "--foxglove-port", "70000"], "--foxglove-port"),
    ],
)
def test_a_bad_flag_is_a_usage_error(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_the_nao_is_bridged_with_its_arm_joints_and_its_urdf() -> None:
    from nao_client.kit import describe
    from protocol.state import decode_state
    from ros2_bridge.robots import robot_kit
    from ros2_bridge.topics import StateTopics
    from ros2_wire import types

    nao = describe()
    kit = robot_kit("nao")
    assert kit.joint_names == nao.joint_names and kit.urdf_path == nao.urdf_path
    topics = StateTopics(kit, client="127.0.0.1:1")
    try:
        sent = {spec.name: cdr for spec, cdr, _ in topics.state(decode_state(state(0)))}
    finally:
        topics.close()
    joint_states = types.decode(types.JOINT_STATE, sent["joint_states"])
    assert tuple(joint_states.name) == nao.joint_names
    frames = {t.child_frame_id for t in types.decode(types.TF_MESSAGE, sent["tf"]).transforms}
    assert len(frames) > 20  # every NAO link
    assert topics.robot_description() == types.message_type(types.STRING).encode(
        {"data": nao.urdf_path.read_text()}
    )


def test_the_nao_s_walk_and_its_missing_modality_are_bridged() -> None:
    """A version 2 message (`nao-client`'s): the floor pose is the base in /tf, and the modality
    NONE is said so in /diagnostics."""
    from protocol.state import FloorPose, StateModality, decode_state
    from ros2_bridge.robots import robot_kit
    from ros2_bridge.topics import StateTopics
    from ros2_wire import types

    walked = dataclasses.replace(
        decode_state(state(0)),
        modality=StateModality.NONE,
        floor=FloorPose(x_m=0.4, y_m=-0.2, yaw_rad=0.5, posture=1),
    )
    topics = StateTopics(robot_kit("nao"), client="127.0.0.1:1")
    try:
        sent = {spec.name: cdr for spec, cdr, _ in topics.state(walked)}
        diagnostics = types.decode(types.DIAGNOSTIC_ARRAY, topics.diagnostics(walked))
    finally:
        topics.close()
    footprint, root, *_ = types.decode(types.TF_MESSAGE, sent["tf"]).transforms
    assert (footprint.header.frame_id, footprint.child_frame_id) == ("world", "base_footprint")
    assert (footprint.transform.translation.x, footprint.transform.translation.y) == (0.4, -0.2)
    assert footprint.transform.rotation.z == pytest.approx(math.sin(0.25))
    assert root.child_frame_id == "base_link"
    assert root.transform.translation.z > 0.3  # standing: the posture commanded, reached
    values = {v.key: v.value for v in diagnostics.status[0].values}
    assert values["modality"] == "NONE"
    assert "heading" not in values  # no frame log: not known


@pytest.mark.parametrize(("mirror", "said"), [(False, "same heading"), (True, "mirror")])
def test_the_diagnostics_say_how_the_robot_follows(mirror: bool, said: str) -> None:
    """With a frame log, /diagnostics carries the heading the frames were retargeted with."""
    from protocol.state import decode_state
    from ros2_bridge.robots import robot_kit
    from ros2_bridge.topics import StateTopics, heading_name
    from ros2_wire import types

    topics = StateTopics(robot_kit("comau"), client="127.0.0.1:1")
    try:
        cdr = topics.diagnostics(decode_state(state(0)), heading_name(mirror))
    finally:
        topics.close()
    values = {v.key: v.value for v in types.decode(types.DIAGNOSTIC_ARRAY, cdr).status[0].values}
    assert values["heading"] == said
    assert heading_name(None) is None


def test_an_unreachable_zenoh_endpoint_is_an_error_at_start_exit_2(
    capsys: pytest.CaptureFixture[str],
) -> None:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    argv = ["--client", "127.0.0.1:1", "--zenoh-connect", endpoint, "--no-foxglove"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert f"Unable to connect to any of [{endpoint}]" in err
    assert err.count("\n") == 1 and ".rs:" not in err


def test_a_zenoh_listen_port_in_use_is_an_error_at_start(
    capsys: pytest.CaptureFixture[str],
) -> None:
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        argv = ["--client", "127.0.0.1:1", "--zenoh-listen", f"tcp/127.0.0.1:{port}"]
        assert main([*argv, "--no-foxglove"]) == 2
    err = capsys.readouterr().err
    assert "Address already in use" in err and err.count("\n") == 1


def test_a_foxglove_port_in_use_is_an_error_at_start(capsys: pytest.CaptureFixture[str]) -> None:
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        argv = ["--client", "127.0.0.1:1", "--zenoh-listen", "tcp/127.0.0.1:0"]
        assert main([*argv, "--foxglove-port", str(port)]) == 2
    err = capsys.readouterr().err
    assert f"cannot serve Foxglove on 127.0.0.1:{port}: in use" in err


def test_a_bad_zenoh_config_file_is_an_error_at_start(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "zenoh.json5"
    bad.write_text("{ mode: 12 ")
    argv = ["--client", "127.0.0.1:1", "--zenoh-config", str(bad), "--no-foxglove"]
    assert main(argv) == 2
    assert f"{bad}: bad zenoh configuration" in capsys.readouterr().err


def test_topics_and_tokens_are_in_the_namespace_and_domain() -> None:
    config = BridgeConfig(
        client="127.0.0.1:1", namespace="/robot1", ros_domain_id=5,
        zenoh_listen=("tcp/127.0.0.1:0",), foxglove=False,
    )  # fmt: skip
    bridge = Bridge(config, say=lambda _: None)
    try:
        keys = {p.topic: p.key for p in bridge.publishers.values()}
        assert set(keys) == {
            "/robot1/joint_states", "/robot1/c5g/target", "/robot1/tf",
            "/robot1/robot_description", "/robot1/diagnostics",
        }  # fmt: skip
        assert keys["/robot1/tf"].startswith("5/robot1/tf/tf2_msgs::msg::dds_::TFMessage_/")
        assert bridge.node.node_token.endswith("/NN/%/%robot1/teleop_bridge")
        assert bridge.node.node_token.startswith("@ros2_lv/5/")
    finally:
        bridge.close()


@pytest.mark.slow
def test_a_state_stream_not_there_is_waited_for_and_one_that_goes_away_reconnected(
    processes: ProcessGroup,
) -> None:
    with socket.socket() as listener:
        listener.bind(("127.0.0.1", 0))
        port = listener.getsockname()[1]
        bridge = processes.start(
            "teleop-bridge", "--client", f"127.0.0.1:{port}", "--no-foxglove",
            "--zenoh-listen", f"tcp/127.0.0.1:{free_port()}",
        )  # fmt: skip
        read_until(bridge, b"not there (Connection refused); waiting for the client", 30.0)
        listener.listen()
        peer = threading.Thread(target=serve_states, args=(listener, 20), daemon=True)
        peer.start()
        read_until(bridge, b"connected", 10.0)
        read_until(bridge, b"lost (the peer closed the stream); reconnecting", 10.0)
        peer = threading.Thread(target=serve_states, args=(listener, 20), daemon=True)
        peer.start()
        read_until(bridge, b"connected again", 10.0)
        peer.join(timeout=10.0)
    bridge.send_signal(2)
    _, err = bridge.communicate(timeout=20)
    assert bridge.returncode == 0
    assert b"stopped by SIGINT" in err


def test_a_skeleton_as_the_bridge_publishes_it_is_the_same_frame_to_the_server() -> None:
    frame = {
        "head": (0.01, -0.6, 2.4), "neck": (0.0, -0.35, 2.5), "left_shoulder": (0.18, -0.33, 2.5),
        "right_shoulder": (-0.18, -0.33, 2.5), "left_hand": (0.3, 0.1, 2.1),
        "left_wrist": (0.28, 0.05, 2.15), "left_fingertip": (0.33, 0.15, 2.05),
    }  # fmt: skip
    from ros2_wire import types

    cdr = types.message_type(types.MARKER_ARRAY).encode(skeleton_markers(0, frame, "left"))
    source = Ros2Source(parse_source("ros2:/operator/skeleton"), domain_id=0)
    item = source._skeleton(cdr)
    assert isinstance(item, SkeletonFrame)
    assert set(item.joints) == set(frame)
    for name, point in frame.items():
        np.testing.assert_allclose(item.joints[name], point, rtol=0, atol=1e-12)
    assert source._skeleton(b"\x00\x01\x00\x00\x00\x00\x00\x00") is None  # no markers
    assert source.rejected["no_points"] == 1


def test_every_listening_endpoint_defaults_to_loopback() -> None:
    import json

    from ros2_wire.session import ZenohSettings

    assert BridgeConfig(client="127.0.0.1:1").foxglove_host == "127.0.0.1"
    for settings in (ZenohSettings(), ZenohSettings(connect=("tcp/192.0.2.1:7447",))):
        config = settings.zenoh_config()
        assert json.loads(config.get_json("listen/endpoints")) == ["tcp/localhost:0"]
        assert json.loads(config.get_json("scouting/multicast/enabled")) is False
    listening = ZenohSettings(listen=("tcp/127.0.0.1:7447",)).zenoh_config()
    assert json.loads(listening.get_json("connect/endpoints")) == []
