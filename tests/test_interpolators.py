"""Interpolators: reach the target, keep every limit, behave as their namesakes (thesis 4.2.4)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pytest

from c5g_client.interpolators import (
    INTERPOLATOR_NAMES,
    Interpolator,
    PidGains,
    RuckigInterpolator,
    StopAndGoInterpolator,
    make_interpolator,
)
from c5g_client.limits import JointLimits, check_limits
from c5g_client.profile import RobotProfile, load_profile
from lpc.errors import ConfigError

FloatArray = npt.NDArray[np.float64]
PERIOD_S = 0.002
# A direction in joint space that stays inside the limits for moves of up to 1.3 rad from home
# (joint 5 sits at +90° of its ±130° at home, so it moves the other way).
AWAY = np.array([1.0, 1.0, 1.0, 1.0, -1.0, 1.0])


@pytest.fixture(scope="module")
def profile() -> RobotProfile:
    return load_profile()


@dataclass(frozen=True)
class InfiniteJerk:
    """The bundled profile's limits with no jerk limit: acceleration-limited Ruckig profiles."""

    position_min_rad: FloatArray
    position_max_rad: FloatArray
    max_velocity_rad_s: FloatArray
    max_acceleration_rad_s2: FloatArray
    max_jerk_rad_s3: FloatArray


def infinite_jerk(profile: RobotProfile) -> InfiniteJerk:
    return InfiniteJerk(
        position_min_rad=profile.position_min_rad,
        position_max_rad=profile.position_max_rad,
        max_velocity_rad_s=profile.max_velocity_rad_s,
        max_acceleration_rad_s2=profile.max_acceleration_rad_s2,
        max_jerk_rad_s3=np.full(6, np.inf),
    )


def run(interp: Interpolator, ticks: int) -> tuple[FloatArray, FloatArray]:
    """Step `ticks` periods; the commanded positions and velocities, one row per tick."""
    positions = np.empty((ticks, 6))
    velocities = np.empty((ticks, 6))
    for k in range(ticks):
        interp.step()
        positions[k] = interp.position
        velocities[k] = interp.velocity
    return positions, velocities


def assert_within(commands: FloatArray, limits: JointLimits) -> None:
    check = check_limits(commands, limits, PERIOD_S)
    assert check.ok, check.violations


@pytest.mark.parametrize("name", INTERPOLATOR_NAMES)
def test_each_interpolator_reaches_its_target_within_the_limits(
    name: str, profile: RobotProfile
) -> None:
    interp = make_interpolator(name, profile, PERIOD_S)
    interp.reset(profile.home_rad)
    goal = profile.home_rad + np.array([0.8, -0.4, 0.5, -1.0, 0.6, 2.0])
    interp.set_target(goal)
    commands, velocities = run(interp, 2500)
    np.testing.assert_allclose(commands[-1], goal, atol=1e-6)
    np.testing.assert_allclose(velocities[-1], 0.0, atol=1e-6)
    assert_within(np.vstack([profile.home_rad, commands]), profile)


@pytest.mark.parametrize("name", INTERPOLATOR_NAMES)
def test_a_target_outside_the_limits_is_clamped_and_never_passed(
    name: str, profile: RobotProfile
) -> None:
    interp = make_interpolator(name, profile, PERIOD_S)
    interp.reset(profile.home_rad)
    interp.set_target(profile.position_max_rad + 1.0)
    np.testing.assert_array_equal(interp.target, profile.position_max_rad)
    commands, _ = run(interp, 6000)
    np.testing.assert_allclose(commands[-1], profile.position_max_rad, atol=1e-6)
    assert_within(np.vstack([profile.home_rad, commands]), profile)


def test_ruckigs_entry_for_the_feedforward_clamps_the_position_like_set_target(
    profile: RobotProfile,
) -> None:
    """`set_moving_target` (the feed-forward's entry, which skips the checks its caller made)
    still clamps a position outside the limits, and gives the same commands as `set_target`."""
    trusted, checked = (RuckigInterpolator(profile, PERIOD_S) for _ in range(2))
    for interp in (trusted, checked):
        interp.reset(profile.home_rad)
    beyond = (profile.position_max_rad + 1.0).tolist()
    velocity = [0.1, -0.1, 0.0, 0.2, -0.2, 0.0]
    trusted.set_moving_target(list(beyond), list(velocity))
    checked.set_target(np.array(beyond), velocity)
    np.testing.assert_array_equal(trusted.target, profile.position_max_rad)
    a, _ = run(trusted, 3000)
    b, _ = run(checked, 3000)
    np.testing.assert_array_equal(a, b)
    assert_within(np.vstack([profile.home_rad, a]), profile)


@pytest.mark.parametrize("name", INTERPOLATOR_NAMES)
def test_random_targets_near_the_limits_never_leave_them(name: str, profile: RobotProfile) -> None:
    """A new random target (often beyond a limit) every few ticks, arriving at full speed."""
    rng = np.random.default_rng(7)
    interp = make_interpolator(name, profile, PERIOD_S)
    interp.reset(profile.home_rad)
    span = profile.position_max_rad - profile.position_min_rad
    commands = [profile.home_rad.copy()]
    for _ in range(300):
        edge = np.where(rng.random(6) < 0.5, profile.position_min_rad, profile.position_max_rad)
        interp.set_target(edge + rng.normal(0.0, 0.05, 6) * span)
        for _ in range(int(rng.integers(1, 40))):
            interp.step()
            commands.append(interp.position.copy())
    assert_within(np.array(commands), profile)


def test_ruckig_target_change_mid_motion_has_no_velocity_jump_and_no_stop(
    profile: RobotProfile,
) -> None:
    interp = RuckigInterpolator(profile, PERIOD_S)
    interp.reset(profile.home_rad)
    interp.set_target(profile.home_rad + 1.0 * AWAY)
    before, v_before = run(interp, 150)
    speed_at_change = np.abs(v_before[-1])
    assert (speed_at_change > 0.3).all()
    interp.set_target(profile.home_rad + 1.3 * AWAY)
    after, v_after = run(interp, 1500)
    velocities = np.vstack([v_before, v_after])
    # Velocity changes by at most the acceleration limit per period across the change...
    dv = np.abs(np.diff(velocities, axis=0)).max(axis=0)
    assert (dv <= profile.max_acceleration_rad_s2 * PERIOD_S * (1 + 1e-6)).all()
    # ...and the robot never slows towards a standstill before the new target.
    moving = np.abs(v_after[: int(0.2 / PERIOD_S)])
    assert (moving.min(axis=0) > 0.5 * speed_at_change).all()
    np.testing.assert_allclose(after[-1], profile.home_rad + 1.3 * AWAY, atol=1e-6)
    assert_within(np.vstack([before, after]), profile)


def test_ruckig_keeps_the_jerk_limit(profile: RobotProfile) -> None:
    interp = RuckigInterpolator(profile, PERIOD_S)
    interp.reset(profile.home_rad)
    interp.set_target(profile.home_rad + 0.6 * AWAY)
    _, v1 = run(interp, 100)
    interp.set_target(profile.home_rad - 0.6 * AWAY)
    _, v2 = run(interp, 1000)
    jerk = np.abs(np.diff(np.vstack([v1, v2]), n=2, axis=0)).max(axis=0) / PERIOD_S**2
    assert (jerk <= profile.max_jerk_rad_s3 * (1 + 1e-6)).all()


def test_ruckig_with_infinite_jerk_is_acceleration_limited(profile: RobotProfile) -> None:
    limits = infinite_jerk(profile)
    interp = RuckigInterpolator(limits, PERIOD_S)
    interp.reset(profile.home_rad)
    interp.set_target(profile.home_rad + 0.7 * AWAY)
    commands, _ = run(interp, 1500)
    np.testing.assert_allclose(commands[-1], profile.home_rad + 0.7 * AWAY, atol=1e-6)
    check = check_limits(np.vstack([profile.home_rad, commands]), limits, PERIOD_S)
    assert check.ok, check.violations
    # Acceleration-limited: the full acceleration is reached on the longest-moving joint.
    assert check.peak_acceleration_rad_s2.max() > 0.5 * limits.max_acceleration_rad_s2.min()


def test_stop_and_go_brakes_to_a_standstill_before_the_new_move(profile: RobotProfile) -> None:
    interp = StopAndGoInterpolator(profile, PERIOD_S)
    interp.reset(profile.home_rad)
    interp.set_target(profile.home_rad + 1.0 * AWAY)
    before, v_before = run(interp, 150)
    assert (np.abs(v_before[-1]) > 0.3).all()
    interp.set_target(profile.home_rad + 1.3 * AWAY)
    assert interp.aborted_moves == 1
    after, v_after = run(interp, 2500)
    speed = np.abs(v_after).max(axis=1)
    stopped = np.flatnonzero(speed < 1e-9)
    assert stopped.size, "the robot never stood still between the two moves"
    first_stop = int(stopped[0])
    # It stopped short of the new target and only then went on to it.
    assert np.abs(after[first_stop] - (profile.home_rad + 1.3 * AWAY)).max() > 0.05
    assert speed[first_stop + 1 : first_stop + 50].max() > 0
    np.testing.assert_allclose(after[-1], profile.home_rad + 1.3 * AWAY, atol=1e-6)
    assert_within(np.vstack([profile.home_rad, before, after]), profile)


def test_stop_and_go_goes_to_the_newest_of_targets_sent_while_braking(
    profile: RobotProfile,
) -> None:
    interp = StopAndGoInterpolator(profile, PERIOD_S)
    interp.reset(profile.home_rad)
    interp.set_target(profile.home_rad + 1.0 * AWAY)
    run(interp, 150)
    for k in range(10):
        interp.set_target(profile.home_rad + 0.1 * AWAY * k)
        interp.step()
    commands, _ = run(interp, 2500)
    np.testing.assert_allclose(commands[-1], profile.home_rad + 0.9 * AWAY, atol=1e-6)
    assert interp.aborted_moves == 1


@pytest.mark.parametrize("name", INTERPOLATOR_NAMES)
def test_hold_brakes_smoothly_to_zero_velocity_within_the_limits(
    name: str, profile: RobotProfile
) -> None:
    interp = make_interpolator(name, profile, PERIOD_S)
    interp.reset(profile.home_rad)
    interp.set_target(profile.home_rad + 1.0 * AWAY)
    before, _ = run(interp, 60)
    interp.hold()
    after, v_after = run(interp, 1000)
    np.testing.assert_allclose(v_after[-1], 0.0, atol=1e-9)
    # It stopped where braking took it, not back at the start, and not at the old target.
    assert ((after[-1] - before[-1]) * AWAY > 0).all()
    assert ((profile.home_rad + 1.0 * AWAY - after[-1]) * AWAY >= -1e-9).all()
    np.testing.assert_allclose(interp.target, after[-1])
    np.testing.assert_allclose(after[-100:], np.broadcast_to(after[-1], (100, 6)))
    assert_within(np.vstack([profile.home_rad, before, after]), profile)


@pytest.mark.parametrize("name", INTERPOLATOR_NAMES)
def test_reset_at_a_moving_state_continues_without_a_jump(name: str, profile: RobotProfile) -> None:
    source = RuckigInterpolator(profile, PERIOD_S)
    source.reset(profile.home_rad)
    source.set_target(profile.home_rad + 1.0 * AWAY)
    before, _ = run(source, 120)
    interp = make_interpolator(name, profile, PERIOD_S)
    interp.reset(source.position, source.velocity, source.acceleration)
    interp.set_target(profile.home_rad - 0.5 * AWAY)
    after, _ = run(interp, 3000)
    np.testing.assert_allclose(after[-1], profile.home_rad - 0.5 * AWAY, atol=1e-6)
    assert_within(np.vstack([before, after]), profile)


@pytest.mark.parametrize("name", INTERPOLATOR_NAMES)
def test_a_non_finite_target_is_not_used(name: str, profile: RobotProfile) -> None:
    interp = make_interpolator(name, profile, PERIOD_S)
    interp.reset(profile.home_rad)
    bad = profile.home_rad.copy()
    bad[2] = np.nan
    interp.set_target(bad)
    commands, _ = run(interp, 10)
    np.testing.assert_array_equal(commands[-1], profile.home_rad)


@pytest.mark.parametrize("name", INTERPOLATOR_NAMES)
def test_command_arrays_are_read_only_and_reused(name: str, profile: RobotProfile) -> None:
    interp = make_interpolator(name, profile, PERIOD_S)
    position = interp.position
    with pytest.raises(ValueError, match="read-only"):
        position[0] = 1.0
    interp.set_target(profile.home_rad)
    interp.step()
    assert interp.position is position


def test_unknown_interpolator_is_a_config_error(profile: RobotProfile) -> None:
    with pytest.raises(ConfigError, match="unknown interpolator"):
        make_interpolator("reflexxes", profile, PERIOD_S)


def test_pid_gains_are_validated() -> None:
    with pytest.raises(ConfigError):
        PidGains(kp_per_s=0.0)


def test_ruckig_guard_brakes_at_once_from_a_state_that_cannot_stop_inside_the_limits(
    profile: RobotProfile,
) -> None:
    """A reset at full speed just short of a limit: no trajectory can stay inside, the shortest
    stop (braking at once) is taken instead of the overshooting move to the target."""
    start = profile.home_rad.copy()
    start[0] = profile.position_max_rad[0] - 0.3
    velocity = np.zeros(6)
    velocity[0] = profile.max_velocity_rad_s[0]
    braking = RuckigInterpolator(profile, PERIOD_S)
    braking.reset(start, velocity)
    stop, _ = run(braking, 1500)
    interp = RuckigInterpolator(profile, PERIOD_S)
    interp.reset(start, velocity)
    interp.set_target(start - 0.2 * AWAY)
    guarded, _ = run(interp, 1500)
    assert interp.limit_guards == 1
    assert stop[:, 0].max() > profile.position_max_rad[0]  # the premise: unavoidable
    np.testing.assert_allclose(guarded[:, 0].max(), stop[:, 0].max(), atol=1e-12)


@pytest.mark.parametrize("period_s", [0.0004, 0.004, 0.008, 0.016])
@pytest.mark.parametrize("name", INTERPOLATOR_NAMES)
def test_every_eorl_period_reaches_the_target_within_the_limits(
    name: str, period_s: float, profile: RobotProfile
) -> None:
    interp = make_interpolator(name, profile, period_s)
    interp.reset(profile.home_rad)
    goal = profile.home_rad + 0.8 * AWAY
    interp.set_target(goal)
    ticks = int(3.0 / period_s)
    commands = np.empty((ticks, 6))
    for k in range(ticks):
        if k == ticks // 10:
            interp.set_target(goal - 0.3 * AWAY)  # and a change mid-motion
        interp.step()
        commands[k] = interp.position
    np.testing.assert_allclose(commands[-1], goal - 0.3 * AWAY, atol=1e-6)
    check = check_limits(np.vstack([profile.home_rad, commands]), profile, period_s)
    assert check.ok, check.violations
