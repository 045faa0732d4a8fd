"""MCAP export, read back with a different reader than the writer: `mcap`'s reader and rosbags'
CDR decoder (the file is written by mcap_ros2's encoder), every value compared with the CSV."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from rosbags.typesys import Stores, get_typestore

from c5g_client.kit import describe
from skeleton.axes import robot_aligned
from tests.visual_runs import record_run
from visual import export_cli, mcap_export
from visual.run_files import load_run


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return record_run(tmp_path_factory.mktemp("mcap") / "run")


def _read(
    path: Path,
) -> tuple[dict[str, list[tuple[int, object]]], dict[str, str], dict[str, bytes]]:
    store = get_typestore(Stores.ROS2_HUMBLE)
    topics: dict[str, list[tuple[int, object]]] = {}
    with path.open("rb") as stream:
        reader = make_reader(stream)
        assert reader.get_header().profile == "ros2"
        schemas = {}
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            assert channel.message_encoding == "cdr"
            assert schema is not None
            schemas[channel.topic] = schema.name
            decoded = store.deserialize_cdr(message.data, schema.name)
            topics.setdefault(channel.topic, []).append((message.log_time, decoded))
        attachments = {a.name: a.data for a in reader.iter_attachments()}
    return topics, schemas, attachments


@pytest.mark.slow
def test_the_demos_mcap_has_every_topic_with_the_csvs_values(run_dir: Path) -> None:
    run = load_run(run_dir)
    topics, schemas, attachments = _read(run_dir / "run.mcap")
    assert schemas == {
        "/joint_states": "sensor_msgs/msg/JointState",
        "/c5g/command": "sensor_msgs/msg/JointState",
        "/c5g/target": "sensor_msgs/msg/JointState",
        "/operator/skeleton": "visualization_msgs/msg/MarkerArray",
        "/tf": "tf2_msgs/msg/TFMessage",
        "/robot_description": "std_msgs/msg/String",
    }
    stamps = int(run.report["t0_ns"]) + np.rint(run.t_s * 1e9).astype(np.int64)
    for topic, column in (
        ("/joint_states", run.meas),
        ("/c5g/command", run.cmd),
        ("/c5g/target", run.target),
    ):
        messages = sorted(topics[topic], key=lambda m: m[0])
        assert len(messages) == run.ticks  # one per tick
        for tick, (log_time, msg) in enumerate(messages):
            stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec  # type: ignore[attr-defined]
            assert stamp == log_time == stamps[tick]
            assert list(msg.name) == [f"joint_{j}" for j in range(1, 7)]  # type: ignore[attr-defined]
            np.testing.assert_array_equal(msg.position, column[tick])  # type: ignore[attr-defined]
    # The skeleton: one MarkerArray per applied packet, its spheres the frame log's points.
    applied = sorted({int(s) for s in run.seq if s != 0 and int(s) in run.frames})
    skeletons = topics["/operator/skeleton"]
    assert len(skeletons) == len(applied)
    first_msg = sorted(skeletons, key=lambda m: m[0])[0][1]
    spheres = first_msg.markers[2].points  # type: ignore[attr-defined]
    expected = [robot_aligned(p) for p in run.frames[applied[0]].values()]
    got = [(p.x, p.y, p.z - mcap_export.OPERATOR_LIFT_M) for p in spheres]
    np.testing.assert_allclose(got, expected, atol=1e-12)
    # /tf: decimated to 50 Hz, the URDF's chain down to the flange.
    tf = topics["/tf"]
    assert len(tf) == len(range(0, run.ticks, 10))
    children = [t.child_frame_id for t in tf[0][1].transforms]  # type: ignore[attr-defined]
    assert children[-1] == "flange" and "axes_3" in children
    assert json.loads(attachments["client_report.json"]) == run.report
    # The Comau's /tf starts at its URDF's root, "world": nothing above it moves.
    assert tf[0][1].transforms[0].header.frame_id == "world"  # type: ignore[attr-defined]
    (urdf,) = topics["/robot_description"]
    assert urdf[1].data == describe().urdf_path.read_text()  # type: ignore[attr-defined]
    assert run.robot == "comau"


@pytest.mark.slow
def test_export_cli_converts_a_run_and_reports_bad_folders(
    run_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "again.mcap"
    assert export_cli.main([str(run_dir), "--mcap", str(out)]) == 0
    assert "/joint_states" in capsys.readouterr().out
    topics, _, _ = _read(out)
    assert len(topics["/c5g/target"]) == load_run(run_dir).ticks
    assert export_cli.main([str(tmp_path / "nowhere"), "--mcap", str(out)]) == 1
    assert "not a run folder" in capsys.readouterr().err
    assert export_cli.main([str(run_dir), "--mcap", str(tmp_path / "no" / "x.mcap")]) == 1
    assert "cannot write" in capsys.readouterr().err
    assert export_cli.main([str(run_dir)]) == 2
