"""Tracking error and lag on synthetic signals with a known error and a known shift."""

from __future__ import annotations

import math

import numpy as np
import pytest

from measurement.analysis.tracking import best_lag_ticks, tracking_error
from measurement.errors import InputError


def _signal(n: int) -> np.ndarray:
    t = np.arange(n) * 0.002
    return np.column_stack([np.sin(2 * np.pi * 0.4 * t), 0.5 * np.cos(2 * np.pi * 1.1 * t) + t])


def _delayed(x: np.ndarray, ticks: int) -> np.ndarray:
    return np.vstack([np.repeat(x[:1], ticks, axis=0), x[: x.shape[0] - ticks]])


def test_tracking_error_of_a_constant_offset() -> None:
    reference = _signal(1000)
    offset = np.array([math.radians(2.0), -math.radians(0.5)])
    error = tracking_error(reference + offset, reference)
    assert error.rms_deg == pytest.approx((2.0, 0.5))
    assert error.max_deg == pytest.approx((2.0, 0.5))
    assert error.worst_rms_deg == pytest.approx(2.0)


def test_tracking_error_rms_and_max_differ_for_a_single_spike() -> None:
    reference = np.zeros((100, 1))
    actual = reference.copy()
    actual[10, 0] = math.radians(10.0)
    error = tracking_error(actual, reference)
    assert error.max_deg == pytest.approx((10.0,))
    assert error.rms_deg == pytest.approx((1.0,))


def test_tracking_error_needs_equal_shapes() -> None:
    with pytest.raises(InputError, match="shape"):
        tracking_error(np.zeros((3, 6)), np.zeros((4, 6)))


@pytest.mark.parametrize("shift", [0, 1, 17, 250])
def test_best_lag_finds_a_known_shift(shift: int) -> None:
    reference = _signal(3000)
    assert best_lag_ticks(_delayed(reference, shift), reference, 600) == shift


def test_best_lag_with_noise_and_a_one_dimensional_signal() -> None:
    rng = np.random.default_rng(1)
    reference = _signal(3000)[:, 0]
    follower = _delayed(reference.reshape(-1, 1), 40).ravel() + rng.normal(0, 0.01, 3000)
    assert best_lag_ticks(follower, reference, 600) == 40


def test_best_lag_searches_no_further_than_half_the_signal() -> None:
    reference = _signal(100)
    assert best_lag_ticks(_delayed(reference, 80), reference, 90) <= 50


def _six(n: int) -> np.ndarray:
    t = np.arange(n) * 0.002
    signal = np.zeros((n, 6))
    signal[:, 0] = np.sin(2 * np.pi * 0.4 * t) + 0.1 * t
    signal[:, 1] = 0.5 * np.cos(2 * np.pi * 0.7 * t)
    signal[:, 2] = 0.3 * np.sin(2 * np.pi * 0.9 * t + 1.0)
    signal[:, 4] = np.sign(np.sin(2 * np.pi * 0.5 * t))  # a joint that jumps (eq. 4.12)
    return signal


def test_operator_lag_of_a_delayed_copy_per_joint_and_over_joints_1_to_3() -> None:
    from measurement.analysis.tracking import operator_lag

    reference = _six(5000)
    lag = operator_lag(_delayed(reference, 45), reference, 0.002, 1500)
    assert lag.lag_ms == pytest.approx(90.0)
    assert lag.lag_joints == (0, 1, 2)
    assert lag.moving_joints == (0, 1, 2, 4)
    assert lag.joint_lag_ms[:3] == pytest.approx((90.0, 90.0, 90.0))
    assert lag.joint_lag_ms[3] is None and lag.joint_lag_ms[5] is None
    assert lag.rms_err_at_lag_deg == pytest.approx(0.0, abs=1e-6)
    assert lag.rms_err_deg > 1.0


def test_a_follower_ahead_of_the_operator_has_a_negative_lag() -> None:
    from measurement.analysis.tracking import operator_lag

    reference = _six(5000)
    ahead = np.vstack([reference[30:], np.repeat(reference[-1:], 30, axis=0)])
    assert operator_lag(ahead, reference, 0.002, 1500).lag_ms == pytest.approx(-60.0)
