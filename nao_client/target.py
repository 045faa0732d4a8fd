"""Step 2 of a NAO tick: a valid packet becomes the arms' target or the walk command.

- ``a``: the six values are ``[LShoulderPitch, LShoulderRoll, LElbowRoll, RShoulderPitch,
  RShoulderRoll, RElbowRoll]`` (radians), clamped into NAO's limits from its URDF (counted
  ``clamped``; the packet is still ``applied``);
- ``w``: ``[vx, vy, omega, posture, 0, 0]`` goes to the robot (`NaoSim.set_walk`); the arms'
  target stays as it is. A `w` packet whose posture is not 0 or 1, whose unused values are not 0
  or whose speeds are beyond `MAX_WALK_M_S` / `MAX_TURN_RAD_S` is not a command NAO can obey: it
  is ``rejected`` (counted ``walk_rejected``; the last command stays in force).

NAO has no C5G modality: the stage is never listening and applies packets from the first one.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
import numpy.typing as npt

from nao_client.profile import NaoProfile
from protocol import Mode, Packet

FloatArray = npt.NDArray[np.float64]

MAX_WALK_M_S = 0.5
"""Beyond NAO's walk by a wide margin (it tops out near 0.1 m/s): a value past it is an error."""
MAX_TURN_RAD_S = 2.0
MODALITY_NAME = "NAO"


class WalkTarget(Protocol):
    def set_walk(
        self, vx_m_s: float, vy_m_s: float, omega_rad_s: float, standing: bool
    ) -> None: ...


class NaoTargetStage:
    """The `TargetStage` of the LPC's loop for NAO's `a` and `w` packets."""

    __slots__ = ("_lower", "_robot", "_upper", "clamped", "ik_unreachable", "walk_rejected")

    def __init__(self, profile: NaoProfile, robot: WalkTarget) -> None:
        self._lower, self._upper = profile.arm_limits_rad()
        self._robot = robot
        self.clamped = 0
        self.ik_unreachable = 0
        """Always 0: NAO's packets need no inverse kinematics (the report's key stays)."""
        self.walk_rejected = 0

    @property
    def listening(self) -> bool:
        return False

    @property
    def modality_name(self) -> str:
        return MODALITY_NAME

    def enter(self, held_position_rad: FloatArray) -> None:
        """Nothing to enter: NAO takes targets from the first packet."""

    def compute(
        self,
        packet: Packet,
        current_target_rad: FloatArray,
        current_cmd_rad: FloatArray,
        out: FloatArray,
    ) -> bool:
        values = packet.values
        if packet.mode is Mode.ARM_ANGLES:
            out[:] = values
            if np.any(out < self._lower) or np.any(out > self._upper):
                np.clip(out, self._lower, self._upper, out=out)
                self.clamped += 1
            return True
        vx, vy, omega, posture, unused_a, unused_b = values
        if (
            posture not in (0.0, 1.0)
            or unused_a != 0.0
            or unused_b != 0.0
            or abs(vx) > MAX_WALK_M_S
            or abs(vy) > MAX_WALK_M_S
            or abs(omega) > MAX_TURN_RAD_S
        ):
            self.walk_rejected += 1
            return False
        self._robot.set_walk(vx, vy, omega, posture == 1.0)
        out[:] = current_target_rad
        return True
