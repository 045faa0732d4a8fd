"""The moving-average filter of eq. 4.13: start-up, identity, steady state, drift, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from teleop_server.errors import RetargetError
from teleop_server.filters.value_filter import DEFAULT_WINDOW, MovingAverage


def ones(value: float) -> tuple[float, ...]:
    return (value,) * 6


@pytest.mark.parametrize("window", [0, -3, 1.5, True, "20"])
def test_window_below_one_or_not_an_integer_is_rejected(window: object) -> None:
    with pytest.raises(RetargetError):
        MovingAverage(window)  # type: ignore[arg-type]


def test_default_window_is_the_thesis_twenty() -> None:
    assert DEFAULT_WINDOW == 20
    assert MovingAverage().window == 20


def test_start_up_averages_what_there_is() -> None:
    """Window 3, inputs 3, 6, 9, 12: means 3, (3+6)/2 = 4.5, (3+6+9)/3 = 6, then the window slides:
    (6+9+12)/3 = 9."""
    average = MovingAverage(3)
    outputs = [average.push(ones(v))[0] for v in (3.0, 6.0, 9.0, 12.0)]
    assert outputs == pytest.approx([3.0, 4.5, 6.0, 9.0])
    assert average.count == 3


def test_each_value_is_averaged_on_its_own() -> None:
    average = MovingAverage(2)
    average.push((1.0, 2.0, 3.0, 4.0, 5.0, 6.0))
    assert average.push((3.0, 2.0, 1.0, 0.0, -5.0, 6.0)) == pytest.approx((2, 2, 2, 2, 0, 6))


def test_window_one_is_the_identity_exactly() -> None:
    rng = np.random.default_rng(1)
    average = MovingAverage(1)
    for _ in range(100):
        values = tuple(rng.normal(scale=100.0, size=6).tolist())
        assert average.push(values) == values


def test_step_response_ramps_over_the_window_then_holds() -> None:
    """Window n = 20 after a long 0: a step to 1 gives k/20 after k pushes, 1 from the 20th on."""
    n = 20
    average = MovingAverage(n)
    for _ in range(55):
        average.push(ones(0.0))
    ramp = [average.push(ones(1.0))[0] for _ in range(2 * n)]
    assert ramp[:n] == pytest.approx([(k + 1) / n for k in range(n)])
    assert ramp[n:] == pytest.approx([1.0] * n)


def test_constant_input_is_a_steady_state() -> None:
    average = MovingAverage(20)
    for _ in range(100):
        out = average.push(ones(0.1))
    assert out == pytest.approx(ones(0.1), abs=1e-15)


def test_long_run_matches_the_brute_force_mean_without_drift() -> None:
    """10 000 pushes of a large offset plus noise: the running sum is re-added from the ring every
    window, so the output stays within rounding of the exact mean of the last n values."""
    rng = np.random.default_rng(5)
    n = 20
    data = 1.0e6 + rng.normal(size=(10_000, 6))
    average = MovingAverage(n)
    worst = 0.0
    for k, row in enumerate(data):
        got = np.array(average.push(tuple(row.tolist())))
        expected = data[max(0, k - n + 1) : k + 1].mean(axis=0)
        worst = max(worst, float(np.max(np.abs(got - expected))))
    assert worst < 1e-9


@settings(max_examples=60, deadline=None)
@given(
    st.integers(min_value=1, max_value=8),
    st.lists(st.floats(min_value=-1e3, max_value=1e3), min_size=1, max_size=40),
)
def test_output_is_the_mean_of_the_last_n_pushes(window: int, series: list[float]) -> None:
    average = MovingAverage(window, width=1)
    for k, value in enumerate(series):
        (got,) = average.push((value,))
        tail = series[max(0, k - window + 1) : k + 1]
        assert got == pytest.approx(math.fsum(tail) / len(tail), abs=1e-9)


def test_reset_starts_up_again() -> None:
    average = MovingAverage(4)
    for value in (10.0, 20.0, 30.0):
        average.push(ones(value))
    average.reset()
    assert average.count == 0
    assert average.push(ones(2.0)) == ones(2.0)


@pytest.mark.parametrize("bad", [(1.0,) * 5, (1.0,) * 7, (*ones(1.0)[:5], math.nan)])
def test_bad_input_is_rejected_and_leaves_the_state_alone(bad: tuple[float, ...]) -> None:
    average = MovingAverage(2)
    average.push(ones(4.0))
    with pytest.raises(RetargetError):
        average.push(bad)
    with pytest.raises(RetargetError):
        average.push((*ones(1.0)[:5], math.inf))
    assert average.count == 1
    assert average.push(ones(2.0)) == pytest.approx(ones(3.0))
