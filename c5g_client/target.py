"""Step 2 of a tick (SPEC section 6): a valid packet becomes a joint target.

In this order: a ``j`` packet's values are joint angles (radians); an ``i`` packet's pose (mm, ZYZ
degrees) goes through the inverse kinematics (`comau_description.kinematics.reach`): the solution
nearest the current command within the joint limits, continuous through the wrist and shoulder
singularities, and for a pose out of reach the nearest reachable one (the position brought back
inside the workspace along the line to the shoulder, the orientation kept as far as it can be); then
the modality turns the values into the target (``ModalityMachine``); then the limits policy
clamps it to the joint limits (``clamp_to_limits``). The limits come last so that a relative or
additive target, which is only known once added, is checked too.

Accounting: a clamped target is applied and counted in ``clamped``, and so is a pose brought back
to the workspace; of those, ``brought_back`` counts the poses, ``brought_back_by_mm`` how far
their flange was brought back (`BROUGHT_BACK_EDGES_MM`: under 1 mm is the edge's own margin, 1-10
mm a graze, beyond that the operator out of reach) and ``brought_back_max_mm`` the furthest. The
inverse kinematics of a relative or additive ``i`` packet is not defined (a pose is not added
joint-wise): such packets return False and are counted in ``ik_unreachable`` (the loop reports
them as ``rejected``; the last target is kept).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from c5g_client.limits import clamp_to_limits
from c5g_client.modality import Modality, ModalityMachine
from c5g_client.profile import RobotProfile
from comau_description.kinematics.reach import nearest_reachable_values
from protocol import Mode, Packet

FloatArray = npt.NDArray[np.float64]

BROUGHT_BACK_EDGES_MM = (1.0, 10.0, 100.0, 1000.0)
"""The bins of ``brought_back_by_mm``: below 1 mm, 1-10, 10-100, 100-1000, 1000 mm and more."""
BROUGHT_BACK_LABELS = ("<1", "1-10", "10-100", "100-1000", ">=1000")


# Looked up once: an enum member's lookup through its class costs about 1,000 instructions in
# CPython 3.11, and compute runs on every packet.
_LISTEN = Modality.CRCOPEN_LISTEN
_ABSOLUTE = Modality.CRCOPEN_POS_ABSOLUTE
_CARTESIAN = Mode.CARTESIAN


class JointTargetStage:
    """IK, modality and limits for the loop; `compute` allocates only the IK's small arrays."""

    __slots__ = (
        "_joint_values",
        "_machine",
        "_modality",
        "_profile",
        "brought_back",
        "brought_back_by_mm",
        "brought_back_max_mm",
        "clamped",
        "ik_unreachable",
    )

    def __init__(self, profile: RobotProfile, modality: Modality) -> None:
        self._profile = profile
        self._modality = modality
        self._machine = ModalityMachine()
        self._joint_values = np.zeros(6)
        self.ik_unreachable = 0
        self.clamped = 0
        self.brought_back = 0
        self.brought_back_by_mm = [0] * (len(BROUGHT_BACK_EDGES_MM) + 1)
        self.brought_back_max_mm = 0.0

    @property
    def listening(self) -> bool:
        return self._machine.modality is _LISTEN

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
        brought_back_m = 0.0
        if packet.mode is _CARTESIAN:
            if self._machine.modality is not _ABSOLUTE:
                self.ik_unreachable += 1
                return False
            values = self._joint_values
            brought_back_m = nearest_reachable_values(
                packet.values, current_cmd_rad, self._profile, values
            )
            if brought_back_m != brought_back_m:  # nan: no solution (a non-finite value)
                self.ik_unreachable += 1
                return False
        if not self._machine.target(values, current_target_rad, out):
            return False
        limited = clamp_to_limits(out, self._profile, out)
        if brought_back_m > 0.0:
            self._count_brought_back(brought_back_m * 1e3)
        if limited or brought_back_m > 0.0:
            self.clamped += 1
        return True

    def _count_brought_back(self, distance_mm: float) -> None:
        """A pose brought back to the workspace: its bin and the furthest (no allocation)."""
        self.brought_back += 1
        edges = BROUGHT_BACK_EDGES_MM
        index = 0
        while index < len(edges) and distance_mm >= edges[index]:
            index += 1
        self.brought_back_by_mm[index] += 1
        if distance_mm > self.brought_back_max_mm:
            self.brought_back_max_mm = distance_mm

    def report_section(self) -> dict[str, object]:
        """The report's ``ik_brought_back`` section: how far the poses brought back to the
        workspace were moved (counts by distance in mm, and the furthest)."""
        return {
            "poses": self.brought_back,
            "count_by_mm": dict(zip(BROUGHT_BACK_LABELS, self.brought_back_by_mm, strict=True)),
            "max_mm": self.brought_back_max_mm,
        }
