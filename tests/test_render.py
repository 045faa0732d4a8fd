"""`teleop-render`: a real run to MP4 and GIF, decoded back; the frames show the robot move."""

from __future__ import annotations

import subprocess
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import numpy.typing as npt
import pytest
from PIL import Image, ImageSequence

from c5g_client.kit import describe
from tests.visual_runs import record_run
from visual import render_cli
from visual.errors import RunFilesError
from visual.render import FrameLayout, frame_times, render_frames
from visual.run_files import load_run
from visual.world import BACKGROUND_RGB, RobotWorld, load_scene


def _decode(path: Path, width: int, height: int) -> npt.NDArray[np.uint8]:
    """Every frame of a video (GIF by Pillow, MP4 by ffmpeg), readers closed before returning."""
    if path.suffix == ".gif":
        with Image.open(path) as gif:
            return np.stack([np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(gif)])
    # The ffmpeg binary imageio uses, run to completion: its pipes are closed when it returns.
    done = subprocess.run(
        [imageio_ffmpeg.get_ffmpeg_exe(), "-v", "error", "-i", str(path),
         "-f", "rawvideo", "-pix_fmt", "rgb24", "-"],
        capture_output=True, check=True, timeout=60,
    )  # fmt: skip
    return np.frombuffer(done.stdout, dtype=np.uint8).reshape(-1, height, width, 3)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return record_run(tmp_path_factory.mktemp("render") / "run")


@pytest.mark.slow
def test_mp4_has_the_frames_and_size_asked_and_the_robot_moves(
    run_dir: Path, tmp_path: Path
) -> None:
    out = tmp_path / "run.mp4"
    assert (
        render_cli.main(
            [str(run_dir), "--out", str(out), "--fps", "10", "--width", "320", "--height", "180"]
        )
        == 0
    )
    frames = _decode(out, 320, 180)
    run = load_run(run_dir)
    assert frames.shape[1:] == (180, 320, 3)
    assert frames.shape[0] == len(frame_times(run, 10.0))
    robot = frames[:, :, : int(320 * 0.62)].astype(np.int16)
    # Drawn: far from a blank background.
    assert np.mean(np.abs(robot[0] - np.array(BACKGROUND_RGB))) > 5
    # Moving: the frame whose joints are farthest from the first frame's differs from it.
    ticks = [run.tick_at(t) for t in frame_times(run, 10.0)]
    moved_deg = np.degrees(np.abs(run.meas[ticks] - run.meas[ticks[0]]).max(axis=1))
    farthest = int(np.argmax(moved_deg))
    assert moved_deg[farthest] > 5, "the run's robot did not move"
    assert np.mean(np.abs(robot[farthest] - robot[0])) > 1


@pytest.mark.slow
def test_gif_and_the_skeleton_panel_marks_the_driving_arm(run_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "run.gif"
    assert (
        render_cli.main(
            [
                str(run_dir),
                "--out",
                str(out),
                "--fps",
                "5",
                "--duration",
                "1",
                "--width",
                "200",
                "--height",
                "120",
            ]
        )
        == 0
    )
    assert len(_decode(out, 200, 120)) == 6
    run = load_run(run_dir)
    tick = int(np.flatnonzero(run.seq != 0)[0])
    layout = FrameLayout(width=400, height=240, arm="left")
    with RobotWorld(describe()) as world:
        (frame,) = render_frames(run, [float(run.t_s[tick])], layout, world)
        (blank,) = render_frames(run, [float(run.t_s[tick])], layout, world, frames={})
    panel = frame[:, int(400 * 0.62) :].astype(np.int16)
    red = (panel[:, :, 0] > 180) & (panel[:, :, 1] < 90) & (panel[:, :, 2] < 90)
    assert red.sum() > 20  # the driving arm
    assert not (
        (blank[:, int(400 * 0.62) :, 0] > 180) & (blank[:, int(400 * 0.62) :, 1] < 90)
    ).any()


def test_scene_obstacles_are_drawn(tmp_path: Path) -> None:
    scene = tmp_path / "scene.json"
    scene.write_text(
        '{"obstacles": [{"name": "pillar", "type": "box", "center_m": [0.9, 0, 0.6],'
        ' "half_extents_m": [0.15, 0.15, 0.6]}, {"type": "sphere", "center_m":'
        ' [0.6, 0.6, 1.0], "radius_m": 0.15}, {"type": "capsule", "from_m": [0.5,'
        ' -0.6, 0.2], "to_m": [0.5, -0.6, 1.2], "radius_m": 0.08}]}'
    )
    loaded = load_scene(scene)
    assert [o.type for o in loaded.obstacles] == ["box", "sphere", "capsule"]
    with RobotWorld(describe()) as bare, RobotWorld(describe(), loaded) as furnished:
        assert (
            np.mean(np.abs(bare.render(160, 120).astype(np.int16) - furnished.render(160, 120))) > 1
        )


def test_a_bad_scene_is_a_one_line_error_naming_the_file(tmp_path: Path) -> None:
    scene = tmp_path / "scene.json"
    scene.write_text('{"obstacles": [{"type": "cone"}]}')
    with pytest.raises(RunFilesError, match=r"scene\.json"):
        load_scene(scene)
    with pytest.raises(RunFilesError, match="cannot read the scene"):
        load_scene(tmp_path / "missing.json")


def test_usage_and_file_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert render_cli.main([str(tmp_path), "--out", str(tmp_path / "x.avi")]) == 2
    assert ".mp4 or .gif" in capsys.readouterr().err
    assert render_cli.main([str(tmp_path), "--out", str(tmp_path / "x.mp4"), "--width", "321"]) == 2
    assert "even" in capsys.readouterr().err
    assert render_cli.main([str(tmp_path), "--out", str(tmp_path / "x.mp4")]) == 1
    assert "no trajectory.csv" in capsys.readouterr().err
    assert render_cli.main([str(tmp_path), "--out", str(tmp_path / "x.mp4"), "--fps", "0"]) == 2
