"""`teleop-bridge` as a user runs it: teleop-server, c5g-client --state-port, the bridge, a ROS 2
observer in a process of its own (zenoh, decoding with rosbags) and a Foxglove WebSocket client,
all real, on loopback; every field checked against the client's CSV and report."""

from __future__ import annotations

import itertools
import json
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from c5g_client.kit import describe
from ros2_wire import types
from ros2_wire.messages import tf_message
from ros2_wire.rmw_zenoh import entity_gid
from run_files.trajectory import read_trajectory
from tests.conftest import ProcessGroup, free_port, read_until
from tests.foxglove_client import open_session
from visual.world import RobotWorld

RUN_S = 6.0
STATE_RATE_HZ = 100.0
PERIOD_S = 0.002
START_TIMEOUT_S = 30.0
URDF = Path(__file__).resolve().parent.parent / "comau_description" / "robots" / "smart5_six.urdf"
JOINTS = tuple(f"joint_{j}" for j in range(1, 7))
TOPICS = ("/joint_states", "/c5g/target", "/tf", "/robot_description", "/diagnostics")


def _records(path: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def _stamp_ns(message: dict[str, Any]) -> int:
    stamp = message["header"]["stamp"]
    return int(stamp["sec"]) * 1_000_000_000 + int(stamp["nanosec"])


@pytest.mark.slow
def test_a_ros2_observer_and_foxglove_see_the_client_state_as_in_its_csv(
    processes: ProcessGroup, tmp_path: Path
) -> None:
    server_port, state_port, zenoh_port, fox_port = (free_port() for _ in range(4))
    zenoh = f"tcp/127.0.0.1:{zenoh_port}"
    frame_log = tmp_path / "frames.jsonl"
    frame_log.touch()
    bridge = processes.start(
        "teleop-bridge", "--client", f"127.0.0.1:{state_port}", "--zenoh-listen", zenoh,
        "--foxglove-port", str(fox_port), "--diagnostics-rate", "5",
        "--server", f"127.0.0.1:{server_port}", "--frames", str(frame_log),
    )  # fmt: skip
    read_until(bridge, b"waiting for the client", START_TIMEOUT_S)
    listener_out = tmp_path / "ros2.jsonl"
    listener = subprocess.Popen(
        [sys.executable, "-m", "tests.ros2_listener", "--connect", zenoh,
         "--seconds", str(RUN_S + 4.0), "--out", str(listener_out)],
        stderr=subprocess.PIPE, start_new_session=True,
    )  # fmt: skip
    processes.processes.append(listener)
    read_until(listener, b"listening", START_TIMEOUT_S)
    foxglove = open_session(f"ws://127.0.0.1:{fox_port}")
    foxglove.wait_for_channels(set(TOPICS), 10.0)
    foxglove.subscribe(["/joint_states", "/robot_description", "/tf"])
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
    # the client's monotonic clock to the wall clock, as the bridge maps it on this machine
    offset_ns = time.time_ns() - time.monotonic_ns()
    foxglove.read(RUN_S + 1.0)
    assert client.wait(timeout=60) == 0
    read_until(bridge, b"lost", 10.0)  # the client went away: the bridge says so, and waits
    assert listener.wait(timeout=30) == 0
    foxglove.close()

    # --- the client's own record ------------------------------------------------------------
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

    records = _records(listener_out)
    samples = [r for r in records if r["kind"] == "sample"]
    assert not [r for r in samples if "error" in r]
    by_topic: dict[str, list[dict[str, Any]]] = {}
    for r in samples:
        topic = "/" + "/".join(r["key"].split("/")[1:-2])
        by_topic.setdefault(topic, []).append(r)
    assert set(TOPICS) <= set(by_topic)

    # --- keys, types, hashes, CDR header, attachments, liveliness ---------------------------
    tokens = {r["key"] for r in records if r["kind"] == "token" and r["put"]}
    for topic in TOPICS:
        first = by_topic[topic][0]
        mtype = types.message_type(first["type"])
        assert first["key"] == f"0{topic}/{mtype.dds_name}/{mtype.type_hash}"
        assert first["cdr_header"] == "00010000"  # CDR little-endian, options 0
        live = [r for r in by_topic[topic] if not r.get("history")] or by_topic[topic]
        seqs = [r["attachment"]["seq"] for r in live]
        assert seqs == list(range(seqs[0], seqs[0] + len(seqs)))  # +1 per message, none lost
        token = next(t for t in tokens if f"/MP/%/%/teleop_bridge/{topic.replace('/', '%')}/" in t)
        assert {r["attachment"]["gid"] for r in live} == {entity_gid(token).hex()}
    assert any(t.endswith("/NN/%/%/teleop_bridge") for t in tokens)

    # --- /joint_states and /c5g/target: one per state message, as the CSV -------------------
    joint_states = [r["message"] for r in by_topic["/joint_states"] if not r.get("history")]
    assert len(joint_states) >= 0.8 * STATE_RATE_HZ * (RUN_S - 1.0)
    previous = -1
    for message in joint_states:
        k = row_of(_stamp_ns(message))
        assert k > previous
        previous = k
        assert message["name"] == list(JOINTS)
        np.testing.assert_allclose(message["position"], meas[k], rtol=0, atol=1e-9)
        assert len(message["velocity"]) == 6 and message["effort"] == []
    for message in (r["message"] for r in by_topic["/c5g/target"]):
        np.testing.assert_allclose(
            message["position"], target[row_of(_stamp_ns(message))], atol=1e-9
        )
    moved = np.ptp(np.array([m["position"] for m in joint_states]), axis=0)
    assert moved.max() > 0.05  # the robot followed the operator while it was bridged

    # --- /tf: every link of the URDF, world -> base_comau -> axes_1 .. axes_6 -> flange -------
    tf = by_topic["/tf"][-1]["message"]["transforms"]
    chain = ["world", "base_comau", *(f"axes_{i}" for i in range(1, 7)), "flange"]
    assert [(t["header"]["frame_id"], t["child_frame_id"]) for t in tf] == list(
        itertools.pairwise(chain)
    )
    assert len(by_topic["/tf"]) == pytest.approx(len(joint_states), abs=5)
    with RobotWorld(describe()) as world:
        for record in by_topic["/tf"][:: max(1, len(by_topic["/tf"]) // 20)]:
            message = record["message"]
            world.set_joints(meas[row_of(_stamp_ns(message["transforms"][0]))])
            expected = tf_message(0, world)["transforms"]
            for got, want in zip(message["transforms"], expected, strict=True):
                for part in ("translation", "rotation"):
                    g, w = got["transform"][part], want["transform"][part]
                    # pybullet computes in float32: 1e-6
                    np.testing.assert_allclose([g[a] for a in w], list(w.values()), atol=1e-6)

    # --- /robot_description: latched (seen through history by a late subscriber) ------------
    descriptions = by_topic["/robot_description"]
    assert descriptions[0]["message"]["data"] == URDF.read_text()

    # --- /diagnostics -------------------------------------------------------------------------
    diagnostics = [r["message"] for r in by_topic["/diagnostics"]]
    last = diagnostics[-1]["status"][0]
    values = {kv["key"]: kv["value"] for kv in last["values"]}
    assert values["modality"] == json.loads(report.read_text())["modality"]
    assert values["link"] in ("up", "down") and values["faulted"] == "false"
    assert int(values["deadline_misses"]) <= json.loads(report.read_text())["deadline_misses"]
    assert values["heading"] == "same heading"  # from the frame log (--frames)

    # --- with --server and --frames: the server's packets, the operator's skeleton ----------
    packets = [r["message"] for r in by_topic["/teleop/packet"]]
    assert len(packets) >= 0.8 * 30.0 * (RUN_S - 2.0)  # the synthetic operator's 30 Hz
    assert {p["layout"]["dim"][0]["label"] for p in packets} == {"j"}
    assert {len(p["data"]) for p in packets} == {6}
    skeletons = [r["message"] for r in by_topic["/operator/skeleton"]]
    assert len(skeletons) >= 0.5 * 30.0 * (RUN_S - 2.0)
    points = next(m for m in skeletons[-1]["markers"] if m["id"] == 2)
    names = points["text"].split(",")
    assert {"neck", "left_hand", "left_shoulder"} <= set(names)
    assert len(names) == len(points["points"])

    # --- Foxglove: read-only, ROS 2 schemas, the same messages -------------------------------
    assert foxglove.server_info["capabilities"] == []
    channel = foxglove.channels["/joint_states"]
    assert (channel["encoding"], channel["schemaEncoding"]) == ("cdr", "ros2msg")
    assert channel["schemaName"] == types.JOINT_STATE
    fox_states = [types.decode(types.JOINT_STATE, p) for _, p in foxglove.messages["/joint_states"]]
    assert len(fox_states) >= 0.8 * STATE_RATE_HZ * (RUN_S - 1.0)
    for message in fox_states[::10]:
        ns = message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec
        np.testing.assert_allclose(message.position, meas[row_of(ns)], rtol=0, atol=1e-9)
    urdf = [types.decode(types.STRING, p).data for _, p in foxglove.messages["/robot_description"]]
    assert urdf and urdf[0] == URDF.read_text()
    assert foxglove.messages["/tf"]
