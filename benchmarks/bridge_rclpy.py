"""The rclpy side of ``bench_bridge.py``: an ordinary rclpy subscriber of the bridge's topics (a
process of its own, ``tests.rclpy_peer``) and the JointTrajectory command path's timing.

- `start_listener` / `listener_latencies`: the state messages' latency to the rclpy subscriber,
  arrival (the wall clock, taken first thing in its callback, after the middleware has
  deserialized the message) minus the message's stamp (its send time on this machine's clock).
- `trajectory_latency`: ``teleop-server --source ros2:/joint_trajectory_controller/
  joint_trajectory``, through rclpy (``--ros rclpy``, a rclpy publisher of its own process,
  ``tests.rclpy_peer``, sending trajectories whose header stamps it prints) or on zenoh
  (``--zenoh-listen``, a zenoh publisher in rmw_zenoh's format here), and a TCP client here
  reading the server's packets: for each point, the packet's arrival here minus the point's due
  time (stamp + time_from_start), an upper bound of "due -> sent" (it adds the loopback TCP
  delivery).
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

REPO_ROOT = Path(__file__).resolve().parent.parent
TRAJECTORY_TOPIC = "/joint_trajectory_controller/joint_trajectory"
POINT_GAP_S = 0.05
"""Between two points of one trajectory."""
STAMP_AHEAD_S = 0.3
"""A trajectory's stamp: this long after it is published (it starts then)."""
JOINTS = [f"joint_{j}" for j in range(1, 7)]
START_TIMEOUT_S = 30.0
ZENOH_SETTLE_S = 1.0
"""A zenoh publisher declared, before its first message: the server's subscriber matched."""


def domain(offset: int) -> int:
    """A ROS domain of this run's own (by the process id), apart from the tests' even ones."""
    return 11 + 2 * ((os.getpid() + offset) % 100)


def _peer(*args: str, stdout: Any = subprocess.DEVNULL) -> subprocess.Popen[bytes]:
    return subprocess.Popen(
        [sys.executable, "-m", "tests.rclpy_peer", *args],
        cwd=REPO_ROOT, stdin=subprocess.PIPE, stdout=stdout, stderr=subprocess.PIPE,
        start_new_session=True,
    )  # fmt: skip


def wait_line(process: subprocess.Popen[bytes], text: bytes) -> None:
    assert process.stderr is not None
    deadline = time.monotonic() + START_TIMEOUT_S
    while time.monotonic() < deadline:
        line = process.stderr.readline()
        if text in line:
            return
        if not line:
            break
    raise RuntimeError(f"{process.args!r} did not say {text!r}")


def stop(process: subprocess.Popen[bytes]) -> None:
    if process.poll() is None:
        process.send_signal(2)
    try:
        process.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        process.kill()
        process.communicate(timeout=5)


def start_listener(ros_domain: int, seconds: float, out: Path) -> subprocess.Popen[bytes]:
    """The rclpy subscriber, returned once it has matched the bridge's /joint_states."""
    listener = _peer(
        "listen", "--domain", str(ros_domain), "--seconds", str(seconds), "--out", str(out),
        "--wait-for", "/joint_states",
    )  # fmt: skip
    wait_line(listener, b"listening")
    return listener


def listener_latencies(out: Path, from_ns: int, to_ns: int) -> list[int]:
    """Arrival minus stamp of each /joint_states the subscriber got within [from_ns, to_ns)."""
    latencies = []
    for line in out.read_text().splitlines():
        record = json.loads(line)
        if record["topic"] != "/joint_states" or not from_ns <= record["t_recv_ns"] < to_ns:
            continue
        stamp = record["message"]["header"]["stamp"]
        latencies.append(record["t_recv_ns"] - (stamp["sec"] * 1_000_000_000 + stamp["nanosec"]))
    return latencies


def _read_packets(sock: socket.socket, arrivals: list[int]) -> None:
    from protocol.packet import PACKET_SIZE

    buffer = b""
    while True:
        try:
            data = sock.recv(65536)
        except OSError:
            return
        if not data:
            return
        now = time.time_ns()
        buffer += data
        while len(buffer) >= PACKET_SIZE:
            buffer = buffer[PACKET_SIZE:]
            arrivals.append(now)


def _trajectories(trajectories: int, points: int) -> list[dict[str, Any]]:
    """`trajectories` JointTrajectory messages of `points` points, as ``tests.rclpy_peer
    publish`` takes them (``after_s``: each one published after the previous has ended)."""
    span_s = STAMP_AHEAD_S + points * POINT_GAP_S
    return [
        {
            "message": {
                "joint_names": JOINTS,
                "points": [
                    {
                        "positions": [0.01 * (i % 7), 0.02 * k, -0.3, 0.0, 0.1, 0.0],
                        "time_from_start": {
                            "sec": 0, "nanosec": round((k + 1) * POINT_GAP_S * 1e9),
                        },
                    }
                    for k in range(points)
                ],
            },
            "after_s": span_s + 0.2 if i else 0.0,  # never replacing the one in progress
            "stamp_after_s": STAMP_AHEAD_S,
        }
        for i in range(trajectories)
    ]  # fmt: skip


def _publish_rclpy(ros_domain: int, items: list[dict[str, Any]], span_s: float) -> list[int]:
    """Publish `items` from a rclpy node of its own process; the header stamps it set."""
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as file:
        json.dump(items, file)
    publisher = _peer(
        "publish", "--domain", str(ros_domain), "--topic", TRAJECTORY_TOPIC,
        "--type", "trajectory_msgs/msg/JointTrajectory", "--messages", file.name,
        "--name", "bench_planner", "--linger-s", str(span_s + 0.5),
        stdout=subprocess.PIPE,
    )  # fmt: skip
    try:
        out, _ = publisher.communicate(timeout=START_TIMEOUT_S + len(items) * (span_s + 1.0))
    finally:
        os.unlink(file.name)
        if publisher.poll() is None:
            publisher.kill()
            publisher.communicate(timeout=5)
    return [json.loads(line)["stamp_ns"] for line in out.decode().splitlines() if line]


def _publish_zenoh(endpoint: str, items: list[dict[str, Any]], span_s: float) -> list[int]:
    """Publish `items` from a zenoh node here, in rmw_zenoh's format; the header stamps set."""
    from ros2_wire import types
    from ros2_wire.rmw_zenoh import NodeName, QosProfile
    from ros2_wire.session import ZenohSettings, open_node

    mtype = types.message_type(types.JOINT_TRAJECTORY)
    node = open_node(
        ZenohSettings(connect=(endpoint,)),
        NodeName(domain_id=0, namespace="/", name="bench_planner"),
    )
    stamps = []
    try:
        publisher = node.publisher(TRAJECTORY_TOPIC, mtype, QosProfile())
        time.sleep(ZENOH_SETTLE_S)
        for item in items:
            time.sleep(float(item["after_s"]))
            stamp_ns = time.time_ns() + round(float(item["stamp_after_s"]) * 1e9)
            sec, nanosec = divmod(stamp_ns, 10**9)
            points = [
                {**p, "velocities": [], "accelerations": [], "effort": []}
                for p in item["message"]["points"]
            ]
            fields = {
                "header": {"stamp": {"sec": sec, "nanosec": nanosec}, "frame_id": ""},
                "joint_names": item["message"]["joint_names"],
                "points": points,
            }
            publisher.publish(mtype.encode(fields))
            stamps.append(stamp_ns)
        time.sleep(span_s + 0.5)
    finally:
        node.close()
    return stamps


def trajectory_latency(
    trajectories: int, points: int, transport: str
) -> tuple[list[int], int, float]:
    """Arrival minus due (ns) of every point of `trajectories` trajectories of `points` points,
    sent through `transport` (``rclpy`` or ``zenoh``); the packets expected; the server's
    period (s)."""
    from measurement.processes import free_port, wait_for_listener
    from teleop_server.config import DEFAULT_RATE_HZ

    port = free_port()
    ros_domain = domain(1)
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    ros = (
        ["--ros", "rclpy", "--ros-domain-id", str(ros_domain)]
        if transport == "rclpy"
        else ["--zenoh-listen", endpoint]
    )
    server = subprocess.Popen(
        [sys.executable, "-m", "teleop_server", "--source", f"ros2:{TRAJECTORY_TOPIC}", *ros,
         "--port", str(port), "--log-level", "WARNING"],
        cwd=REPO_ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        start_new_session=True,
    )  # fmt: skip
    arrivals: list[int] = []
    stamps: list[int] = []
    try:
        if not wait_for_listener(port, server, START_TIMEOUT_S):
            raise RuntimeError("teleop-server did not listen")
        sock = socket.create_connection(("127.0.0.1", port))
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        reader = threading.Thread(target=_read_packets, args=(sock, arrivals), daemon=True)
        reader.start()
        items = _trajectories(trajectories, points)
        span_s = STAMP_AHEAD_S + points * POINT_GAP_S
        if transport == "rclpy":
            stamps = _publish_rclpy(ros_domain, items, span_s)
        else:
            stamps = _publish_zenoh(endpoint, items, span_s)
        with contextlib.suppress(OSError):  # the reader's recv returns
            sock.shutdown(socket.SHUT_RDWR)
        sock.close()
        reader.join(timeout=5)
    finally:
        stop(server)
    dues = [s + round((k + 1) * POINT_GAP_S * 1e9) for s in stamps for k in range(points)]
    latencies = [a - d for a, d in zip(arrivals, dues, strict=False)]
    return latencies, len(dues), 1.0 / DEFAULT_RATE_HZ


def percentiles_ms(latencies_ns: list[int]) -> tuple[float, float, float]:
    ms = np.array(latencies_ns) / 1e6
    return float(np.percentile(ms, 50)), float(np.percentile(ms, 99)), float(ms.max())
