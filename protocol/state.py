"""The LPC's state stream and the observers' override message, sans-IO.

The client streams one state message per ``--state-rate-hz`` period to every observer; an
observer may send override messages back. Both are fixed binary layouts, little-endian, no
padding, with a version byte first. A reader that meets a version it does not know cannot know
the message's length, so the framing is lost and the connection must be dropped.

State message, 235 bytes (``STATE_FORMAT``)::

    offset size type         field
         0    1 uint8        version (1)
         1    1 uint8        modality: 0 LISTEN, 1 ABSOLUTE, 2 RELATIVE, 3 ADDITIVE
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
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Generic, TypeVar

import numpy as np
import numpy.typing as npt

from protocol.errors import FramingError

# Re-exported: a reader catches them beside the codec (``from protocol.state import ...``).
from protocol.errors import InvalidMessageError as InvalidMessageError
from protocol.errors import MessageSizeError as MessageSizeError
from protocol.errors import UnknownVersionError as UnknownVersionError

STATE_VERSION = 1
OVERRIDE_VERSION = 1
JOINT_COUNT = 6
STATE_FORMAT = "<BBBQQQQd6d6d6d6d"
STATE_STRUCT = struct.Struct(STATE_FORMAT)
STATE_SIZE = 235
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

if STATE_STRUCT.size != STATE_SIZE or OVERRIDE_STRUCT.size != OVERRIDE_SIZE:  # pragma: no cover
    raise ImportError("state stream layouts do not have their documented sizes")
if _HEADER_STRUCT.size != STATE_ARRAYS_OFFSET:  # pragma: no cover
    raise ImportError("state header size and array offset disagree")


class StateModality(enum.IntEnum):
    """The modality byte; names as the client's ``Modality``."""

    CRCOPEN_LISTEN = 0
    CRCOPEN_POS_ABSOLUTE = 1
    CRCOPEN_POS_RELATIVE = 2
    CRCOPEN_POS_ADDITIVE = 3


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

    def __post_init__(self) -> None:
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
    """The 235 bytes of `message`."""
    m = message
    return STATE_STRUCT.pack(
        STATE_VERSION, int(m.modality), m.flags, m.tick, m.release_ns, m.seq,
        m.deadline_misses, m.override_pct,
        *m.measured_rad, *m.commanded_rad, *m.velocity_rad_s, *m.target_rad,
    )  # fmt: skip


def _check_version(version: int, known: int, what: str) -> None:
    if version != known:
        raise UnknownVersionError(
            f"{what} version {version} is not {known}: framing lost", version=version
        )


def _exact(data: bytes | bytearray | memoryview, size: int, what: str) -> None:
    if len(data) != size:
        raise MessageSizeError(f"a {what} message is {size} bytes, got {len(data)}")


def decode_state(data: bytes | bytearray | memoryview) -> StateMessage:
    """Exactly one state message from exactly 235 bytes; anything wrong is a StateStreamError."""
    _exact(data, STATE_SIZE, "state")
    return _decode_state_at(data, 0)


def _decode_state_at(data: bytes | bytearray | memoryview, offset: int) -> StateMessage:
    _check_version(data[offset], STATE_VERSION, "state")
    fields = STATE_STRUCT.unpack_from(data, offset)
    flags = fields[2]
    if flags & ~_KNOWN_FLAGS:
        raise InvalidMessageError(f"state flags 0x{flags:02x} set unknown bits")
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
    The caller passes values it owns and knows to be valid (the client's own state).
    """

    __slots__ = ("_arrays", "_buffer", "view")

    def __init__(self) -> None:
        self._buffer = bytearray(STATE_SIZE)
        self.view = memoryview(self._buffer)
        self._arrays: npt.NDArray[np.float64] = np.frombuffer(
            self._buffer, dtype="<f8", count=4 * JOINT_COUNT, offset=STATE_ARRAYS_OFFSET
        ).reshape(4, JOINT_COUNT)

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
    ) -> memoryview:
        _HEADER_STRUCT.pack_into(
            self._buffer, 0, STATE_VERSION, modality, flags, tick, release_ns, seq,
            deadline_misses, override_pct,
        )  # fmt: skip
        arrays = self._arrays
        arrays[0] = measured_rad
        arrays[1] = commanded_rad
        arrays[2] = velocity_rad_s
        arrays[3] = target_rad
        return self.view


M = TypeVar("M")
# Compact the buffer once this many consumed bytes sit at its front.
_COMPACT_THRESHOLD_BYTES = 16 * 1024


class MessageReader(Generic[M]):
    """Reassembles fixed-size messages from a byte stream: `feed()` fragments, `next_message()`
    returns the next whole message or None when more bytes are needed.

    Error policy: an ``InvalidMessageError`` consumed its message and the stream stays aligned
    (call again); an ``UnknownVersionError`` breaks the reader (`broken`): every further call
    raises ``FramingError``, the caller drops the connection.
    """

    __slots__ = ("_broken", "_buffer", "_decode_at", "_size", "_start")

    def __init__(self, size: int, decode_at: Callable[[bytearray, int], M]) -> None:
        self._size = size
        self._decode_at = decode_at
        self._buffer = bytearray()
        self._start = 0
        self._broken = False

    @property
    def broken(self) -> bool:
        return self._broken

    @property
    def buffered_bytes(self) -> int:
        return len(self._buffer) - self._start

    def feed(self, data: bytes | bytearray | memoryview) -> None:
        if self._start >= _COMPACT_THRESHOLD_BYTES:
            del self._buffer[: self._start]
            self._start = 0
        self._buffer += data

    def next_message(self) -> M | None:
        if self._broken:
            raise FramingError("the stream lost its framing earlier; drop the connection")
        start = self._start
        end = start + self._size
        if len(self._buffer) < end:
            return None
        self._start = end
        try:
            return self._decode_at(self._buffer, start)
        except UnknownVersionError:
            self._broken = True
            raise


def state_reader() -> MessageReader[StateMessage]:
    """A reader of the client's state stream (for observers)."""
    return MessageReader(STATE_SIZE, _decode_state_at)


def override_reader() -> MessageReader[OverrideMessage]:
    """A reader of an observer's override messages (for the client)."""
    return MessageReader(OVERRIDE_SIZE, _decode_override_at)
