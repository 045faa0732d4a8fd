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
import operator
import struct
from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from c5g_client.errors import ModalityError

FloatArray = npt.NDArray[np.float64]
JOINT_COUNT = 6
# One joint vector into a float64 array from Python floats: cheaper than numpy's element or slice
# assignment from a tuple, which it does on every packet (docs/tick.md).
_PACK_JOINTS: Callable[..., None] = struct.Struct(f"{JOINT_COUNT}d").pack_into
_ADD = operator.add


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


# Looked up once: an enum member's lookup through its class costs about 1,000 instructions in
# CPython 3.11, and target() runs on every packet.
_ABSOLUTE = Modality.CRCOPEN_POS_ABSOLUTE
_RELATIVE = Modality.CRCOPEN_POS_RELATIVE
_ADDITIVE = Modality.CRCOPEN_POS_ADDITIVE


class ModalityMachine:
    """The modality state and the target arithmetic; ``target()`` allocates nothing."""

    __slots__ = ("_held", "_held_list", "_modality")

    def __init__(self) -> None:
        self._modality = Modality.CRCOPEN_LISTEN
        self._held = np.zeros(JOINT_COUNT, dtype=np.float64)
        self._held_list = [0.0] * JOINT_COUNT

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
        self._held_list = self._held.tolist()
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
        if modality is _ABSOLUTE:
            if isinstance(values, np.ndarray):
                out[:] = values
            else:
                _PACK_JOINTS(out, 0, *values)
        elif modality is _RELATIVE:
            _PACK_JOINTS(out, 0, *map(_ADD, self._held_list, values))
        elif modality is _ADDITIVE:
            _PACK_JOINTS(out, 0, *map(_ADD, current_target.tolist(), values))
        else:
            return False
        return True
