"""The One Euro filter (Casiez, Roussel, Vogel, CHI 2012) against its formulas."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydantic import ValidationError

from teleop_server.errors import RetargetError
from teleop_server.filters.one_euro import OneEuroFilter, OneEuroParameters, smoothing_factor
from teleop_server.filters.value_filter import FilterSettings, MovingAverage, make_filter

RATE_HZ = 30.0
PERIOD_S = 1.0 / RATE_HZ


def test_first_sample_passes_through() -> None:
    assert OneEuroFilter(width=2).push((0.3, -1.0), 0.0) == (0.3, -1.0)


def test_a_still_value_stays_exactly() -> None:
    f = OneEuroFilter(width=1)
    for k in range(50):
        assert f.push((0.7,), k * PERIOD_S) == (0.7,)


def test_smoothing_factor_is_the_papers() -> None:
    """alpha = 1 / (1 + tau / Te), tau = 1 / (2 pi fc): fc = 1 Hz at 30 Hz gives 0.173."""
    tau = 1.0 / (2.0 * math.pi * 1.0)
    assert smoothing_factor(1.0, PERIOD_S) == pytest.approx(1.0 / (1.0 + tau / PERIOD_S))


def test_one_step_by_hand() -> None:
    """x0 = 0, x1 = 1 at Te: dx = 1/Te, dx_hat = alpha_d / Te, fc = min + beta dx_hat,
    x_hat = alpha(fc)."""
    params = OneEuroParameters(min_cutoff_hz=1.0, beta=0.2, d_cutoff_hz=1.0)
    f = OneEuroFilter(params, width=1)
    f.push((0.0,), 0.0)
    dx_hat = smoothing_factor(1.0, PERIOD_S) * 1.0 / PERIOD_S
    expected = smoothing_factor(1.0 + 0.2 * dx_hat, PERIOD_S)
    assert f.push((1.0,), PERIOD_S)[0] == pytest.approx(expected)


def test_beta_zero_is_a_first_order_low_pass_at_min_cutoff() -> None:
    f = OneEuroFilter(OneEuroParameters(min_cutoff_hz=2.0, beta=0.0), width=1)
    f.push((0.0,), 0.0)
    alpha = smoothing_factor(2.0, PERIOD_S)
    y = 0.0
    for k in range(1, 10):
        y += alpha * (1.0 - y)
        assert f.push((1.0,), k * PERIOD_S)[0] == pytest.approx(y)


def test_on_a_ramp_it_lags_far_less_than_the_thesis_moving_average() -> None:
    """A value moving at 1 rad/s: the moving average of 20 frames trails by 9.5 frames (0.32 s);
    the One Euro filter with the defaults by much less."""
    euro = OneEuroFilter(width=1)
    average = MovingAverage(20, width=1)
    for k in range(120):
        t = k * PERIOD_S
        e = euro.push((t,), t)[0]
        m = average.push((t,))[0]
    assert t - m == pytest.approx(9.5 * PERIOD_S)
    assert t - e < 0.25 * (t - m)


def test_noise_on_a_still_value_is_reduced() -> None:
    """Still: about the first-order low-pass at min_cutoff (2 Hz at 30 Hz: alpha = 0.295, the
    noise's standard deviation times sqrt(alpha / (2 - alpha)) = 0.42)."""
    rng = np.random.default_rng(1)
    noise = rng.normal(0.0, 0.01, 600)
    f = OneEuroFilter(width=1)
    out = np.array([f.push((n,), k * PERIOD_S)[0] for k, n in enumerate(noise)])
    assert np.std(out[30:]) < 0.5 * np.std(noise)


def test_a_repeated_time_uses_the_nominal_period() -> None:
    a = OneEuroFilter(width=1)
    b = OneEuroFilter(width=1)
    for f in (a, b):
        f.push((0.0,), 1.0)
    assert a.push((1.0,), 1.0) == pytest.approx(b.push((1.0,), 1.0 + PERIOD_S))


def test_reset_passes_the_next_sample_through() -> None:
    f = OneEuroFilter(width=1)
    f.push((0.0,), 0.0)
    f.push((1.0,), PERIOD_S)
    f.reset()
    assert f.push((5.0,), 2 * PERIOD_S) == (5.0,)


@pytest.mark.parametrize(
    "kwargs", [{"min_cutoff_hz": 0.0}, {"d_cutoff_hz": -1.0}, {"beta": -0.1}, {"beta": math.nan}]
)
def test_bad_parameters_are_refused(kwargs: dict[str, float]) -> None:
    with pytest.raises(ValidationError):
        OneEuroParameters(**kwargs)


@pytest.mark.parametrize("bad", [(1.0, 2.0), (math.nan,)])
def test_bad_input_is_refused_and_changes_nothing(bad: tuple[float, ...]) -> None:
    f = OneEuroFilter(width=1)
    f.push((0.0,), 0.0)
    with pytest.raises(RetargetError):
        f.push(bad, PERIOD_S)
    reference = OneEuroFilter(width=1)
    reference.push((0.0,), 0.0)
    assert f.push((1.0,), PERIOD_S) == reference.push((1.0,), PERIOD_S)


def test_make_filter_by_name() -> None:
    assert isinstance(make_filter(FilterSettings(kind="one-euro")), OneEuroFilter)
    average = make_filter(FilterSettings(kind="moving-average", window=7))
    assert isinstance(average, MovingAverage) and average.window == 7
    none = make_filter(FilterSettings(kind="none", window=7))
    assert isinstance(none, MovingAverage) and none.window == 1
    with pytest.raises(ValidationError, match="kind"):
        FilterSettings(kind="kalman")  # type: ignore[arg-type]


# Per-value parameters: the wrist's group.


def test_each_value_takes_its_own_parameters() -> None:
    """Two values, each with parameters of its own, filter exactly as two filters of one value
    with those parameters."""
    slow = OneEuroParameters(min_cutoff_hz=1.0, beta=0.5)
    fast = OneEuroParameters(min_cutoff_hz=4.0, beta=10.0, d_cutoff_hz=2.0)
    both = OneEuroFilter(slow, width=2, per_value=(slow, fast))
    alone = (OneEuroFilter(slow, width=1), OneEuroFilter(fast, width=1))
    rng = np.random.default_rng(3)
    for k, (a, b) in enumerate(rng.normal(0.0, 1.0, (60, 2)).cumsum(axis=0)):
        t = k * PERIOD_S
        assert both.push((a, b), t) == (alone[0].push((a,), t)[0], alone[1].push((b,), t)[0])
    assert both.per_value == (slow, fast)


def test_per_value_needs_one_parameter_set_per_value() -> None:
    with pytest.raises(RetargetError, match="per_value needs 3"):
        OneEuroFilter(width=3, per_value=(OneEuroParameters(),) * 2)


def test_the_wrist_group_is_joints_4_and_5_with_its_own_defaults() -> None:
    """`make_filter(..., wrist_values=(3, 4))`: joints 4 and 5 take `one_euro_wrist` (3 Hz,
    beta 10 per rad/s by default), the other four `one_euro`; without wrist values every value
    takes `one_euro`, as before."""
    settings = FilterSettings(kind="one-euro")
    assert (settings.one_euro_wrist.min_cutoff_hz, settings.one_euro_wrist.beta) == (3.0, 10.0)
    grouped = make_filter(settings, wrist_values=(3, 4))
    assert isinstance(grouped, OneEuroFilter)
    expected = [settings.one_euro] * 3 + [settings.one_euro_wrist] * 2 + [settings.one_euro]
    assert list(grouped.per_value) == expected
    plain = make_filter(settings)
    assert isinstance(plain, OneEuroFilter) and set(plain.per_value) == {settings.one_euro}
    with pytest.raises(RetargetError, match="wrist values"):
        make_filter(settings, wrist_values=(6,))


def test_the_wrist_group_is_described_after_the_arms() -> None:
    settings = FilterSettings(kind="one-euro")
    assert settings.describe("rad", wrist=True) == (
        "one-euro(min_cutoff=1 Hz, beta=3/rad, d_cutoff=1 Hz; "
        "joints 4-5: min_cutoff=3 Hz, beta=10/rad, d_cutoff=1 Hz)"
    )
    assert settings.describe("rad") == "one-euro(min_cutoff=1 Hz, beta=3/rad, d_cutoff=1 Hz)"
