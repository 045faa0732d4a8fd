"""Continuous angles (SPEC section 4): each value unwrapped along time as `numpy.unwrap` does."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from teleop_server.errors import RetargetError
from teleop_server.filters.continuous import ContinuousAngles

angle = st.floats(min_value=-20.0, max_value=20.0, allow_nan=False)


def unwrap_all(samples: list[list[float]]) -> np.ndarray:
    angles = ContinuousAngles(width=len(samples[0]))
    return np.array([angles.push(s) for s in samples])


def test_first_value_is_kept_as_it_is() -> None:
    assert ContinuousAngles(2).push((3.0, -3.0)) == (3.0, -3.0)


def test_atan2_jump_behind_the_neck_is_removed() -> None:
    """+170 deg then -170 deg: the second is 190 deg, 20 deg on from the first, not -340."""
    angles = ContinuousAngles(1)
    angles.push((math.radians(170.0),))
    assert angles.push((math.radians(-170.0),))[0] == pytest.approx(math.radians(190.0))


def test_two_turns_accumulate() -> None:
    """A hand circling twice: the unwrapped angle keeps growing past 2 pi."""
    raw = [math.atan2(math.sin(t), math.cos(t)) for t in np.linspace(0.0, 4.0 * math.pi, 200)]
    out = unwrap_all([[r] for r in raw])[:, 0]
    assert out[-1] == pytest.approx(4.0 * math.pi)
    assert np.max(np.abs(np.diff(out))) < 0.1


@given(st.lists(st.lists(angle, min_size=3, max_size=3), min_size=1, max_size=60))
def test_equals_numpy_unwrap_exactly(samples: list[list[float]]) -> None:
    """Sample by sample, the output is numpy.unwrap of the whole series along time, bit for bit
    (the same wrapping of each difference, the corrections summed in the same order)."""
    expected = np.unwrap(np.array(samples), axis=0)
    np.testing.assert_array_equal(unwrap_all(samples), expected)


def test_a_difference_of_exactly_pi_is_kept() -> None:
    """numpy.unwrap's boundary: a step of exactly +pi or -pi is not corrected."""
    samples = [[0.0, 0.0], [math.pi, -math.pi]]
    np.testing.assert_array_equal(unwrap_all(samples), np.unwrap(np.array(samples), axis=0))
    assert unwrap_all(samples)[1].tolist() == [math.pi, -math.pi]


def test_reset_starts_a_new_run() -> None:
    angles = ContinuousAngles(1)
    angles.push((3.0,))
    assert angles.push((-3.0,))[0] == pytest.approx(-3.0 + 2.0 * math.pi)
    angles.reset()
    assert angles.push((-3.0,)) == (-3.0,)


@pytest.mark.parametrize("bad", [(1.0,), (1.0, math.nan), (math.inf, 0.0)])
def test_wrong_count_or_non_finite_is_refused_and_changes_nothing(bad: tuple[float, ...]) -> None:
    angles = ContinuousAngles(2)
    angles.push((3.0, 0.0))
    with pytest.raises(RetargetError):
        angles.push(bad)
    assert angles.push((-3.0, 0.0))[0] == pytest.approx(-3.0 + 2.0 * math.pi)


def test_bad_width_is_refused() -> None:
    with pytest.raises(RetargetError):
        ContinuousAngles(0)
