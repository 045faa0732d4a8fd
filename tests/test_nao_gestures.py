"""Gesture walking and posture (paper IV.A) on made-up skeleton sequences."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np
import pytest

from skeleton.axes import to_camera_frame
from teleop_server.nao.gestures import GestureConfig, GestureReader, GestureReading
from teleop_server.nao.walk import Command, WalkSpeeds, WalkState
from teleop_server.skeleton import SkeletonFrame

NECK = np.array([-2.5, 0.0, 0.35])


def stance(
    shift: Sequence[float] = (0.0, 0.0, 0.0), yaw_deg: float = 0.0, *, t_s: float = 0.0
) -> SkeletonFrame:
    """The operator's neck shifted (robot-aligned: forward, left, up) and their shoulder line
    turned by `yaw_deg` counter-clockwise seen from above."""
    yaw = math.radians(yaw_deg)
    half = 0.2 * np.array([-math.sin(yaw), math.cos(yaw), 0.0])
    neck = NECK + np.asarray(shift)
    joints = {
        "neck": to_camera_frame(neck),
        "left_shoulder": to_camera_frame(neck + half),
        "right_shoulder": to_camera_frame(neck - half),
    }
    return SkeletonFrame(t_s=t_s, joints=joints)


def readings(
    frames: Iterable[SkeletonFrame], config: GestureConfig | None = None
) -> list[GestureReading]:
    reader = GestureReader(config)
    out = []
    for f in frames:
        r = reader.step(f)
        assert r is not None
        out.append(r)
    return out


def test_on_the_mark_is_still() -> None:
    got = readings([stance(), stance((0.05, -0.05, -0.03), 8.0)])
    assert got == [GestureReading(), GestureReading()]


@pytest.mark.parametrize(
    ("shift", "expected"),
    [
        ((0.35, 0.0, 0.0), GestureReading(forward=1)),
        ((-0.35, 0.0, 0.0), GestureReading(forward=-1)),
        ((0.0, 0.35, 0.0), GestureReading(side=1)),
        ((0.0, -0.35, 0.0), GestureReading(side=-1)),
        ((0.0, 0.0, -0.4), GestureReading(crouched=True)),
    ],
)
def test_a_step_beyond_the_threshold_walks_that_way(
    shift: Sequence[float], expected: GestureReading
) -> None:
    assert readings([stance(), stance(shift)])[-1] == expected


def test_a_turn_combines_with_a_step_forward() -> None:
    got = readings([stance(), stance((0.35, 0.0, 0.0), 40.0)])[-1]
    assert got == GestureReading(forward=1, turn=1)
    got = readings([stance(), stance((-0.35, 0.0, 0.0), -40.0)])[-1]
    assert got == GestureReading(forward=-1, turn=-1)


def test_two_walking_directions_do_not_combine_the_larger_wins() -> None:
    assert readings([stance(), stance((0.5, 0.3, 0.0))])[-1] == GestureReading(forward=1)
    assert readings([stance(), stance((0.3, -0.5, 0.0))])[-1] == GestureReading(side=-1)


def test_steps_are_measured_in_the_calibration_facing_direction() -> None:
    """An operator calibrated facing 90° to the left of the camera axis: a step along their own
    front (the camera's +Y) is forward."""
    got = readings([stance(yaw_deg=90.0), stance((0.0, 0.35, 0.0), 90.0)])[-1]
    assert got == GestureReading(forward=1)


def test_hysteresis_holds_a_step_until_well_back() -> None:
    seq = [stance(), stance((0.30, 0, 0)), stance((0.22, 0, 0)), stance((0.19, 0, 0))]
    assert [r.forward for r in readings(seq)] == [0, 1, 1, 0]
    seq = [stance(), stance((0, 0, -0.30)), stance((0, 0, -0.21)), stance((0, 0, -0.19))]
    assert [r.crouched for r in readings(seq)] == [False, True, True, False]


def test_thresholds_are_configurable() -> None:
    config = GestureConfig(step_threshold_m=0.5, turn_threshold_deg=10.0)
    got = readings([stance(), stance((0.35, 0, 0), 15.0)], config)[-1]
    assert got == GestureReading(turn=1)


def test_a_frame_without_the_neck_reads_nothing() -> None:
    f = stance()
    joints = {k: v for k, v in f.joints.items() if k != "neck"}
    assert GestureReader().step(SkeletonFrame(t_s=0.0, joints=joints)) is None


def test_reset_recalibrates() -> None:
    reader = GestureReader()
    reader.step(stance())
    assert reader.step(stance((0.4, 0, 0))) == GestureReading(forward=1)
    reader.reset()
    assert reader.step(stance((0.4, 0, 0))) == GestureReading()


SPEEDS = WalkSpeeds()


def test_walk_state_follows_commands_and_a_crouched_nao_never_walks() -> None:
    crouched = WalkState()
    assert crouched.after(Command.FORWARD, SPEEDS) == crouched
    standing = crouched.after(Command.STAND_UP, SPEEDS)
    assert standing.to_values() == (0.0, 0.0, 0.0, 1.0, 0.0, 0.0)
    walking = standing.after(Command.TURN_RIGHT, SPEEDS)
    assert walking.to_values() == (0.0, 0.0, -SPEEDS.turn_rad_s, 1.0, 0.0, 0.0)
    assert walking.after(Command.BACKWARD, SPEEDS).vx_m_s == -SPEEDS.forward_m_s
    assert walking.after(Command.LEFT, SPEEDS).vy_m_s == SPEEDS.side_m_s
    assert walking.after(Command.STOP, SPEEDS) == standing
    assert walking.after(Command.SIT_DOWN, SPEEDS) == crouched
    with pytest.raises(ValueError, match="crouched"):
        WalkState(standing=False, vx_m_s=0.1)
