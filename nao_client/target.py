"""Step 2 of a NAO tick: a valid packet becomes the arms' target or the walk command.

- ``a``: the six values are the arm angles of ``protocol.layouts.ARM_VALUE_NAMES`` (radians),
  clamped into NAO's limits from its URDF (counted ``clamped``; the packet is still
  ``applied``);
- ``w``: the ``protocol.layouts.WalkCommand`` of its values goes to the robot
  (`NaoSim.set_walk`); the arms' target stays as it is. A `w` packet whose posture is not 0 or 1,
  whose unused values are not 0 or whose speeds are beyond the layout's limits is not a command
  NAO can obey: it is ``rejected`` (counted ``walk_rejected``; the last command stays in force).

NAO has no C5G modality: the stage is never listening and applies packets from the first one.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
import numpy.typing as npt

from nao_client.profile import NaoProfile
from protocol import InvalidValuesError, Mode, Packet, WalkCommand

FloatArray = npt.NDArray[np.float64]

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
        try:
            walk = WalkCommand.from_values(values)
        except InvalidValuesError:
            self.walk_rejected += 1
            return False
        self._robot.set_walk(walk.vx_m_s, walk.vy_m_s, walk.omega_rad_s, walk.standing)
        out[:] = current_target_rad
        return True
