"""Velocity feed-forward into Ruckig: it follows a moving target, keeps every limit, overshoots a
target that stops by less than its bound, and degrades to no feed-forward on stalls and jumps."""

from __future__ import annotations

import math

import numpy as np
import pytest

from c5g_client.feedforward import (
    DEFAULT_OVERSHOOT_DEG,
    VelocityFeedForward,
    feedforward_in_effect,
    speed_for_distance,
    stopping_distance_rad,
    with_feedforward,
)
from c5g_client.interpolators import PidInterpolator, RuckigInterpolator
from c5g_client.profile import load_profile
from lpc.errors import ConfigError
from measurement.study.target_stream import TargetStream, tick_targets

PERIOD_S = 0.002
FRAME_S = 1.0 / 30.0
PROFILE = load_profile()
START = np.array([0.0, 0.0, -1.0, 0.0, 0.0, 0.0])


def ramp(speed_deg_s: float, *, joint: int = 0, moving_s: float = 2.0, frames: int = 150,
         start: np.ndarray = START) -> TargetStream:  # fmt: skip
    """At 30 Hz: still for 1 s, a constant speed on one joint for `moving_s`, then still."""
    t = np.arange(frames) * FRAME_S
    values = np.tile(start, (frames, 1))
    values[:, joint] += np.clip(t - 1.0, 0.0, moving_s) * math.radians(speed_deg_s)
    return TargetStream(name="ramp", arrival_s=t, values=values)


def follow(stream: TargetStream, feedforward: bool, **options: float) -> tuple[np.ndarray, object]:
    ticks = tick_targets(stream, PROFILE, PERIOD_S, extra_ticks=1500)
    inner = RuckigInterpolator(PROFILE, PERIOD_S)
    interp = VelocityFeedForward(inner, PROFILE, PERIOD_S, **options) if feedforward else inner  # type: ignore[arg-type]
    interp.reset(ticks.target[0].copy())
    cmd = np.empty_like(ticks.target)
    for k in range(cmd.shape[0]):
        if ticks.new[k]:
            interp.set_target(ticks.target[k])
        interp.step()
        cmd[k] = interp.position
    return cmd, interp


def limit_samples(cmd: np.ndarray) -> int:
    v = np.diff(cmd, axis=0) / PERIOD_S
    a = np.diff(v, axis=0) / PERIOD_S
    j = np.diff(a, axis=0) / PERIOD_S
    slack = 1.0 + 1e-6
    return int(
        np.count_nonzero(np.abs(v) > PROFILE.max_velocity_rad_s * slack)
        + np.count_nonzero(np.abs(a) > PROFILE.max_acceleration_rad_s2 * slack)
        + np.count_nonzero(np.abs(j) > PROFILE.max_jerk_rad_s3 * slack)
    )


def test_it_follows_a_moving_target_closer_than_without() -> None:
    """30 deg/s on joint 1: in the middle of the motion the plain interpolator trails by about
    4 deg (it brakes towards every target); with feed-forward the robot is within one and a half
    frames' motion (1.5 deg) of the target that has just arrived."""
    stream = ramp(30.0)
    mid = round(2.0 / PERIOD_S)
    truth = np.degrees(stream.values[round(2.0 / FRAME_S), 0])
    plain, _ = follow(stream, feedforward=False)
    forward, _ = follow(stream, feedforward=True, lead=1.0)
    assert truth - math.degrees(plain[mid, 0]) > 3.0
    assert abs(truth - math.degrees(forward[mid, 0])) < 1.5


@pytest.mark.parametrize("speed_deg_s", [10.0, 30.0, 60.0, 120.0])
@pytest.mark.parametrize("joint", [0, 1, 3])
def test_a_target_that_stops_dead_is_overshot_by_less_than_the_bound(
    speed_deg_s: float, joint: int
) -> None:
    """The worst case: a target moving at constant speed that stops from one frame to the next
    (no filter). The command never goes past the final target by more than the overshoot bound,
    keeps every limit, and settles on the final target."""
    stream = ramp(speed_deg_s, joint=joint, moving_s=1.0)
    cmd, _ = follow(stream, feedforward=True)
    final = stream.values[-1, joint]
    overshoot_deg = math.degrees(np.max(cmd[:, joint]) - final)
    assert overshoot_deg <= DEFAULT_OVERSHOOT_DEG
    assert limit_samples(cmd) == 0
    assert cmd[-1, joint] == pytest.approx(final, abs=1e-6)


def test_the_speed_cap_is_the_root_of_the_stopping_distance() -> None:
    a, j = 4.9, 49.0
    v = speed_for_distance(0.1, a, j, 0.2)
    assert stopping_distance_rad(v, a, j, 0.2) == pytest.approx(0.1)


def test_packets_that_stop_coming_stop_the_robot_at_the_last_target() -> None:
    """The stream ends in mid-motion: after the stall time the last target is given again with
    zero velocity (not the target aimed ahead of it) and the robot settles on it."""
    stream = ramp(30.0, moving_s=5.0, frames=60)
    cmd, interp = follow(stream, feedforward=True)
    assert isinstance(interp, VelocityFeedForward)
    assert interp.stall_stops == 1
    assert cmd[-1, 0] == pytest.approx(stream.values[-1, 0], abs=1e-6)


def test_a_jump_is_given_no_velocity() -> None:
    """A target 60 deg away one frame later (1800 deg/s, beyond joint 1's 140): that joint gets no
    velocity, the inner interpolator is given the target itself."""
    inner = RuckigInterpolator(PROFILE, PERIOD_S)
    ff = VelocityFeedForward(inner, PROFILE, PERIOD_S)
    ff.reset(START.copy())
    ff.set_target(START.copy())
    for _ in range(17):
        ff.step()
    jumped = START.copy()
    jumped[0] += math.radians(60.0)
    ff.set_target(jumped)
    assert ff.estimates == 0
    np.testing.assert_allclose(ff.target, jumped)


def test_no_velocity_towards_a_limit_it_could_not_stop_before() -> None:
    """Joint 3 moving up towards its 0 deg limit from -2 deg: the velocity is dropped, the target
    is the packet's own."""
    start = START.copy()
    start[2] = math.radians(-12.0)
    stream = ramp(30.0, joint=2, moving_s=0.34, frames=60, start=start)
    cmd, interp = follow(stream, feedforward=True)
    assert isinstance(interp, VelocityFeedForward)
    assert np.max(cmd[:, 2]) <= PROFILE.position_max_rad[2] + 1e-9
    assert limit_samples(cmd) == 0


def test_hold_forgets_the_history() -> None:
    stream = ramp(30.0)
    ticks = tick_targets(stream, PROFILE, PERIOD_S, extra_ticks=0)
    ff = VelocityFeedForward(RuckigInterpolator(PROFILE, PERIOD_S), PROFILE, PERIOD_S)
    ff.reset(ticks.target[0].copy())
    for k in range(round(2.0 / PERIOD_S)):
        if ticks.new[k]:
            ff.set_target(ticks.target[k])
        ff.step()
    estimates = ff.estimates
    ff.hold()
    ff.set_target(ticks.target[-1])
    assert ff.estimates == estimates


def test_with_feedforward_by_name() -> None:
    ruckig = RuckigInterpolator(PROFILE, PERIOD_S)
    assert with_feedforward("none", ruckig, PROFILE, PERIOD_S) is ruckig
    assert isinstance(with_feedforward("velocity", ruckig, PROFILE, PERIOD_S), VelocityFeedForward)
    with pytest.raises(ConfigError, match="ruckig"):
        with_feedforward("velocity", PidInterpolator(PROFILE, PERIOD_S), PROFILE, PERIOD_S)
    with pytest.raises(ConfigError, match="unknown"):
        with_feedforward("kalman", ruckig, PROFILE, PERIOD_S)


def test_auto_is_velocity_with_ruckig_and_none_with_the_others() -> None:
    ruckig = RuckigInterpolator(PROFILE, PERIOD_S)
    pid = PidInterpolator(PROFILE, PERIOD_S)
    assert isinstance(with_feedforward("auto", ruckig, PROFILE, PERIOD_S), VelocityFeedForward)
    assert with_feedforward("auto", pid, PROFILE, PERIOD_S) is pid
    assert feedforward_in_effect("auto", "ruckig") == "velocity"
    assert feedforward_in_effect("auto", "stop-and-go") == "none"
    assert feedforward_in_effect("none", "ruckig") == "none"


def test_the_override_scales_the_velocity_given() -> None:
    """At a 10 % override the target velocity is at most 10 % of the limit, and at 0 % none."""
    stream = ramp(120.0)
    ticks = tick_targets(stream, PROFILE, PERIOD_S, extra_ticks=0)
    inner = RuckigInterpolator(PROFILE, PERIOD_S)
    ff = VelocityFeedForward(inner, PROFILE, PERIOD_S)
    ff.reset(ticks.target[0].copy())
    ff.set_override(0.1)
    for k in range(round(1.8 / PERIOD_S)):
        if ticks.new[k]:
            ff.set_target(ticks.target[k])
        ff.step()
        assert abs(ff.velocity[0]) <= 0.1 * PROFILE.max_velocity_rad_s[0] * (1 + 1e-6)


@pytest.mark.parametrize(
    "options", [{"window": 0}, {"lead": -1.0}, {"overshoot_deg": 0.0}, {"lead": math.nan}]
)
def test_bad_options_are_refused(options: dict[str, float]) -> None:
    with pytest.raises(ConfigError):
        VelocityFeedForward(RuckigInterpolator(PROFILE, PERIOD_S), PROFILE, PERIOD_S, **options)  # type: ignore[arg-type]


def test_an_override_below_the_target_velocity_keeps_ruckig_within_the_new_limits() -> None:
    """A target given 0.5 rad/s, then the override drops to 10 % (0.24 rad/s on joint 1): the
    target velocity follows the new limit, Ruckig takes it, no error."""
    ruckig = RuckigInterpolator(PROFILE, PERIOD_S)
    ruckig.reset(START.copy())
    target = START.copy()
    target[0] += 0.5
    ruckig.set_target(target, [0.5, 0.0, 0.0, 0.0, 0.0, 0.0])
    for _ in range(50):
        ruckig.step()
    ruckig.set_override(0.1)
    for _ in range(500):
        ruckig.step()
        assert abs(ruckig.velocity[0]) <= PROFILE.max_velocity_rad_s[0] * (1 + 1e-6)
    assert ruckig.errors == 0
    assert abs(ruckig.velocity[0]) <= 0.1 * PROFILE.max_velocity_rad_s[0] * (1 + 1e-6)
