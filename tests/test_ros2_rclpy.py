"""ROS 2 on the default middleware: `teleop-bridge --ros rclpy` and `teleop-server --source
ros2:TOPIC --ros rclpy` with real rclpy nodes (the ``ros2`` extra's Kilted wheels, Fast DDS) in
processes of their own (`tests.rclpy_peer`), on loopback: every topic seen by an ordinary rclpy
subscriber, the zenoh and rclpy paths publishing the same messages, commands and trajectories
from an rclpy publisher, another domain's node unable to command; the errors, one line each.

Each test runs in a ROS domain of its own (`domain`), so that runs side by side never see each
other; every process is ended at teardown (`tests.conftest.ProcessGroup`)."""

from __future__ import annotations

import itertools
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ros2_bridge.cli import main as bridge_main
from run_files.trajectory import read_trajectory
from teleop_server.cli import main as server_main
from tests.conftest import ProcessGroup, free_port, read_until

RUN_S = 6.0
STATE_RATE_HZ = 100.0
PERIOD_S = 0.002
SERVER_PERIOD_S = 1.0 / 30.0
"""teleop-server's period at its default --rate (30 Hz)."""
START_TIMEOUT_S = 30.0
CLIENT_START_S = 0.5
JOINTS = [f"joint_{j}" for j in range(1, 7)]
URDF = Path(__file__).resolve().parent.parent / "comau_description" / "robots" / "smart5_six.urdf"
COMMANDS = "/position_controller/commands"
TRAJECTORY = "/joint_trajectory_controller/joint_trajectory"
_DOMAINS = itertools.count(10 + 2 * (os.getpid() % 100), 2)
"""Even domains from 10 to 208 by the process id, two per test: at most 216 for a few tests,
within ROS 2's 232."""


def domain() -> int:
    """A ROS domain for one test: apart from this run's others and, by the process id, from
    another run's (a second domain, +1, is free for a node that must not be heard)."""
    return next(_DOMAINS)


def _records(path: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def _stamp_ns(message: dict[str, Any]) -> int:
    stamp = message["header"]["stamp"]
    return int(stamp["sec"]) * 1_000_000_000 + int(stamp["nanosec"])


def _without_constants(value: Any) -> Any:
    """rosbags' decoded message without the type's constants (``OK``, ``WARN``: upper case by
    ROS's rule), which it keeps beside the fields and rclpy does not."""
    if isinstance(value, dict):
        return {k: _without_constants(v) for k, v in value.items() if not k.isupper()}
    if isinstance(value, list):
        return [_without_constants(v) for v in value]
    return value


def peer(processes: ProcessGroup, *args: str) -> subprocess.Popen[bytes]:
    process = subprocess.Popen(
        [sys.executable, "-m", "tests.rclpy_peer", *args],
        stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
        start_new_session=True,
    )  # fmt: skip
    processes.processes.append(process)
    return process


@pytest.mark.slow
def test_an_rclpy_subscriber_sees_every_topic_as_the_client_s_csv_and_as_zenoh_does(
    processes: ProcessGroup, tmp_path: Path
) -> None:
    """--ros both: one run, an ordinary rclpy subscriber (the messages deserialized by Fast DDS's
    type support) and a zenoh one (rosbags' decoder); the rclpy subscriber starts after
    /robot_description was published, and still gets it (transient local)."""
    ros_domain = domain()
    server_port, state_port, zenoh_port = (free_port() for _ in range(3))
    zenoh = f"tcp/127.0.0.1:{zenoh_port}"
    frame_log = tmp_path / "frames.jsonl"
    frame_log.touch()
    bridge = processes.start(
        "teleop-bridge", "--client", f"127.0.0.1:{state_port}", "--ros", "both",
        "--ros-domain-id", str(ros_domain), "--zenoh-listen", zenoh, "--no-foxglove",
        "--diagnostics-rate", "5", "--server", f"127.0.0.1:{server_port}",
        "--frames", str(frame_log),
    )  # fmt: skip
    start = read_until(bridge, b"waiting for the client", START_TIMEOUT_S)
    assert b"not through rclpy: /tf (tf2_msgs/msg/TFMessage" in start  # said at start
    rclpy_out, zenoh_out = tmp_path / "rclpy.jsonl", tmp_path / "zenoh.jsonl"
    listener = peer(
        processes, "listen", "--domain", str(ros_domain), "--seconds", str(RUN_S + 3.0),
        "--out", str(rclpy_out), "--wait-for", "/joint_states", "/robot_description",
    )  # fmt: skip
    read_until(listener, b"listening", START_TIMEOUT_S)
    zenoh_listener = subprocess.Popen(
        [sys.executable, "-m", "tests.ros2_listener", "--connect", zenoh,
         "--domain", str(ros_domain), "--seconds", str(RUN_S + 3.0), "--out", str(zenoh_out)],
        stderr=subprocess.PIPE, start_new_session=True,
    )  # fmt: skip
    processes.processes.append(zenoh_listener)
    read_until(zenoh_listener, b"listening", START_TIMEOUT_S)
    processes.start(
        "teleop-server", "--source", "synthetic", "--port", str(server_port),
        "--wait-clients", "2", "--log-level", "WARNING", "--frame-log", str(frame_log),
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    report, csv = tmp_path / "client.json", tmp_path / "client.csv"
    client = processes.start(
        "c5g-client", "--port", str(server_port), "--duration", str(RUN_S), "--no-realtime",
        "--state-port", str(state_port), "--state-rate-hz", str(STATE_RATE_HZ),
        "--report", str(report), "--trajectory", str(csv),
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    read_until(bridge, b"connected", START_TIMEOUT_S)
    offset_ns = time.time_ns() - time.monotonic_ns()
    assert client.wait(timeout=60) == 0
    assert listener.wait(timeout=60) == 0
    assert zenoh_listener.wait(timeout=60) == 0

    rows = read_trajectory(csv)
    t0_ns = int(json.loads(report.read_text())["t0_ns"])
    t_s = rows["t_s"]
    meas = np.stack([rows[f"meas_{j}"] for j in range(1, 7)], axis=1)
    target = np.stack([rows[f"target_{j}"] for j in range(1, 7)], axis=1)

    def row_of(stamp_ns: int) -> int:
        t = (stamp_ns - offset_ns - t0_ns) / 1e9
        k = int(np.argmin(np.abs(t_s - t)))
        assert abs(t_s[k] - t) < 0.1 * PERIOD_S, f"no tick at {t:.6f} s (nearest {t_s[k]})"
        return k

    by_topic: dict[str, list[dict[str, Any]]] = {}
    for record in _records(rclpy_out):
        by_topic.setdefault(record["topic"], []).append(record["message"])
    assert set(by_topic) == {
        "/joint_states", "/c5g/target", "/robot_description", "/diagnostics",
        "/teleop/packet", "/operator/skeleton",
    }  # fmt: skip

    # /joint_states: one per state message, at the stream's rate, every field as the CSV
    joint_states = by_topic["/joint_states"]
    assert len(joint_states) >= 0.8 * STATE_RATE_HZ * (RUN_S - 1.0)
    ticks = [row_of(_stamp_ns(m)) for m in joint_states]
    assert ticks == sorted(set(ticks))
    steps = np.diff(t_s[ticks])  # the client's tick times, not this machine's wall clock
    assert np.median(steps) == pytest.approx(1.0 / STATE_RATE_HZ, abs=PERIOD_S / 2)
    for message, k in zip(joint_states, ticks, strict=True):
        assert message["header"]["frame_id"] == ""
        assert message["name"] == JOINTS
        np.testing.assert_allclose(message["position"], meas[k], rtol=0, atol=1e-9)
        assert len(message["velocity"]) == 6 and message["effort"] == []
    assert np.ptp(meas[ticks], axis=0).max() > 0.05  # the robot moved while bridged
    velocities = np.array([m["velocity"] for m in joint_states])
    assert np.all(np.isfinite(velocities)) and np.abs(velocities).max() > 0.0
    for message in by_topic["/c5g/target"]:
        np.testing.assert_allclose(
            message["position"], target[row_of(_stamp_ns(message))], rtol=0, atol=1e-9
        )

    # /robot_description: latched, seen by this late subscriber, exactly once
    assert [m["data"] for m in by_topic["/robot_description"]] == [URDF.read_text()]

    diagnostics = by_topic["/diagnostics"][-1]["status"][0]
    assert diagnostics["name"].startswith("lpc")
    assert {kv["key"] for kv in diagnostics["values"]} >= {"modality", "link", "faulted"}
    packets = by_topic["/teleop/packet"]
    assert len(packets) >= 0.8 * 30.0 * (RUN_S - 2.0)
    assert {p["layout"]["dim"][0]["label"] for p in packets} == {"j"}
    assert {len(p["data"]) for p in packets} == {6}
    assert by_topic["/operator/skeleton"][-1]["markers"]

    # zenoh and rclpy: the same messages, decoded by two independent decoders
    zenoh_topics: dict[str, list[dict[str, Any]]] = {}
    for record in _records(zenoh_out):
        if record["kind"] == "sample" and not record.get("history"):
            topic = "/" + "/".join(record["key"].split("/")[1:-2])
            zenoh_topics.setdefault(topic, []).append(_without_constants(record["message"]))
    for topic in ("/joint_states", "/c5g/target", "/diagnostics"):
        on_rclpy = {_stamp_ns(m): m for m in by_topic[topic]}
        on_zenoh = {_stamp_ns(m): m for m in zenoh_topics[topic]}
        both = on_rclpy.keys() & on_zenoh.keys()
        assert len(both) >= 0.9 * min(len(on_rclpy), len(on_zenoh)), topic
        for stamp in both:
            assert on_rclpy[stamp] == on_zenoh[stamp], topic
    for topic in ("/teleop/packet", "/operator/skeleton"):
        on_rclpy_set = {json.dumps(m, sort_keys=True) for m in by_topic[topic]}
        on_zenoh_set = {json.dumps(m, sort_keys=True) for m in zenoh_topics[topic]}
        assert len(on_rclpy_set & on_zenoh_set) >= 0.9 * min(len(on_rclpy_set), len(on_zenoh_set))


def _server(
    processes: ProcessGroup, topic: str, ros_domain: int
) -> tuple[subprocess.Popen[bytes], int]:
    port = free_port()
    server = processes.start(
        "teleop-server", "--source", f"ros2:{topic}", "--ros", "rclpy",
        "--ros-domain-id", str(ros_domain), "--port", str(port),
    )  # fmt: skip
    started = read_until(server, b"discovery range localhost", START_TIMEOUT_S)
    assert b"through rclpy (rmw_fastrtps_cpp, domain" in started
    return server, port


def _client(
    processes: ProcessGroup,
    tmp: Path,
    server: subprocess.Popen[bytes],
    port: int,
    duration_s: float,
) -> subprocess.Popen[bytes]:
    client = processes.start(
        "c5g-client", "--port", str(port), "--duration", str(duration_s), "--no-realtime",
        "--report", str(tmp / "client.json"), "--trajectory", str(tmp / "client.csv"),
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    read_until(server, b"connected", START_TIMEOUT_S)
    # Connected is not yet ticking: a packet before the client's first tick is its starting
    # target, not a change the CSV shows.
    time.sleep(CLIENT_START_S)
    return client


def _go(publisher: subprocess.Popen[bytes]) -> bytes:
    """Let a publisher that said ``matched`` (or not) publish; what it said until it has."""
    assert publisher.stdin is not None
    publisher.stdin.write(b"go\n")
    publisher.stdin.flush()
    return read_until(publisher, b"published", START_TIMEOUT_S)


def _finish(
    server: subprocess.Popen[bytes], client: subprocess.Popen[bytes], tmp: Path
) -> tuple[dict[str, Any], dict[str, Any], str]:
    assert client.wait(timeout=60) == 0
    server.send_signal(2)
    _, err = server.communicate(timeout=30)
    assert server.returncode == 0, err.decode()
    return (
        json.loads((tmp / "client.json").read_text()),
        read_trajectory(tmp / "client.csv"),
        (err.decode()),
    )


def _changes(rows: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """The client's tick times where its target changed, and the targets from then."""
    targets = np.stack([rows[f"target_{j}"] for j in range(1, 7)], axis=1)
    changed = np.nonzero(np.any(np.abs(np.diff(targets, axis=0)) > 1e-12, axis=1))[0] + 1
    return rows["t_s"][changed], targets[changed]


def _publish(
    processes: ProcessGroup, tmp: Path, name: str, ros_domain: int, topic: str, type_name: str,
    messages: list[dict[str, Any]], *, match_timeout_s: float = 20.0,
) -> subprocess.Popen[bytes]:  # fmt: skip
    path = tmp / f"{name}.json"
    path.write_text(json.dumps(messages))
    return peer(
        processes, "publish", "--domain", str(ros_domain), "--topic", topic, "--type", type_name,
        "--messages", str(path), "--name", name, "--match-timeout-s", str(match_timeout_s),
        "--wait-line",
    )  # fmt: skip


def valid(i: int) -> list[float]:
    return [0.02 * i, 0.2, -0.3 - 0.01 * i, 0.05, 0.1, -0.02 * i]


@pytest.mark.slow
def test_an_rclpy_publisher_commands_the_robot_and_another_domain_cannot(
    processes: ProcessGroup, tmp_path: Path
) -> None:
    ros_domain = domain()
    server, port = _server(processes, COMMANDS, ros_domain)
    commands = [{"message": {"data": valid(i)}, "after_s": 0.1} for i in range(10)]
    intruder = _publish(
        processes, tmp_path, "intruder", ros_domain + 1, COMMANDS,
        "std_msgs/msg/Float64MultiArray",
        [{"message": {"data": [0.5] * 6}, "after_s": 0.05} for _ in range(10)],
        match_timeout_s=3.0,
    )  # fmt: skip
    operator = _publish(
        processes, tmp_path, "operator", ros_domain, COMMANDS,
        "std_msgs/msg/Float64MultiArray", commands,
    )  # fmt: skip
    assert b"matched" in read_until(operator, b"matched", START_TIMEOUT_S)
    assert b"no subscriber" in read_until(intruder, b"no subscriber", START_TIMEOUT_S)
    client = _client(processes, tmp_path, server, port, duration_s=4.0)
    _go(intruder)
    _go(operator)
    report, rows, log = _finish(server, client, tmp_path)
    assert report["packets"]["received"] == 10  # the operator's, none of the other domain's
    _, applied = _changes(rows)
    # Each target the client took is a command, in order, the last one last; a command that
    # reached it in the same tick as the next was superseded by it (the LPC's rule), as
    # happens when this machine is loaded.
    sent = [valid(i) for i in range(10)]
    taken = [next(i for i, v in enumerate(sent) if np.allclose(v, row, rtol=0, atol=1e-9))
             for row in applied]  # fmt: skip
    assert taken == sorted(set(taken)) and taken[-1] == 9
    assert report["packets"]["applied"] + report["packets"]["superseded"] == 10
    assert "10 messages received, rejected: none" in log


def _point(values: list[float], t_s: float) -> dict[str, Any]:
    sec = int(t_s)
    return {
        "positions": values,
        "time_from_start": {"sec": sec, "nanosec": round((t_s - sec) * 1e9)},
    }


@pytest.mark.slow
def test_a_joint_trajectory_s_points_reach_the_client_at_their_times(
    processes: ProcessGroup, tmp_path: Path
) -> None:
    """Three points, each a j packet at its time_from_start (the client's targets change at
    their times apart, within one server period); a trajectory of unknown joints is rejected
    with one line; a new trajectory replaces the one in progress (its last point never sent)."""
    ros_domain = domain()
    server, port = _server(processes, TRAJECTORY, ros_domain)
    shuffled = [JOINTS[5], *JOINTS[:5]]  # the names in another order than the robot's

    def trajectory(points: list[tuple[list[float], float]]) -> dict[str, Any]:
        return {
            "joint_names": shuffled,
            "points": [_point([v[5], *v[:5]], t) for v, t in points],
        }

    first = [(valid(1), 0.4), (valid(2), 0.8), (valid(3), 1.2)]
    replaced = [(valid(4), 0.3), (valid(5), 0.6), (valid(6), 3.0)]
    replacing = [(valid(7), 0.2), (valid(8), 0.4)]
    unknown = {"joint_names": [*JOINTS[:5], "elbow"], "points": [_point([0.4] * 6, 0.1)]}
    publisher = _publish(
        processes, tmp_path, "planner", ros_domain, TRAJECTORY,
        "trajectory_msgs/msg/JointTrajectory",
        [
            {"message": trajectory(first), "after_s": 0.2},
            {"message": unknown, "after_s": 1.6},
            {"message": trajectory(replaced), "after_s": 0.2},
            {"message": trajectory(replacing), "after_s": 1.0},
        ],
    )  # fmt: skip
    read_until(publisher, b"matched", START_TIMEOUT_S)
    client = _client(processes, tmp_path, server, port, duration_s=6.0)
    _go(publisher)
    report, rows, log = _finish(server, client, tmp_path)
    times, applied = _changes(rows)
    expected = [first[0], first[1], first[2], replaced[0], replaced[1], *replacing]
    np.testing.assert_allclose(applied, [v for v, _ in expected], rtol=0, atol=1e-9)
    assert report["packets"]["received"] == 7
    for a, b in ((0, 1), (1, 2), (3, 4), (5, 6)):  # points of one trajectory: their times apart
        assert times[b] - times[a] == pytest.approx(
            expected[b][1] - expected[a][1], abs=SERVER_PERIOD_S
        )
    assert log.count("unknown joints ['elbow'], missing joints ['joint_6']") == 1
    assert "4 messages received (3 trajectories, 1 replaced in progress)" in log
    assert "rejected: 1 joint_names" in log


# --- the errors: one line each ---------------------------------------------------------------


def _one_line_error(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err, err
    return err


def test_rclpy_not_importable_is_one_line_naming_the_extra(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setitem(sys.modules, "rclpy", None)  # `import rclpy` raises ImportError
    monkeypatch.delenv("RMW_IMPLEMENTATION", raising=False)
    args = ["--client", "127.0.0.1:1", "--ros", "rclpy", "--no-foxglove"]
    assert bridge_main(args) == 2
    err = _one_line_error(capsys)
    assert "rclpy is not importable" in err and "comau-teleop[ros2]" in err
    assert server_main(["--source", f"ros2:{COMMANDS}", "--ros", "rclpy", "--port", "0"]) == 2
    err = _one_line_error(capsys)
    assert "rclpy is not importable" in err and "comau-teleop[ros2]" in err


def test_an_unknown_rmw_implementation_is_one_line_naming_the_installed_ones(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setenv("RMW_IMPLEMENTATION", "rmw_no_such_dds")
    assert bridge_main(["--client", "127.0.0.1:1", "--ros", "rclpy", "--no-foxglove"]) == 2
    err = _one_line_error(capsys)
    assert "RMW_IMPLEMENTATION=rmw_no_such_dds" in err and "rmw_fastrtps_cpp" in err
    assert server_main(["--source", f"ros2:{COMMANDS}", "--ros", "rclpy", "--port", "0"]) == 2
    assert "RMW_IMPLEMENTATION=rmw_no_such_dds" in _one_line_error(capsys)


def test_a_domain_out_of_range_is_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    args = ["--client", "127.0.0.1:1", "--ros", "rclpy", "--no-foxglove", "--ros-domain-id", "233"]
    assert bridge_main(args) == 2
    assert "--ros-domain-id: must be an integer from 0 to 232, got 233" in _one_line_error(capsys)
    args = ["--source", f"ros2:{COMMANDS}", "--ros", "rclpy", "--ros-domain-id", "233"]
    assert server_main(args) == 2
    assert "--ros-domain-id: must be an integer from 0 to 232, got 233" in _one_line_error(capsys)


def test_a_ros_domain_id_out_of_range_in_the_environment_is_one_line(
    processes: ProcessGroup,
) -> None:
    """As a user meets it: ROS_DOMAIN_ID read when the command line starts."""
    env = {**os.environ, "ROS_DOMAIN_ID": "233"}
    for command in (
        ("teleop-bridge", "--client", "127.0.0.1:1", "--ros", "rclpy", "--no-foxglove"),
        ("teleop-server", "--source", f"ros2:{COMMANDS}", "--ros", "rclpy"),
    ):
        process = processes.start(*command, env=env)
        _, err = process.communicate(timeout=60)
        assert process.returncode == 2
        assert err.decode().strip().count("\n") == 0, err
        assert b"must be an integer from 0 to 232, got 233" in err


def test_zenoh_flags_with_ros_rclpy_are_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert bridge_main(["--client", "127.0.0.1:1", "--ros", "rclpy", "--zenoh-listen", "x"]) == 2
    assert "need --ros zenoh or --ros both" in _one_line_error(capsys)
    args = ["--source", f"ros2:{COMMANDS}", "--ros", "rclpy", "--zenoh-listen", "tcp/x:1"]
    assert server_main(args) == 2
    assert "need --ros zenoh" in _one_line_error(capsys)


def test_with_sros2_enforced_no_node_starts_unsecured(
    processes: ProcessGroup, tmp_path: Path
) -> None:
    """SROS2 passes through to rcl: with ``ROS_SECURITY_ENABLE=true`` and ``Enforce``, a
    middleware that cannot secure the node refuses to create it, and the command exits 2 with
    the reason rather than run in the open. The ``ros2`` extra's Fast DDS is built without the
    security plugins (so any keystore is refused: docs/ros2.md); one that has them refuses this
    keystore's enclave, which holds no certificates."""
    (tmp_path / "keystore" / "enclaves" / "teleop").mkdir(parents=True)
    env = {
        **os.environ,
        "ROS_SECURITY_ENABLE": "true",
        "ROS_SECURITY_STRATEGY": "Enforce",
        "ROS_SECURITY_KEYSTORE": str(tmp_path / "keystore"),
        "ROS_SECURITY_ENCLAVE_OVERRIDE": "/teleop",
    }
    ros_domain = domain()
    for command in (
        ("teleop-bridge", "--client", "127.0.0.1:1", "--ros", "rclpy", "--no-foxglove",
         "--ros-domain-id", str(ros_domain)),
        ("teleop-server", "--source", f"ros2:{COMMANDS}", "--ros", "rclpy", "--port", "0",
         "--ros-domain-id", str(ros_domain)),
    ):  # fmt: skip
        process = processes.start(*command, env=env)
        _, err = process.communicate(timeout=60)
        assert process.returncode == 2, err
        error = [line for line in err.decode().splitlines() if ": error: " in line]
        assert len(error) == 1, err
        assert "cannot create the ROS 2 node" in error[0]
        assert "ROS_SECURITY_ENABLE=true" in error[0] and "Traceback" not in err.decode()
