"""Fault scenarios: a JSON list of steps run one after the other (pydantic models, validated).

A scenario file is either a JSON list of steps or an object ``{"description": "...", "steps":
[...]}``. Steps run in order, each starting when the previous one ended; the clock starts at the
first client connect. Every step is an object with a ``kind``:

===================== ==========================================================================
``valid``             ``rate_hz`` packets a second for ``duration_s``: a smooth joint motion around
                      the calibration pose (``amplitude_rad``, ``motion_period_s``)
``nan`` / ``inf``     ``count`` packets with a non-finite value at ``index`` (``inf``: ``negative``)
``bad_mode``          one packet whose mode byte is ``mode_byte`` (neither ``j`` nor ``i``); the
                      peer then waits for the client to drop the link and accepts its reconnect
``seq_backwards``     ``count`` packets whose seq is ``by`` below the last one sent (stale)
``seq_jump``          the next seq is ``by`` above the last one sent (a gap)
``byte_by_byte``      one valid packet written one byte at a time, ``gap_s`` between bytes
``partial_then_silence`` half a packet (``bytes`` of it), nothing for ``duration_s``, then ``then``:
                      ``close`` the link (the client drops the partial bytes and reconnects) or
                      ``complete`` the packet
``burst``             ``count`` valid packets in one write, joint 1 ramping by ``ramp_rad`` over
                      them (the last packet is the only one with its values)
``silence``           the link open, nothing sent for ``duration_s``
``close``             close the link; the peer accepts the client's reconnect
``listener_down``     close the link and the listening socket for ``duration_s``, then listen
                      again on the same port and accept the reconnect
===================== ==========================================================================
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError, field_validator

from protocol import COMAU_MODES, PACKET_SIZE, VALUE_COUNT, mode_names
from teleop_faults.errors import ScenarioError

# A scenario drives a test or a demonstration, not a day: one step of more than an hour is a typo.
MAX_STEP_DURATION_S = 3600.0
# The client's control rates are 62.5 Hz … 2.5 kHz; a stream far above them is a burst, not a rate.
MAX_RATE_HZ = 10_000.0
# A burst of one million packets is 57 MB in one write: far beyond any socket buffer already.
MAX_BURST_PACKETS = 1_000_000
# Small enough to keep the joints inside their limits around the calibration pose (joint 5 has
# 0.70 rad of room above +90°), large enough to be a visible motion.
MAX_AMPLITUDE_RAD = 0.5
# The default motion: 0.2 rad at 0.5 Hz peaks at 0.63 rad/s and 2.0 rad/s², a quarter of the
# Smart5 SiX's slowest joint limits, so the interpolator follows it without saturating.
DEFAULT_AMPLITUDE_RAD = 0.2
DEFAULT_MOTION_PERIOD_S = 2.0
# The mode bytes the Comau client accepts; any other byte (another robot's too) is a bad mode.
VALID_MODE_BYTES = frozenset(mode.byte[0] for mode in COMAU_MODES)


class _Step(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ValidStep(_Step):
    kind: Literal["valid"]
    duration_s: float = Field(gt=0, le=MAX_STEP_DURATION_S)
    rate_hz: float = Field(default=500.0, gt=0, le=MAX_RATE_HZ)
    amplitude_rad: float = Field(default=DEFAULT_AMPLITUDE_RAD, ge=0, le=MAX_AMPLITUDE_RAD)
    motion_period_s: float = Field(default=DEFAULT_MOTION_PERIOD_S, gt=0, le=MAX_STEP_DURATION_S)


class NanStep(_Step):
    kind: Literal["nan"]
    index: int = Field(default=0, ge=0, lt=VALUE_COUNT)
    count: int = Field(default=1, ge=1, le=MAX_BURST_PACKETS)


class InfStep(_Step):
    kind: Literal["inf"]
    index: int = Field(default=0, ge=0, lt=VALUE_COUNT)
    count: int = Field(default=1, ge=1, le=MAX_BURST_PACKETS)
    negative: bool = False


class BadModeStep(_Step):
    kind: Literal["bad_mode"]
    mode_byte: int = Field(default=ord("x"), ge=0, le=255)
    reconnect_timeout_s: float = Field(default=5.0, gt=0, le=MAX_STEP_DURATION_S)

    @field_validator("mode_byte")
    @classmethod
    def _not_a_valid_mode(cls, value: int) -> int:
        if value in VALID_MODE_BYTES:
            raise ValueError(f"{value} is a valid mode byte ({mode_names(COMAU_MODES)})")
        return value


class SeqBackwardsStep(_Step):
    kind: Literal["seq_backwards"]
    by: int = Field(default=5, ge=0)
    count: int = Field(default=1, ge=1, le=MAX_BURST_PACKETS)


class SeqJumpStep(_Step):
    kind: Literal["seq_jump"]
    by: int = Field(default=10, ge=2)


class ByteByByteStep(_Step):
    kind: Literal["byte_by_byte"]
    gap_s: float = Field(default=0.001, ge=0, le=1.0)


class PartialThenSilenceStep(_Step):
    kind: Literal["partial_then_silence"]
    duration_s: float = Field(gt=0, le=MAX_STEP_DURATION_S)
    bytes: int = Field(default=PACKET_SIZE // 2, ge=1, lt=PACKET_SIZE)
    then: Literal["close", "complete"] = "close"
    reconnect_timeout_s: float = Field(default=5.0, gt=0, le=MAX_STEP_DURATION_S)


class BurstStep(_Step):
    kind: Literal["burst"]
    count: int = Field(default=5000, ge=1, le=MAX_BURST_PACKETS)
    ramp_rad: float = Field(default=0.05, ge=-MAX_AMPLITUDE_RAD, le=MAX_AMPLITUDE_RAD)


class SilenceStep(_Step):
    kind: Literal["silence"]
    duration_s: float = Field(gt=0, le=MAX_STEP_DURATION_S)


class CloseStep(_Step):
    kind: Literal["close"]
    reconnect_timeout_s: float = Field(default=5.0, gt=0, le=MAX_STEP_DURATION_S)


class ListenerDownStep(_Step):
    kind: Literal["listener_down"]
    duration_s: float = Field(gt=0, le=MAX_STEP_DURATION_S)
    reconnect_timeout_s: float = Field(default=5.0, gt=0, le=MAX_STEP_DURATION_S)


Step = Annotated[
    ValidStep
    | NanStep
    | InfStep
    | BadModeStep
    | SeqBackwardsStep
    | SeqJumpStep
    | ByteByByteStep
    | PartialThenSilenceStep
    | BurstStep
    | SilenceStep
    | CloseStep
    | ListenerDownStep,
    Field(discriminator="kind"),
]
STEP_KINDS = (
    "valid",
    "nan",
    "inf",
    "bad_mode",
    "seq_backwards",
    "seq_jump",
    "byte_by_byte",
    "partial_then_silence",
    "burst",
    "silence",
    "close",
    "listener_down",
)


class Scenario(BaseModel):
    """A validated scenario: its steps in order."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    description: str = ""
    steps: tuple[Step, ...] = Field(min_length=1)

    @property
    def nominal_duration_s(self) -> float:
        """The sum of the steps' durations (waits for reconnects and byte gaps not included)."""
        return sum(float(getattr(step, "duration_s", 0.0)) for step in self.steps)


_SCENARIO = TypeAdapter(Scenario)


def parse_scenario(data: object, *, source: str = "scenario") -> Scenario:
    """A `Scenario` from decoded JSON (a list of steps or an object with ``steps``).

    A bad scenario raises `ScenarioError("SOURCE: FIELD: what is wrong")`, the field as a dotted
    path such as ``steps.3.rate_hz`` (the first problem found).
    """
    if isinstance(data, list):
        data = {"steps": data}
    try:
        return _SCENARIO.validate_python(data)
    except ValidationError as exc:
        raise ScenarioError(f"{source}: {_first_error(exc)}") from exc


def _first_error(exc: ValidationError) -> str:
    first = exc.errors(include_url=False)[0]
    # The discriminated union adds the kind's tag to the path (steps.0.valid.rate_hz): drop it.
    loc = [str(part) for part in first["loc"] if str(part) not in STEP_KINDS]
    where = ".".join(loc) or "scenario"
    message = str(first["msg"])
    if first["type"] == "union_tag_invalid":
        message = f"unknown kind; expected one of {', '.join(STEP_KINDS)}"
    elif first["type"] == "union_tag_not_found":
        message = "a step needs a 'kind'"
    return f"{where}: {message}"


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file; `ScenarioError` naming the file (and the field)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError as exc:
        raise ScenarioError(f"{path}: no such file") from exc
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{path}: cannot read: {exc}") from exc
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ScenarioError(f"{path}:{exc.lineno}: malformed JSON: {exc.msg}") from exc
    return parse_scenario(data, source=str(path))


BUNDLED_DIR = Path(__file__).resolve().parent / "scenarios"


def bundled_names() -> tuple[str, ...]:
    """The names of the scenarios shipped in ``teleop_faults/scenarios``."""
    return tuple(sorted(p.stem for p in BUNDLED_DIR.glob("*.json")))


def resolve_scenario(spec: str) -> Path:
    """A scenario argument as a path: an existing file, else a bundled name."""
    path = Path(spec)
    if path.is_file():
        return path
    bundled = BUNDLED_DIR / f"{spec}.json"
    if bundled.is_file():
        return bundled
    if path.suffix == ".json" or "/" in spec:
        raise ScenarioError(f"{spec}: no such file")
    raise ScenarioError(
        f"{spec}: neither a file nor a bundled scenario ({', '.join(bundled_names())})"
    )
