"""What NAO is told to do with its legs: the paper's nine commands, the walk speeds, the state a
`w` packet carries.

A `w` packet's values are `protocol.layouts.WalkCommand`'s (velocity in NAO's own frame and the
posture); `WalkState` is that command as the server keeps it. A crouched NAO does not walk: its
velocity is 0 whatever the last motion command was; standing up again does not resume an old
motion either.

Speeds are constant (paper IV.C: "the velocity with which the robot moves has been set to a
constant value. If the walking velocity is too high the robot starts to swing"); the defaults are
low on purpose, see `WalkSpeeds`.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, FiniteFloat

from protocol.layouts import MAX_TURN_RATE_RAD_S, MAX_WALK_SPEED_M_S, WalkCommand
from teleop_cli.flags import Flag

DEFAULT_WALK_SPEED_M_S = 0.05
DEFAULT_SIDE_SPEED_M_S = 0.04
DEFAULT_TURN_SPEED_RAD_S = 0.3


class Command(enum.StrEnum):
    """The commands NAO understands, by voice and by gesture (paper III.A.c and IV.A)."""

    STAND_UP = "stand_up"
    SIT_DOWN = "sit_down"
    FORWARD = "forward"
    BACKWARD = "backward"
    LEFT = "left"
    RIGHT = "right"
    TURN_LEFT = "turn_left"
    TURN_RIGHT = "turn_right"
    STOP = "stop"


class WalkSpeeds(BaseModel):
    """The constant walking speeds: flags of `teleop-server --robot nao`, its `[walk]` table.

    NAO walks at up to about 0.1 m/s forwards. The defaults are half of that forwards and
    backwards, a little less sideways (NAO's side steps are its least stable) and 0.3 rad/s
    (17 °/s) turning: slow enough that an operator who sees the robot through its camera can stop
    it before an obstacle, the paper's reason for low constant speeds. The bounds are the `w`
    layout's (`protocol.layouts`): the server can never send a speed the client refuses.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    forward_m_s: Annotated[FiniteFloat, Flag(name="--walk-speed", metavar="M_S")] = Field(
        default=DEFAULT_WALK_SPEED_M_S,
        gt=0.0,
        le=MAX_WALK_SPEED_M_S,
        description="forward and backward speed",
    )
    side_m_s: Annotated[FiniteFloat, Flag(name="--side-speed", metavar="M_S")] = Field(
        default=DEFAULT_SIDE_SPEED_M_S, gt=0.0, le=MAX_WALK_SPEED_M_S, description="sideways speed"
    )
    turn_rad_s: Annotated[FiniteFloat, Flag(name="--turn-speed", metavar="RAD_S")] = Field(
        default=DEFAULT_TURN_SPEED_RAD_S,
        gt=0.0,
        le=MAX_TURN_RATE_RAD_S,
        description="turning speed",
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class WalkState(WalkCommand):
    """Posture and walking velocity: the `w` command (``to_values()``) in force, and how each
    command changes it. NAO starts crouched (paper V: "NAO starts in crouching position")."""

    def __post_init__(self) -> None:
        WalkCommand.__post_init__(self)
        if not self.standing and (self.vx_m_s or self.vy_m_s or self.omega_rad_s):
            raise ValueError("a crouched NAO does not walk: its velocity must be 0")

    def moving(
        self, *, forward: int = 0, side: int = 0, turn: int = 0, speeds: WalkSpeeds
    ) -> WalkState:
        """This posture with the velocity of the given directions (-1, 0, +1 each); a crouched
        NAO stays still."""
        if not self.standing:
            return self
        return WalkState(
            standing=True,
            vx_m_s=forward * speeds.forward_m_s,
            vy_m_s=side * speeds.side_m_s,
            omega_rad_s=turn * speeds.turn_rad_s,
        )

    def after(self, command: Command, speeds: WalkSpeeds) -> WalkState:
        """The state once `command` is obeyed. A spoken motion command replaces the whole
        velocity (one movement at a time); sitting down stops; standing up starts still."""
        if command is Command.STAND_UP:
            return self if self.standing else WalkState(standing=True)
        if command is Command.SIT_DOWN:
            return WalkState(standing=False)
        if command is Command.STOP:
            return self.moving(speeds=speeds)
        forward, side, turn = _DIRECTIONS[command]
        return self.moving(forward=forward, side=side, turn=turn, speeds=speeds)


_DIRECTIONS: dict[Command, tuple[int, int, int]] = {
    Command.FORWARD: (1, 0, 0),
    Command.BACKWARD: (-1, 0, 0),
    Command.LEFT: (0, 1, 0),
    Command.RIGHT: (0, -1, 0),
    Command.TURN_LEFT: (0, 0, 1),
    Command.TURN_RIGHT: (0, 0, -1),
}
