"""Step 2 of a tick (SPEC section 6): a valid packet becomes a joint target.

In this order: a ``j`` packet's values are joint angles (radians); an ``i`` packet's pose (mm, ZYZ
degrees) goes through the inverse kinematics, the solution nearest the current command within
the joint limits; then the modality turns the values into the target (``ModalityMachine``); then
the limits policy clamps it to the joint limits (``clamp_to_limits``). The limits come last so
that a relative or additive target, which is only known once added, is checked too.

Accounting: a pose with no solution within the limits returns False and is counted in
``ik_unreachable`` (the loop reports it as ``rejected``; the last target is kept); a clamped target
is still applied and counted in ``clamped``. The inverse kinematics of a relative or additive
``i`` packet is not defined (a pose is not added joint-wise): such packets are unreachable too.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from c5g_client.kinematics import inverse_nearest, pose_from_cartesian_values
from c5g_client.limits import clamp_to_limits
from c5g_client.modality import Modality, ModalityMachine
from c5g_client.profile import RobotProfile
from protocol import Mode, Packet

FloatArray = npt.NDArray[np.float64]


class JointTargetStage:
    """IK, modality and limits for the loop; `compute` allocates only the IK's small arrays."""

    __slots__ = ("_joint_values", "_machine", "_modality", "_profile", "clamped", "ik_unreachable")

    def __init__(self, profile: RobotProfile, modality: Modality) -> None:
        self._profile = profile
        self._modality = modality
        self._machine = ModalityMachine()
        self._joint_values = np.zeros(6)
        self.ik_unreachable = 0
        self.clamped = 0

    @property
    def listening(self) -> bool:
        return self._machine.modality is Modality.CRCOPEN_LISTEN

    @property
    def modality_name(self) -> str:
        return str(self._machine.modality)

    def enter(self, held_position_rad: FloatArray) -> None:
        """Enter the configured modality from LISTEN, holding the measured position."""
        if self._modality is not Modality.CRCOPEN_LISTEN:
            self._machine.enter(self._modality, held_position_rad)

    def compute(
        self,
        packet: Packet,
        current_target_rad: FloatArray,
        current_cmd_rad: FloatArray,
        out: FloatArray,
    ) -> bool:
        values: FloatArray | tuple[float, ...] = packet.values
        if packet.mode is Mode.CARTESIAN:
            if self._machine.modality is not Modality.CRCOPEN_POS_ABSOLUTE:
                self.ik_unreachable += 1
                return False
            position_m, rotation = pose_from_cartesian_values(packet.values)
            solution = inverse_nearest(
                position_m, rotation, current_cmd_rad, self._profile, out=self._joint_values
            )
            if solution is None:
                self.ik_unreachable += 1
                return False
            values = solution
        if not self._machine.target(values, current_target_rad, out):
            return False
        if clamp_to_limits(out, self._profile, out):
            self.clamped += 1
        return True
