"""BVH parsing and forward kinematics on tiny hand-written files with known answers."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest

from teleop_server.errors import SourceError
from teleop_server.sources.recordings.bvh_fk import load_bvh_motion

TWO_JOINTS = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Arm
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 0 5
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.5
1 2 3 90 0 0 0 0 0
0 0 0 0 90 0 0 0 90
0 0 0 0 0 0 0 0 0
"""


def _write(tmp_path: Path, text: str, name: str = "tiny.bvh") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_two_joints_known_rotations_give_known_positions(tmp_path: Path) -> None:
    motion = load_bvh_motion(_write(tmp_path, TWO_JOINTS))
    assert motion.names == ("Hips", "Arm", "Arm/End")
    assert motion.frame_time_s == 0.5
    world = motion.world_positions()
    assert world.shape == (3, 3, 3)
    # frame 0: root at (1, 2, 3) turned +90 deg about Z: the arm's +Y offset points along -X
    np.testing.assert_allclose(world[0], [[1, 2, 3], [-9, 2, 3], [-9, 2, 8]], atol=1e-12)
    # frame 1: root +90 about X takes +Y to +Z; the arm's own +90 about Y takes +Z to +X first
    np.testing.assert_allclose(world[1], [[0, 0, 0], [0, 0, 10], [5, 0, 10]], atol=1e-12)
    # frame 2: rest pose = the offsets
    np.testing.assert_allclose(world[2], [[0, 0, 0], [0, 10, 0], [0, 10, 5]], atol=1e-12)
    np.testing.assert_allclose(motion.rest_positions(), world[2], atol=1e-12)


def _rodrigues(axis: int, angle_deg: float) -> np.ndarray:
    """Reference rotation matrix from the axis-angle formula (independent of the module)."""
    k = np.zeros(3)
    k[axis] = 1.0
    skew = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    theta = math.radians(angle_deg)
    rotation: np.ndarray = np.eye(3) + math.sin(theta) * skew + (1 - math.cos(theta)) * skew @ skew
    return rotation


ORDERS = list(itertools.permutations("XYZ"))


@pytest.mark.parametrize("order", ORDERS, ids=["".join(o) for o in ORDERS])
def test_any_channel_order_composes_rotations_in_listed_order(
    tmp_path: Path, order: tuple[str, ...]
) -> None:
    rng = np.random.default_rng(3)
    angles = rng.uniform(-170, 170, size=(4, 3))
    child_angles = rng.uniform(-170, 170, size=(4, 3))
    channels = " ".join(f"{axis}rotation" for axis in order)
    rows = "\n".join(
        " ".join(f"{v:.6f}" for v in [0.5, -1.0, 2.0, *a, *c])
        for a, c in zip(angles, child_angles, strict=True)
    )
    text = f"""HIERARCHY
ROOT Root
{{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition {channels}
  JOINT Child
  {{
    OFFSET 1 2 3
    CHANNELS 3 {channels}
    End Site
    {{
      OFFSET -2 0.5 4
    }}
  }}
}}
MOTION
Frames: 4
Frame Time: 0.01
{rows}
"""
    world = load_bvh_motion(_write(tmp_path, text)).world_positions()
    axis_index = {"X": 0, "Y": 1, "Z": 2}
    for f in range(4):
        root_r = np.eye(3)
        child_r = np.eye(3)
        for i, axis in enumerate(order):
            root_r = root_r @ _rodrigues(axis_index[axis], round(angles[f, i], 6))
            child_r = child_r @ _rodrigues(axis_index[axis], round(child_angles[f, i], 6))
        root = np.array([0.5, -1.0, 2.0])
        child = root + root_r @ np.array([1.0, 2.0, 3.0])
        end = child + root_r @ child_r @ np.array([-2.0, 0.5, 4.0])
        np.testing.assert_allclose(world[f], [root, child, end], atol=1e-9)


def test_single_axis_rotation_is_right_handed(tmp_path: Path) -> None:
    text = TWO_JOINTS.replace("OFFSET 0 10 0", "OFFSET 10 0 0").split("MOTION")[0] + (
        "MOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0 90 0 0 0 0 0\n"
    )
    world = load_bvh_motion(_write(tmp_path, text)).world_positions()
    np.testing.assert_allclose(world[0, 1], [0, 10, 0], atol=1e-12)  # +X about +Z -> +Y


def test_position_channels_of_a_child_replace_its_offset(tmp_path: Path) -> None:
    text = TWO_JOINTS.replace(
        "CHANNELS 3 Zrotation Xrotation Yrotation",
        "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",
    ).split("MOTION")[0] + ("MOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0 0 0 0 1 20 3 0 0 0\n")
    world = load_bvh_motion(_write(tmp_path, text)).world_positions()
    np.testing.assert_allclose(world[0, 1], [1, 20, 3], atol=1e-12)


def test_blank_lines_and_crlf_line_breaks_are_accepted(tmp_path: Path) -> None:
    text = TWO_JOINTS.replace("0 0 0 0 90 0 0 0 90\n", "0 0 0 0 90 0 0 0 90\n   \n") + " \t \n"
    motion = load_bvh_motion(_write(tmp_path, text.replace("\n", "\r\n")))
    assert motion.frame_count == 3
    np.testing.assert_allclose(motion.world_positions()[1, 2], [5, 0, 10], atol=1e-12)


def test_bad_row_after_a_blank_line_is_named_by_its_line(tmp_path: Path) -> None:
    text = TWO_JOINTS.replace("0 0 0 0 90 0 0 0 90\n", "\n  \n0 0 0 0 90 0 0 0\n")
    path = _write(tmp_path, text)
    with pytest.raises(SourceError, match=r":22: expected 9 channel values, got 8"):
        load_bvh_motion(path)


def test_last_line_without_line_break_is_read(tmp_path: Path) -> None:
    motion = load_bvh_motion(_write(tmp_path, TWO_JOINTS.rstrip("\n")))
    assert motion.frame_count == 3


@pytest.mark.parametrize(
    ("mutate", "message", "line"),
    [
        (lambda t: t.replace("0 0 0 0 0 0 0 0 0\n", ""), "the header says 3 frames", None),
        (lambda t: t.replace("Frames: 3", "Frames: 2"), "the header says 2 frames", None),
        (lambda t: t.replace("0 0 0 0 90 0 0 0 90", "0 0 0 0 90 0 0 0"), "expected 9", 20),
        (lambda t: t.replace("0 0 0 0 90 0 0 0 90", "0 0 0 0 9x 0 0 0 90"), "bad number", 20),
        (lambda t: t.replace("0 0 0 0 90 0 0 0 90", "0 0 0 0 nan 0 0 0 90"), "non-finite", 20),
        (lambda t: t.replace("CHANNELS 3 Z", "CHANNELS 4 Z"), "declares 4 channels", None),
        (
            lambda t: t.replace("Zrotation Xrotation Yrotation\n", "Zrot Xrot Yrot\n"),
            "unknown",
            None,
        ),
        (lambda t: t.replace("OFFSET 0 10 0", "OFFSET 0 10"), "OFFSET of Arm needs 3", None),
        (lambda t: t.replace("OFFSET 0 10 0", "OFFSET 0 ten 0"), "bad number", None),
        (lambda t: t.replace("Frame Time: 0.5", "Frame Time: 0"), "Frame Time", None),
        (lambda t: t.replace("Frame Time: 0.5", "Frame Time: x"), "not a valid BVH", None),
        (lambda t: t.split("MOTION")[0], "not a valid BVH", None),
        (lambda t: t.replace("ROOT Hips", "JOINT Hips"), "ROOT", None),
        (lambda t: t[: len(t) // 3], "not a valid BVH", None),
        (lambda t: "", "not a valid BVH", None),
    ],
)
def test_malformed_file_fails_cleanly_naming_the_file(
    tmp_path: Path, mutate: object, message: str, line: int | None
) -> None:
    assert callable(mutate)
    path = _write(tmp_path, mutate(TWO_JOINTS), "broken.bvh")
    with pytest.raises(SourceError) as caught:
        load_bvh_motion(path)
    text = str(caught.value)
    assert text.startswith(f"{path}:{line}: " if line else f"{path}: "), text
    assert message in text, text
    assert "\n" not in text


def test_missing_file_is_a_source_error(tmp_path: Path) -> None:
    with pytest.raises(SourceError, match="no such file"):
        load_bvh_motion(tmp_path / "absent.bvh")
