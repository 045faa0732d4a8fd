"""Properties of the retargeter over arbitrary valid skeletons (hypothesis).

Whatever the operator does, every output value is finite and inside the range its formula gives:
q1 = atan2 in [-pi, pi]; q2 = pi/2 - acos in [-pi/2, pi/2]; q3 = q2 - pi/2 - phi' in
[-3pi/2, pi/2] (phi' in [-pi/2, pi/2]; not wrapped, see `teleop_server.comau.retarget`); the thesis
wrist's q4 = ±asin in [-pi/2, pi/2] and q5 = ±acos in [-pi, pi]; the continuous wrist's inside
joints 4 and 5's limits (±210°, ±130°); q6 = 0. Coordinates are drawn partly from a small grid
so that coincident points (degenerate vectors) come up often.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from teleop_server.comau.retarget import RetargetConfig, Retargeter
from teleop_server.skeleton import JOINT_NAMES, SkeletonFrame

coordinate = st.one_of(
    st.sampled_from([-1.0, -0.2, 0.0, 0.2, 1.0]),
    st.floats(min_value=-3.0, max_value=3.0, allow_nan=False, allow_infinity=False),
)
point = st.tuples(coordinate, coordinate, coordinate)
REQUIRED = ("neck", "left_shoulder", "right_shoulder", "left_hand", "right_hand")
OPTIONAL = tuple(name for name in JOINT_NAMES if name not in REQUIRED)


@st.composite
def valid_frames(draw: st.DrawFn) -> SkeletonFrame:
    joints = {name: draw(point) for name in REQUIRED}
    for name in OPTIONAL:
        if draw(st.booleans()):
            joints[name] = draw(point)
    clouds = {}
    if draw(st.booleans()):
        clouds["left"] = np.asarray(draw(st.lists(point, min_size=0, max_size=6))).reshape(-1, 3)
    if draw(st.booleans()):
        clouds["right"] = np.asarray(draw(st.lists(point, min_size=0, max_size=6))).reshape(-1, 3)
    return SkeletonFrame(t_s=0.0, joints=joints, hand_points=clouds)


ARMS: tuple[Literal["left", "right"], ...] = ("left", "right")
WRISTS: tuple[Literal["continuous", "thesis"], ...] = ("continuous", "thesis")
ARM_RANGES = ((-math.pi, math.pi), (-math.pi / 2, math.pi / 2), (-3 * math.pi / 2, math.pi / 2))
WRIST_RANGES = {
    "thesis": ((-math.pi / 2, math.pi / 2), (-math.pi, math.pi)),
    "continuous": (
        (-math.radians(210), math.radians(210)),
        (-math.radians(130), math.radians(130)),
    ),
}


@settings(max_examples=120, deadline=None)
@given(
    st.lists(valid_frames(), min_size=1, max_size=5), st.sampled_from(ARMS), st.sampled_from(WRISTS)
)
def test_joint_outputs_are_finite_and_in_their_ranges(
    frames: list[SkeletonFrame],
    arm: Literal["left", "right"],
    wrist: Literal["continuous", "thesis"],
) -> None:
    retargeter = Retargeter(RetargetConfig(mode="joints", arm=arm, wrist=wrist))
    ranges = (*ARM_RANGES, *WRIST_RANGES[wrist], (0.0, 0.0))
    for frame in frames:
        q = retargeter.step(frame)
        assert q is not None and len(q) == 6
        for value, (low, high) in zip(q, ranges, strict=True):
            assert math.isfinite(value)
            assert low <= value <= high


@settings(max_examples=50, deadline=None)
@given(st.lists(valid_frames(), min_size=1, max_size=3))
def test_ik_outputs_are_finite_and_keep_the_fixed_orientation(frames: list[SkeletonFrame]) -> None:
    retargeter = Retargeter(RetargetConfig(mode="ik"))
    for frame in frames:
        target = retargeter.step(frame)
        assert target is not None
        assert all(math.isfinite(value) for value in target)
        assert target[3:] == (0.0, 135.0, 0.0)
