"""The LPC's state stream and the observers' override message, sans-IO.

The client streams one state message per ``--state-rate-hz`` period to every observer; an
observer may send override messages back. Both are fixed binary layouts, little-endian, no
padding, with a version byte first; the version gives the layout, so the length. A reader that
meets a version it does not know cannot know the message's length, so the framing is lost and
the connection must be dropped.

State message version 1, 235 bytes (``STATE_FORMAT``), a robot bolted to the world (the Comau)::

    offset size type         field
         0    1 uint8        version (1)
         1    1 uint8        modality: 0 LISTEN, 1 ABSOLUTE, 2 RELATIVE, 3 ADDITIVE,
                             255 NONE (the robot has no C5G modality: the NAO)
         2    1 uint8        flags: bit 0 holding, bit 1 faulted, bit 2 link up
         3    8 uint64       tick index (0 for the first tick of the run)
        11    8 uint64       release time of the tick, monotonic ns
        19    8 uint64       seq of the applied target (0 before any)
        27    8 uint64       deadline misses so far
        35    8 float64      override in force, percent 0..100
        43   48 6 x float64  measured joints, rad
        91   48 6 x float64  commanded joints, rad
       139   48 6 x float64  commanded joint velocities, rad/s
       187   48 6 x float64  applied target, rad

State message version 2, 260 bytes (``STATE_V2_FORMAT``), a robot with a floating base that walks
(the NAO): version 1's fields (the version byte 2), then where the robot is (`FloorPose`)::

       235    8 float64      floor point x, m (the world's floor plane; the run starts at 0, 0)
       243    8 float64      floor point y, m
       251    8 float64      heading (yaw), rad
       259    1 uint8        posture commanded: an index into the robot's postures
                             (the NAO: 0 crouch, 1 stand)

A client sends one version for its whole run: 1 for a robot without a floating base (the Comau's
stream is byte for byte what it was before version 2), 2 with one. `state_reader` reads both.

Override message, 17 bytes (``OVERRIDE_FORMAT``)::

    offset size type     field
         0    1 uint8    version (1)
         1    8 uint64   seq: increases by at least one per message of a connection
         9    8 float64  override, percent 0..100

Errors: ``StateStreamError`` and its subclasses, in ``protocol.errors`` (the tree is drawn in
the package docstring): ``MessageSizeError`` (decode given other than one message's bytes),
``InvalidMessageError`` (well framed, a bad field: skippable) and ``UnknownVersionError`` (also a
``FramingError``: drop the link).
"""

from __future__ import annotations

import enum
import math
import struct
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

# Re-exported: a reader catches them beside the codec (``from protocol.state import ...``).
from protocol.errors import InvalidMessageError as InvalidMessageError
from protocol.errors import MessageSizeError as MessageSizeError
from protocol.errors import UnknownVersionError as UnknownVersionError

# Re-exported: the reader of both message kinds (`protocol.message_reader`).
from protocol.message_reader import MessageReader as MessageReader

STATE_VERSION = 1
STATE_V2_VERSION = 2
"""The state message of a robot with a floating base: version 1's fields, then `FloorPose`."""
OVERRIDE_VERSION = 1
JOINT_COUNT = 6
STATE_FORMAT = "<BBBQQQQd6d6d6d6d"
STATE_STRUCT = struct.Struct(STATE_FORMAT)
STATE_SIZE = 235
FLOOR_FORMAT = "<dddB"
FLOOR_STRUCT = struct.Struct(FLOOR_FORMAT)
STATE_V2_FORMAT = STATE_FORMAT + FLOOR_FORMAT[1:]
STATE_V2_STRUCT = struct.Struct(STATE_V2_FORMAT)
STATE_V2_SIZE = 260
STATE_SIZES = {STATE_VERSION: STATE_SIZE, STATE_V2_VERSION: STATE_V2_SIZE}
"""The state message's length by its version byte."""
OVERRIDE_FORMAT = "<BQd"
OVERRIDE_STRUCT = struct.Struct(OVERRIDE_FORMAT)
OVERRIDE_SIZE = 17
UINT64_MAX = 2**64 - 1
# Where the four joint vectors start: after the 35-byte header and the override double.
STATE_ARRAYS_OFFSET = 43
_HEADER_STRUCT = struct.Struct("<BBBQQQQd")

FLAG_HOLDING = 0x01
FLAG_FAULTED = 0x02
FLAG_LINK_UP = 0x04
_KNOWN_FLAGS = FLAG_HOLDING | FLAG_FAULTED | FLAG_LINK_UP

if (  # pragma: no cover
    STATE_STRUCT.size != STATE_SIZE
    or STATE_V2_STRUCT.size != STATE_V2_SIZE
    or OVERRIDE_STRUCT.size != OVERRIDE_SIZE
):
    raise ImportError("state stream layouts do not have their documented sizes")
if _HEADER_STRUCT.size != STATE_ARRAYS_OFFSET:  # pragma: no cover
    raise ImportError("state header size and array offset disagree")


class StateModality(enum.IntEnum):
    """The modality byte; names as the client's ``Modality`` (the C5G's), and ``NONE``."""

    CRCOPEN_LISTEN = 0
    CRCOPEN_POS_ABSOLUTE = 1
    CRCOPEN_POS_RELATIVE = 2
    CRCOPEN_POS_ADDITIVE = 3
    NONE = 255
    """The robot has no C5G modality (the NAO takes targets from its first packet): neither
    listening nor in a position modality."""


def _joints(name: str, raw: Sequence[float]) -> tuple[float, ...]:
    values = tuple(float(x) for x in raw)
    if len(values) != JOINT_COUNT:
        raise InvalidMessageError(f"{name} has {len(values)} values, not {JOINT_COUNT}")
    for index, value in enumerate(values):
        if not math.isfinite(value):
            raise InvalidMessageError(f"{name}[{index}] is {value!r}")
    return values


def _uint64(name: str, value: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= UINT64_MAX:
        raise InvalidMessageError(f"{name} must be an int in 0 … 2**64-1, got {value!r}")


def _percent(value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InvalidMessageError(f"override must be a number, got {type(value).__name__}")
    pct = float(value)
    if not 0.0 <= pct <= 100.0:  # also refuses NaN
        raise InvalidMessageError(f"override {pct!r} % is outside 0 … 100")
    return pct


@dataclass(frozen=True, slots=True, kw_only=True)
class FloorPose:
    """Where a robot with a floating base is (state message version 2): the floor point under it,
    its heading and the posture commanded."""

    x_m: float
    y_m: float
    yaw_rad: float
    posture: int = 0

    def __post_init__(self) -> None:
        for name in ("x_m", "y_m", "yaw_rad"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise InvalidMessageError(f"{name} must be a number, got {value!r}")
            if not math.isfinite(value):
                raise InvalidMessageError(f"{name} is {value!r}")
            object.__setattr__(self, name, float(value))
        posture = self.posture
        if isinstance(posture, bool) or not isinstance(posture, int) or not 0 <= posture <= 255:
            raise InvalidMessageError(f"posture must be an int in 0 … 255, got {posture!r}")


@dataclass(frozen=True, slots=True, kw_only=True)
class StateMessage:
    """One tick's state as an observer sees it; validated on construction."""

    tick: int
    release_ns: int
    seq: int
    modality: StateModality
    holding: bool
    faulted: bool
    link_up: bool
    override_pct: float
    deadline_misses: int
    measured_rad: tuple[float, ...]
    commanded_rad: tuple[float, ...]
    velocity_rad_s: tuple[float, ...]
    target_rad: tuple[float, ...]
    floor: FloorPose | None = None
    """Where the robot is, for a robot with a floating base (version 2); None: version 1."""

    def __post_init__(self) -> None:
        if self.floor is not None and not isinstance(self.floor, FloorPose):
            raise InvalidMessageError(f"floor must be a FloorPose, got {self.floor!r}")
        for name in ("tick", "release_ns", "seq", "deadline_misses"):
            _uint64(name, getattr(self, name))
        try:
            object.__setattr__(self, "modality", StateModality(self.modality))
        except ValueError as exc:
            raise InvalidMessageError(f"unknown modality code {self.modality!r}") from exc
        object.__setattr__(self, "override_pct", _percent(self.override_pct))
        for name in ("measured_rad", "commanded_rad", "velocity_rad_s", "target_rad"):
            object.__setattr__(self, name, _joints(name, getattr(self, name)))

    @property
    def version(self) -> int:
        """The version this message is sent in (2 with a floor pose)."""
        return STATE_VERSION if self.floor is None else STATE_V2_VERSION

    @property
    def flags(self) -> int:
        return (
            (FLAG_HOLDING if self.holding else 0)
            | (FLAG_FAULTED if self.faulted else 0)
            | (FLAG_LINK_UP if self.link_up else 0)
        )


@dataclass(frozen=True, slots=True, kw_only=True)
class OverrideMessage:
    """A speed override an observer asks for: percent 0..100, and its sequence number."""

    seq: int
    override_pct: float

    def __post_init__(self) -> None:
        _uint64("seq", self.seq)
        object.__setattr__(self, "override_pct", _percent(self.override_pct))


def encode_state(message: StateMessage) -> bytes:
    """The bytes of `message`: 235 (version 1), or 260 with a floor pose (version 2)."""
    m = message
    data = STATE_STRUCT.pack(
        m.version, int(m.modality), m.flags, m.tick, m.release_ns, m.seq,
        m.deadline_misses, m.override_pct,
        *m.measured_rad, *m.commanded_rad, *m.velocity_rad_s, *m.target_rad,
    )  # fmt: skip
    if m.floor is None:
        return data
    f = m.floor
    return data + FLOOR_STRUCT.pack(f.x_m, f.y_m, f.yaw_rad, f.posture)


def _check_version(version: int, known: int, what: str) -> None:
    if version != known:
        raise UnknownVersionError(
            f"{what} version {version} is not {known}: framing lost", version=version
        )


def _exact(data: bytes | bytearray | memoryview, size: int, what: str) -> None:
    if len(data) != size:
        raise MessageSizeError(f"a {what} message is {size} bytes, got {len(data)}")


def _state_size(version: int) -> int:
    size = STATE_SIZES.get(version)
    if size is None:
        known = " or ".join(str(v) for v in STATE_SIZES)
        raise UnknownVersionError(
            f"state version {version} is not {known}: framing lost", version=version
        )
    return size


def decode_state(data: bytes | bytearray | memoryview) -> StateMessage:
    """Exactly one state message from exactly its bytes (235 for version 1, 260 for version 2);
    anything wrong is a StateStreamError."""
    if not len(data):
        raise MessageSizeError("a state message is 235 or 260 bytes, got 0")
    size = _state_size(data[0])
    _exact(data, size, f"version {data[0]} state")
    return _decode_state_at(data, 0)


def _decode_state_at(data: bytes | bytearray | memoryview, offset: int) -> StateMessage:
    version = data[offset]
    _state_size(version)
    fields = STATE_STRUCT.unpack_from(data, offset)
    flags = fields[2]
    if flags & ~_KNOWN_FLAGS:
        raise InvalidMessageError(f"state flags 0x{flags:02x} set unknown bits")
    floor = None
    if version == STATE_V2_VERSION:
        x, y, yaw, posture = FLOOR_STRUCT.unpack_from(data, offset + STATE_SIZE)
        floor = FloorPose(x_m=x, y_m=y, yaw_rad=yaw, posture=posture)
    j = 8
    return StateMessage(
        modality=fields[1],
        holding=bool(flags & FLAG_HOLDING),
        faulted=bool(flags & FLAG_FAULTED),
        link_up=bool(flags & FLAG_LINK_UP),
        tick=fields[3],
        release_ns=fields[4],
        seq=fields[5],
        deadline_misses=fields[6],
        override_pct=fields[7],
        measured_rad=fields[j : j + 6],
        commanded_rad=fields[j + 6 : j + 12],
        velocity_rad_s=fields[j + 12 : j + 18],
        target_rad=fields[j + 18 : j + 24],
        floor=floor,
    )


def encode_override(message: OverrideMessage) -> bytes:
    """The 17 bytes of `message`."""
    return OVERRIDE_STRUCT.pack(OVERRIDE_VERSION, message.seq, message.override_pct)


def decode_override(data: bytes | bytearray | memoryview) -> OverrideMessage:
    """Exactly one override message from exactly 17 bytes."""
    _exact(data, OVERRIDE_SIZE, "override")
    return _decode_override_at(data, 0)


def _decode_override_at(data: bytes | bytearray | memoryview, offset: int) -> OverrideMessage:
    _check_version(data[offset], OVERRIDE_VERSION, "override")
    _, seq, pct = OVERRIDE_STRUCT.unpack_from(data, offset)
    return OverrideMessage(seq=seq, override_pct=pct)


class StatePacker:
    """The sender's allocation-free encoder: one preallocated buffer, rewritten in place.

    `pack()` writes the header with ``struct.pack_into`` and the four joint vectors through a
    float64 view of the same buffer; `view` is the message to send (valid until the next pack).
    With ``floor=True`` the messages are version 2 and `pack()` also writes the floor pose (x, y,
    yaw, posture) from the (4,) array it is given. The caller passes values it owns and knows to
    be valid (the client's own state).
    """

    __slots__ = ("_arrays", "_buffer", "_floor", "_version", "view")

    def __init__(self, *, floor: bool = False) -> None:
        self._version = STATE_V2_VERSION if floor else STATE_VERSION
        self._buffer = bytearray(STATE_SIZES[self._version])
        self.view = memoryview(self._buffer)
        self._arrays: npt.NDArray[np.float64] = np.frombuffer(
            self._buffer, dtype="<f8", count=4 * JOINT_COUNT, offset=STATE_ARRAYS_OFFSET
        ).reshape(4, JOINT_COUNT)
        self._floor: npt.NDArray[np.float64] | None = (
            np.frombuffer(self._buffer, dtype="<f8", count=3, offset=STATE_SIZE) if floor else None
        )

    @property
    def version(self) -> int:
        return self._version

    def pack(
        self,
        *,
        tick: int,
        release_ns: int,
        seq: int,
        modality: int,
        flags: int,
        override_pct: float,
        deadline_misses: int,
        measured_rad: npt.NDArray[np.float64],
        commanded_rad: npt.NDArray[np.float64],
        velocity_rad_s: npt.NDArray[np.float64],
        target_rad: npt.NDArray[np.float64],
        floor_pose: npt.NDArray[np.float64] | None = None,
    ) -> memoryview:
        _HEADER_STRUCT.pack_into(
            self._buffer, 0, self._version, modality, flags, tick, release_ns, seq,
            deadline_misses, override_pct,
        )  # fmt: skip
        arrays = self._arrays
        arrays[0] = measured_rad
        arrays[1] = commanded_rad
        arrays[2] = velocity_rad_s
        arrays[3] = target_rad
        floor = self._floor
        if floor is not None and floor_pose is not None:
            floor[0] = floor_pose[0]
            floor[1] = floor_pose[1]
            floor[2] = floor_pose[2]
            self._buffer[STATE_V2_SIZE - 1] = int(floor_pose[3])
        return self.view


def state_reader() -> MessageReader[StateMessage]:
    """A reader of the client's state stream (for observers): versions 1 and 2."""
    return MessageReader(STATE_SIZES, _decode_state_at, what="state")


def override_reader() -> MessageReader[OverrideMessage]:
    """A reader of an observer's override messages (for the client)."""
    return MessageReader({OVERRIDE_VERSION: OVERRIDE_SIZE}, _decode_override_at, what="override")
