"""Gesture walking and posture (paper IV.A): where the operator stands drives NAO's legs.

The calibration frame is the first valid frame of a run (neck and both shoulders seen): the
operator's mark on the floor and the direction they face. From then on, in that frame (the
robot-aligned frame of SPEC 4 turned so that forward is the calibration's facing direction
``u_LR0 × up`` and left is the calibration shoulder line ``u_LR0``, both horizontal):

- the neck's horizontal shift beyond `step_threshold_m` forwards or backwards walks forwards or
  backwards, to the left or right walks sideways. The paper combines a walking direction with a
  turn but not two walking directions: when the shift passes both thresholds, the larger one
  counts;
- the shoulder line turned about the vertical beyond `turn_threshold_deg` turns the same way
  (combinable with a walking direction);
- the neck lowered beyond `crouch_threshold_m` is a crouch; the operator standing again (the neck
  back above the leave level) is a stand-up;
- back on the mark (every reading under its leave level) stops.

Each threshold has hysteresis: a reading enters at its threshold and leaves below
`HYSTERESIS` of it, so an operator swaying at the edge does not send a stream of commands.

Defaults, for an operator 2-3 m from a Kinect-class tracker (neck noise of a few centimetres, a
deliberate step 0.3-0.5 m, a squat lowering the neck 0.4 m or more): a 0.25 m step, a 25° turn
(arm gestures twist the shoulder line by 10-15°) and a 0.25 m crouch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, FiniteFloat

from skeleton.axes import robot_aligned
from skeleton.vectors import Vec3, sub
from teleop_cli.flags import Flag
from teleop_server.skeleton import SkeletonFrame

HYSTERESIS = 0.8
"""A gesture that passed its threshold ends once its reading falls below 80 % of it."""

DEFAULT_STEP_THRESHOLD_M = 0.25
DEFAULT_TURN_THRESHOLD_DEG = 25.0
DEFAULT_CROUCH_THRESHOLD_M = 0.25
DEGENERATE_SHOULDER_LINE_M = 0.02
"""Shoulders closer than 2 cm on the floor plane give no heading (the tracker folded them)."""


class GestureConfig(BaseModel):
    """The gesture thresholds: flags of `teleop-server --robot nao`, its `[gestures]` table."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    step_threshold_m: Annotated[FiniteFloat, Flag(name="--step-threshold", metavar="M")] = Field(
        default=DEFAULT_STEP_THRESHOLD_M,
        gt=0.0,
        le=2.0,
        description="the operator's step that walks the robot",
    )
    turn_threshold_deg: Annotated[FiniteFloat, Flag(name="--turn-threshold", metavar="DEG")] = (
        Field(
            default=DEFAULT_TURN_THRESHOLD_DEG,
            gt=0.0,
            lt=90.0,
            description="the turn of the operator's shoulder line that turns the robot",
        )
    )
    crouch_threshold_m: Annotated[FiniteFloat, Flag(name="--crouch-threshold", metavar="M")] = (
        Field(
            default=DEFAULT_CROUCH_THRESHOLD_M,
            gt=0.0,
            le=1.5,
            description="how far the operator's neck drops for a crouch",
        )
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class GestureReading:
    """What the operator's stance says in one frame: -1, 0 or +1 per direction, and a crouch."""

    forward: int = 0
    """+1 stepped forwards (towards the camera), -1 backwards."""
    side: int = 0
    """+1 stepped to their left, -1 to their right."""
    turn: int = 0
    """+1 turned to their left (counter-clockwise seen from above), -1 to their right."""
    crouched: bool = False

    def __post_init__(self) -> None:
        for name in ("forward", "side", "turn"):
            if getattr(self, name) not in (-1, 0, 1):
                raise ValueError(f"{name} must be -1, 0 or 1")
        if self.forward and self.side:
            raise ValueError("a walking direction is forward/backward or sideways, not both")


class GestureReader:
    """Skeleton frames to `GestureReading`s against the calibration frame."""

    __slots__ = ("_config", "_crouched", "_forward0", "_left0", "_neck0", "_side", "_turn", "_walk")

    def __init__(self, config: GestureConfig | None = None) -> None:
        self._config = config or GestureConfig()
        self.reset()

    def reset(self) -> None:
        """A new run: the next valid frame is the calibration."""
        self._neck0: Vec3 | None = None
        self._left0: tuple[float, float] = (0.0, 1.0)
        self._forward0: tuple[float, float] = (1.0, 0.0)
        self._walk = 0
        self._side = 0
        self._turn = 0
        self._crouched = False

    def step(self, frame: SkeletonFrame) -> GestureReading | None:
        """The reading of one frame; None without a neck and both shoulders (or with shoulders
        one above the other: no heading)."""
        joints = frame.joints
        neck_c = joints.get("neck")
        left_c = joints.get("left_shoulder")
        right_c = joints.get("right_shoulder")
        if neck_c is None or left_c is None or right_c is None:
            return None
        line = sub(robot_aligned(left_c), robot_aligned(right_c))
        length = math.hypot(line[0], line[1])
        if length < DEGENERATE_SHOULDER_LINE_M:
            return None
        left = (line[0] / length, line[1] / length)
        neck = robot_aligned(neck_c)
        if self._neck0 is None:
            self._neck0 = neck
            self._left0 = left
            self._forward0 = (left[1], -left[0])  # u_LR0 × up, on the floor plane
        config = self._config
        shift = sub(neck, self._neck0)
        forward_m = shift[0] * self._forward0[0] + shift[1] * self._forward0[1]
        left_m = shift[0] * self._left0[0] + shift[1] * self._left0[1]
        drop_m = -shift[2]
        # The shoulder line's heading against the calibration's: + is counter-clockwise.
        cross = self._left0[0] * left[1] - self._left0[1] * left[0]
        dot = self._left0[0] * left[0] + self._left0[1] * left[1]
        turn_deg = math.degrees(math.atan2(cross, dot))

        step_m = config.step_threshold_m
        walk = _banded(self._walk, forward_m, step_m)
        side = _banded(self._side, left_m, step_m)
        if walk and side:  # one walking direction at a time: the larger shift wins
            if abs(forward_m) >= abs(left_m):
                side = 0
            else:
                walk = 0
        self._walk, self._side = walk, side
        self._turn = _banded(self._turn, turn_deg, config.turn_threshold_deg)
        crouch_m = config.crouch_threshold_m
        self._crouched = drop_m > (HYSTERESIS * crouch_m if self._crouched else crouch_m)
        return GestureReading(
            forward=self._walk, side=self._side, turn=self._turn, crouched=self._crouched
        )


def _banded(previous: int, reading: float, threshold: float) -> int:
    """-1, 0 or +1 for `reading` against ±`threshold`, with hysteresis on the side held."""
    if previous and reading * previous > HYSTERESIS * threshold:
        return previous
    if reading > threshold:
        return 1
    if reading < -threshold:
        return -1
    return 0
