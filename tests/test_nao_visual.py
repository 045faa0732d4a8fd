"""The NAO's visual outputs: `teleop-demo --robot nao` (server and client as processes) writes the
video and the MCAP; the MCAP read back with rosbags (not its writer) against the CSV, the walk
in its `/tf`; the video shows the robot; the replay of the undriven joints and the base is the
stand-in's own."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader
from rosbags.typesys import Stores, get_typestore

from measurement.demo import cli as demo
from nao_client.kit import describe
from nao_client.profile import ARM_JOINTS, load_nao_profile
from nao_client.sim import NaoSim
from robot_body.body import BodyPose, PostureTrack
from tests.test_demo import _run
from tests.test_render import _decode
from visual import render_cli
from visual.mcap_export import FOOTPRINT_FRAME, WORLD_FRAME
from visual.render import FrameLayout, frame_times, render_frames
from visual.run_files import load_run
from visual.world import RobotWorld

DEMO_S = 6.0
"""Long enough to stand up (the script's "altxatu" at 1 s, 2.2 s to stand) and walk (4 s)."""


@pytest.fixture(scope="module")
def nao_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("nao") / "run"
    done = _run("--robot", "nao", "--duration", f"{DEMO_S:g}", "--out", str(out))
    assert done.returncode == 0, done.stderr
    assert "nao imitation lag" in done.stdout
    return out


@pytest.mark.slow
def test_the_nao_demo_writes_the_summary_the_walk_plot_the_video_and_the_mcap(
    nao_run: Path,
) -> None:
    for name in (demo.REPORT, demo.TRAJECTORY, demo.SUMMARY, demo.PLOT_JOINTS, demo.PLOT_WALK,
                 demo.VIDEO, demo.MCAP):  # fmt: skip
        assert (nao_run / name).stat().st_size > 0, name
    summary = json.loads((nao_run / demo.SUMMARY).read_text())
    assert summary["robot"] == "nao"
    assert summary["files"][0] == demo.VIDEO
    assert demo.MCAP in summary["files"]
    assert summary["exit_codes"] == {"teleop-server": 0, "nao-client": 0}
    assert summary["client"]["period_s"] == 0.01
    assert summary["packet_accounting"]["received_equals_sum"] is True
    nao = summary["nao"]
    assert nao["imitation_lag_ms"] is not None and nao["imitation_lag_ms"] >= 0.0
    assert nao["walk"]["standing_s"] > 0.0  # "altxatu" at 1 s
    assert nao["spoken"]["obeyed"] >= 1
    # The video: the whole run (shorter than the demo's 10 s), at teleop-render's defaults.
    run = load_run(nao_run)
    assert run.robot == "nao"
    frames = _decode(nao_run / demo.VIDEO, 960, 540)
    assert frames.shape[0] == len(frame_times(run, 30.0))


def _mcap(path: Path) -> tuple[dict[str, list[tuple[int, Any]]], dict[str, str]]:
    store = get_typestore(Stores.ROS2_HUMBLE)
    topics: dict[str, list[tuple[int, Any]]] = {}
    with path.open("rb") as stream:
        reader = make_reader(stream)
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            assert schema is not None
            decoded = store.deserialize_cdr(message.data, schema.name)
            topics.setdefault(channel.topic, []).append((message.log_time, decoded))
        metadata = {k: v for m in reader.iter_metadata() for k, v in m.metadata.items()}
    return {k: sorted(v, key=lambda m: m[0]) for k, v in topics.items()}, metadata


def _vector(t: Any) -> tuple[float, float, float]:
    return (t.transform.translation.x, t.transform.translation.y, t.transform.translation.z)


@pytest.mark.slow
def test_the_nao_mcap_has_its_joints_and_its_walk_as_in_the_csv(nao_run: Path) -> None:
    run = load_run(nao_run)
    assert run.floor is not None and run.posture is not None
    topics, metadata = _mcap(nao_run / demo.MCAP)
    assert (metadata["robot"], metadata["model"]) == ("nao", "NAO H25 V5")
    for topic, column in (("/joint_states", run.meas), ("/c5g/target", run.target)):
        messages = topics[topic]
        assert len(messages) == run.ticks
        for tick, (_, msg) in enumerate(messages):
            assert tuple(msg.name) == ARM_JOINTS
            np.testing.assert_array_equal(msg.position, column[tick])
    # /tf at 50 Hz (every second 10 ms tick): world -> base_footprint is the CSV's floor pose.
    tf = topics["/tf"]
    ticks = range(0, run.ticks, 2)
    assert len(tf) == len(ticks)
    lifted = []
    for tick, (_, msg) in zip(ticks, tf, strict=True):
        footprint, root, *links = msg.transforms
        assert (footprint.header.frame_id, footprint.child_frame_id) == (
            WORLD_FRAME, FOOTPRINT_FRAME
        )  # fmt: skip
        x, y, z = _vector(footprint)
        q = footprint.transform.rotation
        np.testing.assert_allclose((x, y, z), (*run.floor[tick, :2], 0.0), atol=1e-12)
        yaw = 2 * math.atan2(q.z, q.w)
        assert math.remainder(yaw - run.floor[tick, 2], math.tau) == pytest.approx(0, abs=1e-9)
        assert (root.header.frame_id, root.child_frame_id) == (FOOTPRINT_FRAME, "base_link")
        lifted.append(_vector(root)[2])
        assert {"LForeArm", "RForeArm", "l_sole", "Head"} <= {t.child_frame_id for t in links}
    assert np.ptp(run.floor[:, :2], axis=0).max() > 0.01, "the NAO did not walk in this run"
    # The torso above the feet: crouched at the start, standing (the posture replayed) later.
    standing = np.flatnonzero(run.posture[::2] == 1)
    assert standing.size and lifted[0] < 0.25 < lifted[-1]
    (urdf,) = topics["/robot_description"]
    assert urdf[1].data == describe().urdf_path.read_text()


@pytest.mark.slow
def test_teleop_render_of_the_nao_run_shows_it_walk(nao_run: Path, tmp_path: Path) -> None:
    out = tmp_path / "nao.gif"
    argv = [str(nao_run), "--out", str(out), "--fps", "1", "--width", "320", "--height", "180"]
    assert render_cli.main(argv) == 0
    run = load_run(nao_run)
    assert len(_decode(out, 320, 180)) == len(frame_times(run, 1.0))
    # Crouched at the start against where the walk took it farthest: another picture.
    assert run.floor is not None
    far = int(np.argmax(np.hypot(run.floor[:, 0], run.floor[:, 1])))
    layout = FrameLayout(width=320, height=180)
    with RobotWorld(describe()) as world:
        first, walked = render_frames(run, [run.t_s[0], run.t_s[far]], layout, world)
    robot = slice(0, int(320 * 0.62))
    difference = np.abs(first[:, robot].astype(np.int16) - walked[:, robot])
    assert np.mean(difference) > 1


def _undriven_angles(sim: NaoSim, indices: list[int]) -> np.ndarray:
    from lpc.bullet import pybullet

    states = pybullet.getJointStates(sim.body_id, indices, physicsClientId=sim.client_id)
    return np.array([s[0] for s in states])


def test_the_replayed_posture_and_base_are_where_the_stand_in_put_them() -> None:
    """The real stand-in stands up, walks, turns and crouches; from its CSV columns alone (the
    posture commanded, the floor pose), the tools' replay puts every undriven joint and the
    torso where the stand-in had them."""
    from lpc.bullet import pybullet

    description = describe()
    assert description.postures is not None
    profile = load_nao_profile()
    period_s = 0.01
    script = [(40, 0.0, 0.0, False), (260, 0.0, 0.0, True), (80, 0.1, 0.03, True),
              (60, 0.0, 0.0, False)]  # fmt: skip
    joints, torsos, arms = [], [], []
    with NaoSim(profile, period_s) as sim:
        by_name = {
            pybullet.getJointInfo(sim.body_id, i, physicsClientId=sim.client_id)[1].decode(): i
            for i in range(pybullet.getNumJoints(sim.body_id, physicsClientId=sim.client_id))
        }
        undriven = [by_name[name] for name in description.postures.speed_rad_s]
        arm = np.zeros(6)
        for ticks, vx, omega, standing in script:
            sim.set_walk(vx, 0.0, omega, standing)
            for _ in range(ticks):
                sim.step()
                joints.append(_undriven_angles(sim, undriven))
                torsos.append(
                    pybullet.getBasePositionAndOrientation(
                        sim.body_id, physicsClientId=sim.client_id
                    )[0]
                )
                arms.append(sim.read_positions(arm).copy())
        columns = sim.base_record().columns
    assert np.ptp(columns["base_x"]) > 0.05 and np.ptp(columns["base_yaw"]) > 0.02
    track = PostureTrack(description.postures, columns["posture"].astype(np.int64), period_s)
    floor = np.column_stack([columns["base_x"], columns["base_y"], columns["base_yaw"]])
    with RobotWorld(description) as world:
        for tick in range(0, len(joints), 7):
            values = track.at(tick)
            # The stand-in's measured joints trail its targets (what is replayed) by up to 2e-4
            # rad while the legs move; one tick of their motion is 6.4e-3 rad.
            np.testing.assert_allclose(values, joints[tick], atol=1e-3)
            world.set_body(
                BodyPose(driven_rad=arms[tick], undriven_rad=values, floor=tuple(floor[tick]))
            )
            np.testing.assert_allclose(world.root_pose().position_m, torsos[tick], atol=1e-3)


def _folder(path: Path, report: dict[str, Any], *, base: bool = True) -> Path:
    """A run folder of three ticks: SPEC's columns and, with `base`, the NAO's walk columns."""
    from nao_client.sim import WALK_COLUMNS
    from run_files.trajectory import CSV_COLUMNS

    path.mkdir()
    columns = [*CSV_COLUMNS, *(WALK_COLUMNS if base else ())]
    rows = [
        [
            0.01 * k if name == "t_s" else (1.0 if name == "posture" and k else 0.0)
            for name in columns
        ]
        for k in range(3)
    ]
    lines = [",".join(columns), *(",".join(f"{v:g}" for v in row) for row in rows)]
    (path / "trajectory.csv").write_text("\n".join(lines) + "\n")
    (path / "client_report.json").write_text(json.dumps(report))
    return path


def test_a_run_folder_names_its_robot_and_a_walking_robot_needs_its_base(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    nao = load_run(_folder(tmp_path / "nao", {"robot": "nao", "period_s": 0.01}))
    assert nao.robot == "nao" and nao.period_s == 0.01
    assert nao.floor is not None and nao.floor.shape == (3, 3)
    assert nao.posture is not None and nao.posture.tolist() == [0, 1, 1]
    old = _folder(tmp_path / "old", {"period_s": 0.002}, base=False)
    assert load_run(old).robot == "comau"  # before the report named its robot: the Comau's
    (old / "summary.json").write_text(json.dumps({"robot": "nao"}))
    assert load_run(old).robot == "nao"  # the demo's summary says so
    argv = [str(old), "--out", str(tmp_path / "x.gif"), "--fps", "1", "--width", "64",
            "--height", "64"]  # fmt: skip
    assert render_cli.main(argv) == 1
    err = capsys.readouterr().err
    assert "NAO H25 V5 walks, but the trajectory has no base columns" in err
    assert err.count("\n") == 1
    kuka = _folder(tmp_path / "kuka", {"robot": "kuka"})
    assert render_cli.main([str(kuka), *argv[1:]]) == 1
    assert "unknown robot 'kuka'" in capsys.readouterr().err
