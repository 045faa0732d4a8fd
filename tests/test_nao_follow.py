"""The NAO follows the operator, checked by its own kinematics (the kit's URDF in pybullet): its
upper arm (shoulder to elbow, the part its driven joints, ShoulderPitch and ShoulderRoll, set
alone) points along the operator's, and its elbow bends as far; mirrored (`--mirror`), its
right arm follows the operator's left reflected through the XZ plane, and the walk's turn and
sideways step change direction."""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence

import numpy as np
import pytest

from lpc.bullet import pybullet
from nao_client.profile import load_nao_profile
from protocol import Mode
from teleop_server.filters.value_filter import FilterSettings
from teleop_server.nao.arms import ArmRetargeter
from teleop_server.nao.pipeline import NaoPipeline
from teleop_server.skeleton import mirrored_frame
from tests.arm_fk import angle_deg
from tests.test_nao_arms import DOWN, FORWARD, LEFT, frame

MIRROR = np.array([1.0, -1.0, 1.0])
EXACT_DEG = 1e-4
"""pybullet keeps link orientations in single precision."""
UP = (0.0, 0.0, 1.0)
FORWARD_UP = tuple(np.array((1.0, 0.0, 1.0)) / math.sqrt(2.0))
FORWARD_LEFT = tuple(np.array((1.0, 1.0, 0.0)) / math.sqrt(2.0))
ARMS = {"left": ("LShoulderPitch", "LShoulderRoll", "LElbowRoll", "LBicep"),
        "right": ("RShoulderPitch", "RShoulderRoll", "RElbowRoll", "RBicep")}  # fmt: skip


class Nao:
    """The kit's NAO in a pybullet DIRECT client, its base at the origin facing +x."""

    def __init__(self) -> None:
        self.client = pybullet.connect(pybullet.DIRECT)
        urdf = load_nao_profile().urdf
        self.body = pybullet.loadURDF(str(urdf), physicsClientId=self.client)
        self.index = {}
        for j in range(pybullet.getNumJoints(self.body, physicsClientId=self.client)):
            info = pybullet.getJointInfo(self.body, j, physicsClientId=self.client)
            self.index[info[1].decode()] = j
            self.index[info[12].decode()] = j  # the child link's name: the same index

    def upper_arm(self, side: str, values: Sequence[float]) -> np.ndarray:
        """The bicep's x axis (shoulder to elbow) in the base frame for the arm's values."""
        pitch, roll, elbow = ARMS[side][:3]
        v = values[:3] if side == "left" else values[3:]
        for name, value in zip((pitch, roll, elbow), v, strict=True):
            pybullet.resetJointState(self.body, self.index[name], value,
                                     physicsClientId=self.client)  # fmt: skip
        state = pybullet.getLinkState(self.body, self.index[ARMS[side][3]],
                                      computeForwardKinematics=True,
                                      physicsClientId=self.client)  # fmt: skip
        base = pybullet.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        to_base = np.array(pybullet.getMatrixFromQuaternion(base[1])).reshape(3, 3)
        link = np.array(pybullet.getMatrixFromQuaternion(state[5])).reshape(3, 3)
        return to_base.T @ link[:, 0]

    def close(self) -> None:
        pybullet.disconnect(physicsClientId=self.client)


@pytest.fixture(scope="module")
def nao() -> Iterator[Nao]:
    robot = Nao()
    yield robot
    robot.close()


POSES = [
    ("hanging", DOWN, DOWN),
    ("forward", FORWARD, FORWARD),
    ("out to the side", LEFT, LEFT),
    ("raised forward 45°", FORWARD_UP, FORWARD_UP),
    ("forward and left", FORWARD_LEFT, FORWARD),
    ("upper arm down, forearm forward", DOWN, FORWARD),
]


@pytest.mark.parametrize(("name", "upper", "fore"), POSES, ids=[p[0] for p in POSES])
def test_the_upper_arm_points_along_the_operators_and_the_elbow_bends_as_far(
    nao: Nao, name: str, upper: Sequence[float], fore: Sequence[float]
) -> None:
    """The left arm in the pose, the right arm its mirror image: by NAO's own URDF, each upper
    arm points along the operator's, and the elbow's bend is the operator's."""
    right = (tuple(np.multiply(upper, MIRROR)), tuple(np.multiply(fore, MIRROR)))
    values = ArmRetargeter().step(frame((upper, fore), right))
    assert values is not None
    assert angle_deg(nao.upper_arm("left", values), upper) < EXACT_DEG, name
    assert angle_deg(nao.upper_arm("right", values), right[0]) < EXACT_DEG, name
    bend = angle_deg(upper, fore)
    assert abs(math.degrees(values[2])) == pytest.approx(bend, abs=1e-6)
    assert abs(math.degrees(values[5])) == pytest.approx(bend, abs=1e-6)


def _arms(mirror: bool, left: tuple[Sequence[float], Sequence[float]]) -> tuple[float, ...]:
    pipeline = NaoPipeline(filter=FilterSettings(kind="none"), mirror=mirror, say=lambda _: None)
    packets = pipeline.packets(frame(left, (DOWN, DOWN)))
    arm = [values for mode, values in packets if mode is Mode.ARM_ANGLES]
    assert len(arm) == 1
    return arm[0]


@pytest.mark.parametrize(("upper", "fore"), [(LEFT, LEFT), (FORWARD_LEFT, FORWARD), (UP, UP)])
def test_mirrored_the_naos_right_arm_follows_the_operators_left_reflected(
    nao: Nao, upper: Sequence[float], fore: Sequence[float]
) -> None:
    """The operator's left arm raised or out, the right one hanging: same heading, NAO's left
    arm follows it; mirrored, NAO's right arm follows it reflected (its rolls negated, the arms
    swapped) and NAO's left arm hangs."""
    same = _arms(False, (upper, fore))
    mirror = _arms(True, (upper, fore))
    assert angle_deg(nao.upper_arm("left", same), upper) < EXACT_DEG
    assert angle_deg(nao.upper_arm("right", mirror), np.multiply(upper, MIRROR)) < EXACT_DEG
    assert mirror[3:] == pytest.approx((same[0], -same[1], -same[2]), abs=1e-12)
    assert mirror[:3] == pytest.approx((same[3], -same[4], -same[5]), abs=1e-12)
    assert angle_deg(nao.upper_arm("left", mirror), DOWN) < EXACT_DEG


def test_a_mirrored_frame_swaps_the_sides_and_reflects_the_points() -> None:
    original = frame((LEFT, FORWARD), (DOWN, DOWN))
    mirror = mirrored_frame(original)
    for name, point in original.joints.items():
        other = name.replace("left", "@").replace("right", "left").replace("@", "right")
        assert mirror.joints[other] == pytest.approx(point * (-1.0, 1.0, 1.0))
    assert mirrored_frame(mirror).joints.keys() == original.joints.keys()
