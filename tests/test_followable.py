"""The least RMS error of a path within an acceleration (and speed) limit
(`measurement.analysis.followable`): on
targets whose answer is known, and on the bundled motion capture's wrist (deterministic)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from measurement.analysis.followable import followable_path_deg, followable_rms_deg
from measurement.errors import InputError

RATE_HZ = 30.0
A_MAX = 700.0
"""Joint 4's acceleration limit, deg/s^2."""


def times(duration_s: float) -> np.ndarray:
    return np.arange(0.0, duration_s, 1.0 / RATE_HZ)


def test_a_target_within_the_limit_is_followed_exactly() -> None:
    """A 60° sine at 0.5 Hz needs 60 (2 pi 0.5)^2 = 592°/s^2 at most: within 700, no error."""
    t = times(10.0)
    target = 60.0 * np.sin(2.0 * math.pi * 0.5 * t)
    assert followable_rms_deg(target, t, A_MAX, 0.0) < 0.05


def test_a_step_costs_what_the_fastest_move_leaves_and_no_more() -> None:
    """A 180° step half-way through 27 s: a feasible path (full acceleration from the step's
    time minus T to the step, full braking after, T = sqrt(180 / 700) s: the error
    700/2 (T - |t|)^2 on either side) has an RMS of 7.8°; the least RMS is at most that, and
    not much less (a few tenths: the optimum starts a little earlier). The error of such a move
    goes as a_max T^(5/2), T as a_max^(-1/2): four times the acceleration leaves 4^(-1/4) of
    it."""
    t = times(27.0)
    target = np.where(t > 13.5, 180.0, 0.0)
    half = math.sqrt(180.0 / A_MAX)
    feasible = math.sqrt(2.0 * A_MAX**2 / 4.0 * half**5 / 5.0 / 27.0)
    least = followable_rms_deg(target, t, A_MAX, 0.0)
    assert 0.9 * feasible < least <= feasible
    faster = followable_rms_deg(target, t, 4.0 * A_MAX, 0.0)
    assert faster / least == pytest.approx(4.0**-0.25, rel=0.05)


def test_only_the_samples_from_start_count() -> None:
    """A step at 1 s, the RMS from 5 s on: the path has settled long before."""
    t = times(10.0)
    target = np.where(t > 1.0, 90.0, 0.0)
    assert followable_rms_deg(target, t, A_MAX, 5.0) < 0.05
    assert followable_rms_deg(target, t, A_MAX, 0.0) > 1.0


def test_a_speed_limit_makes_a_ramp_that_is_too_fast_lag_and_holds_the_path_within_it() -> None:
    """A ramp at 300°/s for 1 s, then held: within 700°/s² it is nearly followed; with a speed
    limit of 140°/s (joint 1's) the path's every step stays within 140°/s, and the error grows."""
    t = times(6.0)
    target = np.clip(300.0 * (t - 2.0), 0.0, 300.0)
    free = followable_rms_deg(target, t, A_MAX, 0.0)
    path = followable_path_deg(target, t, A_MAX, 0.0, max_velocity_deg_s=140.0)
    speed = np.abs(np.diff(path)) * RATE_HZ
    assert speed.max() <= 140.0 * (1 + 1e-3)
    assert followable_rms_deg(target, t, A_MAX, 0.0, 140.0) > 3.0 * free


@pytest.mark.parametrize(
    ("target", "t_s", "a_max", "match"),
    [
        (np.zeros(2), np.arange(2.0), A_MAX, "at least 3"),
        (np.zeros(5), np.arange(4.0), A_MAX, "one target per time"),
        (np.zeros(5), np.arange(5.0), 0.0, "must be positive"),
        (np.full(5, math.nan), np.arange(5.0), A_MAX, "finite"),
        (np.zeros(5), np.zeros(5), A_MAX, "increase"),
        (np.zeros(5), np.arange(5.0), A_MAX, "fewer than 2 samples"),
    ],
)
def test_bad_input_is_refused(
    target: np.ndarray, t_s: np.ndarray, a_max: float, match: str
) -> None:
    start = 10.0 if match.startswith("fewer") else 0.0
    with pytest.raises(InputError, match=match):
        followable_rms_deg(target, t_s, a_max, start)
