"""The NAO stream: from a skeleton frame (and the utterances due) to its `a` and `w` packets.

Per frame, in this order:

- ``a`` (arm angles): the six raw angles of `ArmRetargeter` (paper eqs. 1-4), made continuous
  (`ContinuousAngles`, SPEC 4) and filtered (the server's `--filter`, as for the Comau), one
  packet per frame that has both shoulders;
- ``w`` (walking and posture): the state the last command left (`WalkState`). Commands come from
  the gestures (`GestureReader`: a change of the walking reading is a motion command, a crouch a
  sit-down, standing again a stand-up) and from the utterances due (`SpokenFeed`; declined or not
  understood: the "repeat" answer, printed as NAO's speech and counted). The most recent command
  wins: a gesture reading that does not change is not a command, so a spoken "aurrera" is not
  undone by an operator who keeps standing on the mark. The packet goes when the state changes
  and at least once every `KEEPALIVE_S` of the stream's time, also in frames without a skeleton
  (the robot keeps hearing while the tracker has lost the operator).

Mirror (`mirror`, the server's `--mirror`): NAO imitates the operator's mirror image, as when it
faces the operator: each frame is reflected through the robot-aligned XZ plane with its sides
swapped (`teleop_server.skeleton.mirrored_frame`) before anything else. So the operator's left
arm drives NAO's right arm, the shoulder and elbow rolls change sign (the pitches do not), and
the walk's sideways step and turn change direction (its forward step does not).

`a` comes before `w` in a frame: a receiver that keeps only the newest packet of a read keeps the
walk command (the arm angles come again in the next frame).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass

from protocol import VALUE_COUNT, Mode
from teleop_server.filters.continuous import ContinuousAngles
from teleop_server.filters.value_filter import FilterSettings, make_filter
from teleop_server.nao.arms import ArmRetargeter
from teleop_server.nao.commands import REPEAT_ANSWER, SpokenLine
from teleop_server.nao.gestures import GestureConfig, GestureReader, GestureReading
from teleop_server.nao.spoken import SpokenFeed
from teleop_server.nao.walk import Command, WalkSpeeds, WalkState
from teleop_server.skeleton import SkeletonFrame, mirrored_frame

logger = logging.getLogger("teleop_server")

KEEPALIVE_S = 1.0
"""A `w` packet at least this often (stream time), so a client can tell a silent link."""

Packets = tuple[tuple[Mode, tuple[float, ...]], ...]


@dataclass(slots=True, kw_only=True)
class NaoCounts:
    """What the NAO stream did (the shutdown summary)."""

    arm_packets: int = 0
    walk_packets: int = 0
    gesture_commands: int = 0
    spoken_obeyed: int = 0
    spoken_repeat: int = 0


def _say(text: str) -> None:
    from teleop_cli.output import write_stdout

    write_stdout(f"nao says: {text}\n")


class NaoPipeline:
    """Skeleton frames to NAO packets; `packets(frame)` is what the server calls."""

    __slots__ = (
        "_arms",
        "_elapsed_s",
        "_filter",
        "_filter_settings",
        "_gestures",
        "_last_reading",
        "_last_sent",
        "_last_sent_s",
        "_mirror",
        "_previous_t",
        "_say",
        "_speeds",
        "_spoken",
        "_state",
        "_step_s",
        "_unwrap",
        "counts",
    )

    def __init__(
        self,
        *,
        filter: FilterSettings,
        gestures: GestureConfig | None = None,
        speeds: WalkSpeeds | None = None,
        spoken: SpokenFeed | None = None,
        say: Callable[[str], None] = _say,
        mirror: bool = False,
    ) -> None:
        self._arms = ArmRetargeter()
        self._mirror = mirror
        self._unwrap = ContinuousAngles(VALUE_COUNT)
        self._filter_settings = filter
        self._filter = make_filter(filter)
        self._gestures = GestureReader(gestures)
        self._speeds = speeds or WalkSpeeds()
        self._spoken = spoken or SpokenFeed()
        self._say = say
        self.counts = NaoCounts()
        self.reset()

    def reset(self) -> None:
        """A new run: calibration, arms, filter and walk state from the start; crouched."""
        self._arms.reset()
        self._unwrap.reset()
        self._filter.reset()
        self._gestures.reset()
        self._state = WalkState()
        self._last_reading = GestureReading()
        self._last_sent: tuple[float, ...] | None = None
        self._last_sent_s = 0.0
        self._previous_t: float | None = None
        self._elapsed_s = 0.0
        self._step_s = 0.0

    def describe_retargeting(self) -> str:
        """The start line's retargeting: ``robot nao, arms and walk, same heading``."""
        return f"robot nao, arms and walk, {'mirror' if self._mirror else 'same heading'}"

    def describe_needs(self) -> str:
        """The arms' packets need both shoulders (the walk's are sent without a frame)."""
        return "both shoulders"

    def describe_filter(self) -> str:
        """The arms' filter, for the server's log (`FilterSettings.describe`)."""
        return self._filter_settings.describe("rad")

    @property
    def state(self) -> WalkState:
        return self._state

    def packets(self, frame: SkeletonFrame) -> Packets:
        """This frame's packets: `a` when it has both shoulders, `w` when due."""
        if self._mirror:
            frame = mirrored_frame(frame)
        self._advance(frame.t_s)
        out: list[tuple[Mode, tuple[float, ...]]] = []
        raw = self._arms.step(frame)
        if raw is not None:
            arms = self._filter.push(self._unwrap.push(raw), frame.t_s)
            out.append((Mode.ARM_ANGLES, arms))
            self.counts.arm_packets += 1
        reading = self._gestures.step(frame)
        if reading is not None:
            self._gesture(reading)
        for line in self._spoken.due(self._elapsed_s):
            self._hear(line)
        values = self._state.to_values()
        if (
            self._last_sent is None
            or values != self._last_sent
            or self._elapsed_s - self._last_sent_s >= KEEPALIVE_S
        ):
            out.append((Mode.WALKING, values))
            self._last_sent = values
            self._last_sent_s = self._elapsed_s
            self.counts.walk_packets += 1
        return tuple(out)

    def _advance(self, t_s: float) -> None:
        """The stream's time since its first frame; a source that starts again (--loop-source)
        goes on from where it was by one frame step."""
        previous = self._previous_t
        if previous is not None:
            if t_s >= previous:
                self._step_s = t_s - previous
            self._elapsed_s += self._step_s
        self._previous_t = t_s

    def _gesture(self, reading: GestureReading) -> None:
        last = self._last_reading
        self._last_reading = reading
        if reading.crouched != last.crouched:
            self._obey(Command.SIT_DOWN if reading.crouched else Command.STAND_UP, "gesture")
            self.counts.gesture_commands += 1
        if (reading.forward, reading.side, reading.turn) != (last.forward, last.side, last.turn):
            self._state = self._state.moving(
                forward=reading.forward, side=reading.side, turn=reading.turn, speeds=self._speeds
            )
            logger.info(
                "nao: gesture walk forward %+d side %+d turn %+d",
                reading.forward,
                reading.side,
                reading.turn,
            )
            self.counts.gesture_commands += 1

    def _hear(self, line: SpokenLine) -> None:
        command = line.command()
        if command is None:
            self.counts.spoken_repeat += 1
            logger.info(
                "nao: heard %r (confidence %.2f) at %.2f s: repeat", line.text, line.confidence,
                line.t_s,
            )  # fmt: skip
            self._say(REPEAT_ANSWER)
            return
        self.counts.spoken_obeyed += 1
        self._obey(command, f"heard {line.text!r} (confidence {line.confidence:.2f})")

    def _obey(self, command: Command, why: str) -> None:
        self._state = self._state.after(command, self._speeds)
        logger.info("nao: %s: %s", why, command.value)

    def summary(self) -> str:
        """One line for the shutdown log."""
        c = self.counts
        return (
            f"{c.arm_packets} arm packets, {c.walk_packets} walk packets; "
            f"{c.gesture_commands} gesture commands; spoken: {c.spoken_obeyed} obeyed, "
            f"{c.spoken_repeat} answered repeat"
        )
