"""The C5G Open position modalities and their state machine (thesis 3.1.1, SPEC section 6 step 3).

The controller starts in ``CRCOPEN_LISTEN``. A position modality can be entered only from LISTEN
(the C5G makes every switch pass through it); ``to_listen()`` always returns there.

How a packet's six values become the joint target, per modality:

- ``CRCOPEN_LISTEN``: received but not applied (the loop counts the packet ``ignored``);
- ``CRCOPEN_POS_ABSOLUTE``: the values are the target as they are;
- ``CRCOPEN_POS_RELATIVE``: the values are added to the position held when the modality was entered;
- ``CRCOPEN_POS_ADDITIVE``: the values are added to the current target (each packet moves it on).
"""

from __future__ import annotations

import enum

import numpy as np
import numpy.typing as npt

from c5g_client.errors import ModalityError

FloatArray = npt.NDArray[np.float64]
JOINT_COUNT = 6


class Modality(enum.StrEnum):
    """The C5G Open modalities the client implements (names as Comau's ``crcopen`` API)."""

    CRCOPEN_LISTEN = "CRCOPEN_LISTEN"
    """Default modality: the robot is held; every switch passes through it."""
    CRCOPEN_POS_ABSOLUTE = "CRCOPEN_POS_ABSOLUTE"
    """Absolute joint position targets."""
    CRCOPEN_POS_RELATIVE = "CRCOPEN_POS_RELATIVE"
    """Targets relative to the position held when the modality was entered."""
    CRCOPEN_POS_ADDITIVE = "CRCOPEN_POS_ADDITIVE"
    """Each packet's values are added to the current target."""


class ModalityMachine:
    """The modality state and the target arithmetic; ``target()`` allocates nothing."""

    __slots__ = ("_held", "_modality")

    def __init__(self) -> None:
        self._modality = Modality.CRCOPEN_LISTEN
        self._held = np.zeros(JOINT_COUNT, dtype=np.float64)

    @property
    def modality(self) -> Modality:
        return self._modality

    @property
    def held_position(self) -> FloatArray:
        """The position held when the current modality was entered (a copy)."""
        return self._held.copy()

    def enter(self, modality: Modality | str, held_position: FloatArray) -> None:
        """Enter a position modality from LISTEN; ``held_position`` is the robot's position now."""
        try:
            wanted = Modality(modality)
        except ValueError as exc:
            raise ModalityError(f"unknown modality {modality!r}") from exc
        if wanted is Modality.CRCOPEN_LISTEN:
            self.to_listen()
            return
        if self._modality is not Modality.CRCOPEN_LISTEN:
            raise ModalityError(
                f"cannot enter {wanted} from {self._modality}: only from CRCOPEN_LISTEN"
            )
        held = np.asarray(held_position, dtype=np.float64)
        if held.shape != (JOINT_COUNT,) or not np.isfinite(held).all():
            raise ModalityError(f"held position must be 6 finite values, got {held_position!r}")
        self._held[:] = held
        self._modality = wanted

    def to_listen(self) -> None:
        """Back to LISTEN (always allowed): targets are no longer applied."""
        self._modality = Modality.CRCOPEN_LISTEN

    def target(
        self,
        values: FloatArray | tuple[float, ...],
        current_target: FloatArray,
        out: FloatArray,
    ) -> bool:
        """Write the joint target for ``values`` to ``out``; False in LISTEN (not applied).

        ``current_target`` is the target in force before this packet (used by ADDITIVE). ``out`` may
        be the same array as ``current_target``. Nothing is written when False is returned.
        """
        modality = self._modality
        if modality is Modality.CRCOPEN_POS_ABSOLUTE:
            for joint in range(JOINT_COUNT):
                out[joint] = values[joint]
        elif modality is Modality.CRCOPEN_POS_RELATIVE:
            held = self._held
            for joint in range(JOINT_COUNT):
                out[joint] = held[joint] + values[joint]
        elif modality is Modality.CRCOPEN_POS_ADDITIVE:
            for joint in range(JOINT_COUNT):
                out[joint] = current_target[joint] + values[joint]
        else:
            return False
        return True
