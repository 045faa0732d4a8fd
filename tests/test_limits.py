"""The limits policy (clamp to the joint limits, counted) and the finite-difference check."""

from __future__ import annotations

import numpy as np
import pytest

from c5g_client.errors import LimitsError
from c5g_client.limits import check_limits, clamp_to_limits
from c5g_client.profile import RobotProfile, load_profile

PERIOD_S = 0.002


@pytest.fixture(scope="module")
def profile() -> RobotProfile:
    return load_profile()


def test_a_target_inside_the_limits_is_not_clamped(profile: RobotProfile) -> None:
    out = np.zeros(6)
    assert clamp_to_limits(profile.home_rad, profile, out) is False
    np.testing.assert_array_equal(out, profile.home_rad)


def test_a_target_on_a_limit_is_not_clamped(profile: RobotProfile) -> None:
    out = np.zeros(6)
    assert clamp_to_limits(profile.position_max_rad, profile, out) is False
    assert clamp_to_limits(profile.position_min_rad, profile, out) is False
    np.testing.assert_array_equal(out, profile.position_min_rad)


def test_out_of_limit_joints_are_clamped_each_to_its_nearest_limit(profile: RobotProfile) -> None:
    target = profile.home_rad.copy()
    target[1] = profile.position_max_rad[1] + 0.5
    target[2] = profile.position_min_rad[2] - 3.0
    out = np.zeros(6)
    assert clamp_to_limits(target, profile, out) is True
    expected = profile.home_rad.copy()
    expected[1] = profile.position_max_rad[1]
    expected[2] = profile.position_min_rad[2]
    np.testing.assert_array_equal(out, expected)


def test_clamp_may_write_in_place(profile: RobotProfile) -> None:
    target = profile.position_max_rad + 1.0
    assert clamp_to_limits(target, profile, target) is True
    np.testing.assert_array_equal(target, profile.position_max_rad)


def test_check_accepts_a_legal_motion(profile: RobotProfile) -> None:
    # Half the velocity limit of joint 1, constant: inside everything.
    t = np.arange(200) * PERIOD_S
    commands = np.tile(profile.home_rad, (200, 1))
    commands[:, 0] += 0.5 * profile.max_velocity_rad_s[0] * t
    check = check_limits(commands, profile, PERIOD_S)
    assert check.ok
    assert check.peak_velocity_rad_s[0] == pytest.approx(0.5 * profile.max_velocity_rad_s[0])


def test_check_finds_a_position_violation(profile: RobotProfile) -> None:
    commands = np.tile(profile.home_rad, (10, 1))
    commands[5:, 2] = profile.position_max_rad[2] + 1e-6
    check = check_limits(commands, profile, PERIOD_S)
    assert [(v.quantity, v.joint) for v in check.violations if v.quantity == "position"] == [
        ("position", 2)
    ]


def test_check_finds_a_velocity_violation(profile: RobotProfile) -> None:
    commands = np.tile(profile.home_rad, (10, 1))
    commands[5:, 3] += 1.1 * profile.max_velocity_rad_s[3] * PERIOD_S
    check = check_limits(commands, profile, PERIOD_S)
    assert ("velocity", 3) in [(v.quantity, v.joint) for v in check.violations]
    worst = next(v for v in check.violations if v.quantity == "velocity")
    assert worst.tick == 4
    assert worst.ratio == pytest.approx(1.1)


def test_check_finds_an_acceleration_violation_a_velocity_check_misses(
    profile: RobotProfile,
) -> None:
    # Velocity flips from +v to -v at half the velocity limit: velocity fine, acceleration not.
    v = 0.5 * profile.max_velocity_rad_s[0]
    steps = np.concatenate([np.full(10, v), np.full(10, -v)]) * PERIOD_S
    commands = np.tile(profile.home_rad, (21, 1))
    commands[1:, 0] += np.cumsum(steps)
    check = check_limits(commands, profile, PERIOD_S)
    assert [(v.quantity, v.joint) for v in check.violations] == [("acceleration", 0)]


def test_check_rejects_a_malformed_sequence(profile: RobotProfile) -> None:
    with pytest.raises(LimitsError, match="commands must be"):
        check_limits(np.zeros((5, 5)), profile, PERIOD_S)
