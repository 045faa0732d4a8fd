"""protocol.layouts: every mode's values defined once; the `w` command both ends use."""

from __future__ import annotations

import math

import pytest

from protocol import (
    VALUE_COUNT,
    VALUE_LAYOUTS,
    InvalidPacketError,
    InvalidValuesError,
    Mode,
    WalkCommand,
)
from protocol.layouts import (
    ARM_VALUE_NAMES,
    LEFT_ARM,
    MAX_TURN_RATE_RAD_S,
    MAX_WALK_SPEED_M_S,
    ORIENTATION_DEG,
    POSITION_MM,
    RIGHT_ARM,
)


def test_every_mode_has_a_layout_of_six_named_values() -> None:
    assert set(VALUE_LAYOUTS) == set(Mode)
    for layout in VALUE_LAYOUTS.values():
        assert len(layout.names) == len(set(layout.names)) == VALUE_COUNT


def test_the_slices_cover_the_six_values_once() -> None:
    values = tuple(range(VALUE_COUNT))
    assert values[POSITION_MM] + values[ORIENTATION_DEG] == values
    assert ARM_VALUE_NAMES[LEFT_ARM] == ("LShoulderPitch", "LShoulderRoll", "LElbowRoll")
    assert ARM_VALUE_NAMES[RIGHT_ARM] == ("RShoulderPitch", "RShoulderRoll", "RElbowRoll")


@pytest.mark.parametrize(
    "command",
    [
        WalkCommand(),
        WalkCommand(standing=True),
        WalkCommand(standing=True, vx_m_s=0.05, vy_m_s=-0.04, omega_rad_s=0.3),
        WalkCommand(standing=True, vx_m_s=-MAX_WALK_SPEED_M_S, omega_rad_s=MAX_TURN_RATE_RAD_S),
    ],
)
def test_a_walk_command_goes_to_values_and_back(command: WalkCommand) -> None:
    values = command.to_values()
    assert len(values) == VALUE_COUNT
    assert WalkCommand.from_values(values) == command


def test_the_walk_values_are_velocity_then_posture() -> None:
    command = WalkCommand(standing=True, vx_m_s=0.1, vy_m_s=0.2, omega_rad_s=0.3)
    assert command.to_values() == (0.1, 0.2, 0.3, 1.0, 0.0, 0.0)
    assert WalkCommand().to_values() == (0.0,) * 6


@pytest.mark.parametrize(
    ("values", "what"),
    [
        ((0.0, 0.0, 0.0, 0.5, 0.0, 0.0), "posture"),
        ((0.0, 0.0, 0.0, math.nan, 0.0, 0.0), "posture"),
        ((0.0, 0.0, 0.0, 1.0, 1.0, 0.0), "must be 0"),
        ((0.0, 0.0, 0.0, 1.0, 0.0, -1.0), "must be 0"),
        ((0.6, 0.0, 0.0, 1.0, 0.0, 0.0), "vx_m_s"),
        ((0.0, -0.6, 0.0, 1.0, 0.0, 0.0), "vy_m_s"),
        ((0.0, 0.0, 2.5, 1.0, 0.0, 0.0), "omega_rad_s"),
        ((math.inf, 0.0, 0.0, 1.0, 0.0, 0.0), "vx_m_s"),
    ],
)
def test_values_that_are_no_walk_command_are_refused_saying_why(
    values: tuple[float, ...], what: str
) -> None:
    with pytest.raises(InvalidValuesError, match=what) as caught:
        WalkCommand.from_values(values)
    assert isinstance(caught.value, InvalidPacketError)  # a bad packet, the framing intact


def test_the_servers_speed_bounds_are_the_layouts() -> None:
    """The server can never configure a speed that the client would refuse."""
    from teleop_server.nao.walk import WalkSpeeds, WalkState

    fastest = WalkSpeeds(
        forward_m_s=MAX_WALK_SPEED_M_S, side_m_s=MAX_WALK_SPEED_M_S, turn_rad_s=MAX_TURN_RATE_RAD_S
    )
    state = WalkState(standing=True).moving(forward=-1, side=1, turn=-1, speeds=fastest)
    assert WalkCommand.from_values(state.to_values()) == WalkCommand(
        standing=True,
        vx_m_s=-MAX_WALK_SPEED_M_S,
        vy_m_s=MAX_WALK_SPEED_M_S,
        omega_rad_s=-MAX_TURN_RATE_RAD_S,
    )
    for field in ("forward_m_s", "side_m_s", "turn_rad_s"):
        with pytest.raises(ValueError, match="less than or equal"):
            WalkSpeeds(**{field: 2.5})
