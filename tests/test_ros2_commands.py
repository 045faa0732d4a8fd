"""`teleop-server --source ros2:TOPIC` as a user runs it: the server and a client as real
processes, ROS 2 publishers (zenoh sessions in rmw_zenoh's format) in this one, on loopback."""

from __future__ import annotations

import json
import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ros2_wire import types
from ros2_wire.errors import ZenohSessionError
from ros2_wire.rmw_zenoh import NodeName, QosProfile, encode_attachment
from ros2_wire.session import RosNode, ZenohSettings, open_node
from run_files.trajectory import read_trajectory
from teleop_server.cli import main as server_main
from tests.conftest import ProcessGroup, free_port, read_until

COMMANDS = "/position_controller/commands"
START_TIMEOUT_S = 30.0
GAP_S = 0.05
"""Between two commands: 25 client ticks, so each is applied, none superseded."""
FLOAT64 = types.message_type(types.FLOAT64_MULTI_ARRAY)


def command(values: list[float]) -> bytes:
    return FLOAT64.encode({"layout": {"dim": [], "data_offset": 0}, "data": values})


def valid(i: int) -> list[float]:
    return [0.02 * i, 0.2, -0.3 - 0.01 * i, 0.05, 0.1, -0.02 * i]


def start_pair(
    processes: ProcessGroup, tmp: Path, zenoh: str, *extra: str, duration_s: float = 6.0
) -> tuple[subprocess.Popen[bytes], subprocess.Popen[bytes]]:
    port = free_port()
    server = processes.start(
        "teleop-server", "--source", f"ros2:{COMMANDS}", "--zenoh-listen", zenoh,
        "--port", str(port), *extra,
    )  # fmt: skip
    read_until(server, b"ros2 source", START_TIMEOUT_S)
    client = processes.start(
        "c5g-client", "--port", str(port), "--duration", str(duration_s), "--no-realtime",
        "--report", str(tmp / "client.json"), "--trajectory", str(tmp / "client.csv"),
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    read_until(server, b"connected", START_TIMEOUT_S)
    return server, client


def commander(zenoh: str, config: Path | None = None, domain: int = 0) -> RosNode:
    return open_node(
        ZenohSettings(connect=(zenoh,), config_file=config),
        NodeName(domain_id=domain, namespace="/", name="commander"),
    )


def finish(
    server: subprocess.Popen[bytes], client: subprocess.Popen[bytes], tmp: Path
) -> tuple[dict[str, Any], np.ndarray, str]:
    assert client.wait(timeout=60) == 0
    server.send_signal(2)
    _, err = server.communicate(timeout=30)
    assert server.returncode == 0, err.decode()
    report = json.loads((tmp / "client.json").read_text())
    rows = read_trajectory(tmp / "client.csv")
    targets = np.stack([rows[f"target_{j}"] for j in range(1, 7)], axis=1)
    return report, targets, err.decode()


def distinct(rows: np.ndarray) -> np.ndarray:
    keep = np.ones(len(rows), dtype=bool)
    keep[1:] = np.any(np.abs(np.diff(rows, axis=0)) > 1e-12, axis=1)
    return rows[keep]


@pytest.mark.slow
def test_each_six_value_command_is_one_j_packet_and_bad_ones_are_never_sent(
    processes: ProcessGroup, tmp_path: Path
) -> None:
    zenoh = f"tcp/127.0.0.1:{free_port()}"
    server, client = start_pair(processes, tmp_path, zenoh)
    node = commander(zenoh)
    other_domain = commander(zenoh, domain=1)
    try:
        publisher = node.publisher(COMMANDS, FLOAT64, QosProfile())
        wrong_type = node.publisher(COMMANDS, types.message_type(types.STRING), QosProfile())
        elsewhere = other_domain.publisher(COMMANDS, FLOAT64, QosProfile())
        time.sleep(0.5)
        bad = [
            [0.0] * 5, [0.0] * 7, [], [float("nan")] + [0.0] * 5, [0.0] * 5 + [float("inf")],
        ]  # fmt: skip
        for i in range(12):
            publisher.publish(command(valid(i)))
            time.sleep(GAP_S)
            if i < len(bad):
                publisher.publish(command(bad[i]))
                publisher.publish(command(bad[i]))  # a second of the kind: counted, not logged
            if i == 6:
                publisher.publish(b"\x00\x01\x00\x00\x07")  # no Float64MultiArray
                node.session.put(publisher.key, command(valid(99)))  # no rmw_zenoh attachment
                wrong_type.publish(types.message_type(types.STRING).encode({"data": "x"}))
                elsewhere.publish(command(valid(98)))  # domain 1
                attachment = encode_attachment(1, time.time_ns(), bytes(16))
                node.session.put(  # another topic of the same type
                    publisher.key.replace("position_controller", "other"),
                    command(valid(97)),
                    attachment=attachment,
                )
            time.sleep(GAP_S)
        time.sleep(0.5)
    finally:
        node.close()
        other_domain.close()
    report, targets, log = finish(server, client, tmp_path)
    assert report["packets"]["received"] == 12
    assert report["packets"]["applied"] == 12
    applied = distinct(targets)[1:]  # the first row: the home pose before any packet
    np.testing.assert_allclose(applied, [valid(i) for i in range(12)], rtol=0, atol=1e-9)
    assert log.count("5 values, not 6") == 1
    assert log.count("7 values, not 6") == 0  # the same kind: logged once for all lengths
    assert log.count("non-finite") == 1 and log.count("no Float64MultiArray") == 1
    assert "rejected: 7 non_finite" not in log
    assert "4 non_finite, 1 undecodable, 6 wrong_length" in log


def _acl_files(tmp: Path) -> dict[str, Path]:
    users = tmp / "users.txt"
    users.write_text("operator:op-secret\nobserver:obs-secret\n")
    server = tmp / "server.json5"
    server.write_text(
        json.dumps(
            {
                "transport": {"auth": {"usrpwd": {"dictionary_file": str(users)}}},
                "access_control": {
                    "enabled": True,
                    "default_permission": "allow",
                    "rules": [
                        {
                            "id": "no-puts",
                            "messages": ["put", "delete"],
                            "flows": ["ingress"],
                            "permission": "deny",
                            "key_exprs": ["**"],
                        }
                    ],
                    "subjects": [{"id": "observers", "usernames": ["observer"]}],
                    "policies": [{"rules": ["no-puts"], "subjects": ["observers"]}],
                },
            }
        )
    )
    files = {"server": server}
    for user, password in (("operator", "op-secret"), ("observer", "obs-secret"), ("x", "y")):
        path = tmp / f"{user}.json5"
        path.write_text(
            json.dumps({"transport": {"auth": {"usrpwd": {"user": user, "password": password}}}})
        )
        files[user] = path
    return files


@pytest.mark.slow
def test_a_peer_the_access_control_denies_cannot_command_the_robot(
    processes: ProcessGroup, tmp_path: Path
) -> None:
    files = _acl_files(tmp_path)
    zenoh = f"tcp/127.0.0.1:{free_port()}"
    server, client = start_pair(processes, tmp_path, zenoh, "--zenoh-config", str(files["server"]))
    with pytest.raises(ZenohSessionError):  # no account: no session at all
        commander(zenoh, files["x"])
    for user, first in (("observer", 0), ("operator", 20)):
        node = commander(zenoh, files[user])
        try:
            publisher = node.publisher(COMMANDS, FLOAT64, QosProfile())
            time.sleep(0.5)
            for i in range(first, first + 8):
                publisher.publish(command(valid(i)))
                time.sleep(2 * GAP_S)
            time.sleep(0.3)
        finally:
            node.close()
    report, targets, _ = finish(server, client, tmp_path)
    assert report["packets"]["received"] == 8  # the operator's, none of the observer's
    np.testing.assert_allclose(
        distinct(targets)[1:], [valid(i) for i in range(20, 28)], rtol=0, atol=1e-9
    )


def test_zenoh_flags_without_a_ros2_source_are_a_usage_error(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert server_main(["--zenoh-listen", "tcp/127.0.0.1:7447"]) == 2
    assert "need --source ros2:" in capsys.readouterr().err


def test_ros2_commands_with_ik_mode_are_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert server_main(["--source", f"ros2:{COMMANDS}", "--mode", "ik"]) == 2
    assert "--mode joints" in capsys.readouterr().err


def test_an_unreachable_zenoh_router_is_an_error_at_start(
    capsys: pytest.CaptureFixture[str],
) -> None:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    code = server_main(["--source", f"ros2:{COMMANDS}", "--zenoh-connect", endpoint, "--port", "0"])
    err = capsys.readouterr().err
    assert code == 2
    assert f"Unable to connect to any of [{endpoint}]" in err
    assert ".rs:" not in err and err.count("\n") == 1


@pytest.mark.slow
def test_a_joint_trajectory_on_zenoh_is_played_point_by_point(
    processes: ProcessGroup, tmp_path: Path
) -> None:
    """The same JointTrajectory command as through rclpy (`tests.test_ros2_rclpy`), on zenoh:
    three points, each a j packet at its time_from_start."""
    topic = "/joint_trajectory_controller/joint_trajectory"
    mtype = types.message_type(types.JOINT_TRAJECTORY)
    zenoh = f"tcp/127.0.0.1:{free_port()}"
    port = free_port()
    server = processes.start(
        "teleop-server", "--source", f"ros2:{topic}", "--zenoh-listen", zenoh,
        "--port", str(port),
    )  # fmt: skip
    read_until(server, b"ros2 source", START_TIMEOUT_S)
    client = processes.start(
        "c5g-client", "--port", str(port), "--duration", "4", "--no-realtime",
        "--report", str(tmp_path / "client.json"), "--trajectory", str(tmp_path / "client.csv"),
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    read_until(server, b"connected", START_TIMEOUT_S)
    points = [(valid(1), 0.4), (valid(2), 0.8), (valid(3), 1.2)]
    names = [f"joint_{j}" for j in range(1, 7)]
    trajectory = {
        "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
        "joint_names": names,
        "points": [
            {
                "positions": v, "velocities": [], "accelerations": [], "effort": [],
                "time_from_start": {"sec": int(t), "nanosec": round((t - int(t)) * 1e9)},
            }
            for v, t in points
        ],
    }  # fmt: skip
    node = commander(zenoh)
    try:
        publisher = node.publisher(topic, mtype, QosProfile())
        time.sleep(0.5)
        publisher.publish(mtype.encode(trajectory))
        time.sleep(1.6)
    finally:
        node.close()
    report, targets, log = finish(server, client, tmp_path)
    rows = read_trajectory(tmp_path / "client.csv")
    assert report["packets"]["received"] == 3
    np.testing.assert_allclose(distinct(targets)[1:], [v for v, _ in points], rtol=0, atol=1e-9)
    changed = np.nonzero(np.any(np.abs(np.diff(targets, axis=0)) > 1e-12, axis=1))[0] + 1
    times = rows["t_s"][changed]
    np.testing.assert_allclose(np.diff(times), [0.4, 0.4], rtol=0, atol=1.0 / 30.0)
    assert "1 messages received (1 trajectories, 0 replaced in progress)" in log
