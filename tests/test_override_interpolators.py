"""The speed override scales every interpolator's limits: checked by finite differences of the
commanded positions (velocity, acceleration and, for the Ruckig ones, jerk)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import pytest

from c5g_client.interpolators import INTERPOLATOR_NAMES, Interpolator, make_interpolator
from c5g_client.profile import RobotProfile, load_profile
from lpc.override import BRAKE_SCALE_MIN, limit_scales

FloatArray = npt.NDArray[np.float64]
PERIOD_S = 0.002
HOME = np.array([0.0, 0.0, -np.pi / 2, 0.0, np.pi / 2, 0.0])
# A long move (inside the limits) that keeps the fastest joints at their speed limit for a while.
FAR = HOME + np.array([2.5, 1.2, -1.2, 3.0, -2.0, 3.0])
# Finite differences of a trajectory sampled at the period carry round-off: 2 % and a floor.
TOLERANCE = 1.02
JITTER_FLOOR = 1e-6
JERK_CHECKED = ("ruckig", "stop-and-go")  # the PID has no jerk limit (SPEC: a rough baseline)


@pytest.fixture(scope="module")
def profile() -> RobotProfile:
    return load_profile()


def run(interp: Interpolator, ticks: int) -> FloatArray:
    positions = np.empty((ticks, 6))
    for k in range(ticks):
        interp.step()
        positions[k] = interp.position
    return positions


def differences(positions: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """|velocity|, |acceleration|, |jerk| by finite differences: with the last two positions
    before a change first, every acceleration and jerk is one after it."""
    v = np.diff(positions, axis=0) / PERIOD_S
    a = np.diff(v, axis=0) / PERIOD_S
    j = np.diff(a, axis=0) / PERIOD_S
    return np.abs(v), np.abs(a), np.abs(j)


def started(name: str, profile: RobotProfile) -> tuple[Interpolator, FloatArray]:
    """An interpolator a little way into the long move at full override, and its positions."""
    interp = make_interpolator(name, profile, PERIOD_S)
    interp.reset(HOME.copy())
    interp.set_target(FAR)
    return interp, run(interp, 400)


@pytest.mark.parametrize("name", INTERPOLATOR_NAMES)
@pytest.mark.parametrize("fraction", [0.3, 0.7])
def test_a_lower_override_brakes_inside_the_limits_and_then_keeps_the_scaled_speed(
    name: str, fraction: float, profile: RobotProfile
) -> None:
    interp, before = started(name, profile)
    interp.set_override(fraction)
    after = run(interp, 1500)
    v, a, j = differences(np.vstack([before[-2:], after]))
    velocity_scale, accel_scale = limit_scales(fraction)
    a_lim = profile.max_acceleration_rad_s2 * accel_scale
    assert np.all(a <= a_lim * TOLERANCE + JITTER_FLOOR)
    if name in JERK_CHECKED:
        assert np.all(j <= profile.max_jerk_rad_s3 * accel_scale * TOLERANCE + JITTER_FLOOR)
    # Once braked (at most v_max / a_lim plus the jerk ramp: 0.5 s here), never faster.
    settled = v[400:]
    assert np.all(settled <= profile.max_velocity_rad_s * velocity_scale * TOLERANCE + 1e-9)
    assert np.max(settled[0]) > 0.0  # slowed, not stopped


@pytest.mark.parametrize("name", INTERPOLATOR_NAMES)
def test_zero_override_is_a_smooth_stop_that_keeps_the_target(
    name: str, profile: RobotProfile
) -> None:
    interp, before = started(name, profile)
    interp.set_override(0.0)
    after = run(interp, 1000)
    v, a, j = differences(np.vstack([before[-2:], after]))
    assert np.all(a <= profile.max_acceleration_rad_s2 * BRAKE_SCALE_MIN * TOLERANCE + 1e-6)
    if name in JERK_CHECKED:
        assert np.all(j <= profile.max_jerk_rad_s3 * BRAKE_SCALE_MIN * TOLERANCE + 1e-6)
    assert np.all(v[-200:] < 1e-9)  # standing still
    np.testing.assert_allclose(interp.target, FAR)  # the target is kept for later


@pytest.mark.parametrize("name", INTERPOLATOR_NAMES)
def test_a_rising_override_resumes_without_a_jump_and_arrives(
    name: str, profile: RobotProfile
) -> None:
    interp, before = started(name, profile)
    interp.set_override(0.0)
    paused = run(interp, 800)
    interp.set_override(0.2)
    slow = run(interp, 300)
    interp.set_override(1.0)
    rest = run(interp, 4000)
    _, a, j = differences(np.vstack([before, paused, slow, rest]))
    assert np.all(a <= profile.max_acceleration_rad_s2 * TOLERANCE + 1e-6)
    if name in JERK_CHECKED:
        assert np.all(j <= profile.max_jerk_rad_s3 * TOLERANCE + 1e-6)
    np.testing.assert_allclose(rest[-1], FAR, atol=1e-6)


@pytest.mark.parametrize("name", INTERPOLATOR_NAMES)
def test_a_target_that_comes_at_zero_override_waits_for_it_to_rise(
    name: str, profile: RobotProfile
) -> None:
    interp = make_interpolator(name, profile, PERIOD_S)
    interp.reset(HOME.copy())
    interp.set_override(0.0)
    interp.set_target(FAR)
    still = run(interp, 200)
    np.testing.assert_array_equal(still[-1], HOME)
    interp.set_override(1.0)
    moving = run(interp, 4000)
    np.testing.assert_allclose(moving[-1], FAR, atol=1e-6)


@pytest.mark.parametrize("name", INTERPOLATOR_NAMES)
def test_a_hold_at_zero_override_drops_the_kept_target(name: str, profile: RobotProfile) -> None:
    interp, _ = started(name, profile)
    interp.set_override(0.0)
    interp.hold()
    run(interp, 1000)
    interp.set_override(1.0)
    after = run(interp, 200)
    np.testing.assert_array_equal(after[0], after[-1])  # nothing to resume: it stays
    np.testing.assert_allclose(interp.target, after[-1])


def test_ruckig_at_half_override_follows_the_full_speed_path(profile: RobotProfile) -> None:
    """A rest-to-rest move at 50 % passes where the 100 % move passes (slower, same way)."""
    full = make_interpolator("ruckig", profile, PERIOD_S)
    full.reset(HOME.copy())
    full.set_target(FAR)
    fast = run(full, 4000)
    half = make_interpolator("ruckig", profile, PERIOD_S)
    half.reset(HOME.copy())
    half.set_override(0.5)
    half.set_target(FAR)
    slow = run(half, 8000)
    np.testing.assert_allclose(slow[-1], FAR, atol=1e-6)
    # Each point of the slow path is near the fast path (normalised by the move's length).
    span = np.linalg.norm(FAR - HOME)
    nearest = np.array([np.min(np.linalg.norm(fast - p, axis=1)) for p in slow[::40]])
    assert np.max(nearest) / span < 0.05


@pytest.mark.parametrize("name", INTERPOLATOR_NAMES)
def test_an_override_below_one_percent_is_a_stop(name: str, profile: RobotProfile) -> None:
    """A move at a thousandth of the limits would outlast what Ruckig may plan (its error -101
    ended a run once): below 1 % the robot stops, and goes on when the override rises."""
    interp, _ = started(name, profile)
    interp.set_override(0.00065)
    stopped = run(interp, 1500)
    v, _, _ = differences(stopped)
    assert np.all(v[-200:] < 1e-9)
    assert getattr(interp, "errors", 0) == 0
    interp.set_override(1.0)
    np.testing.assert_allclose(run(interp, 4000)[-1], FAR, atol=1e-6)
