"""The override in force and its fail-safe (`lpc.override`)."""

from __future__ import annotations

import pytest

from lpc.override import BRAKE_SCALE_MIN, OverrideInForce, limit_scales

MS = 1_000_000


def test_without_an_override_observer_the_robot_runs_at_full_speed() -> None:
    override = OverrideInForce(200.0)
    override.check(10_000 * MS)
    assert override.pct == 100.0
    assert override.fraction == 1.0
    assert override.summary(10_000 * MS).time_below_100_s == 0.0


def test_the_lowest_of_the_observers_overrides_is_in_force() -> None:
    override = OverrideInForce(200.0)
    override.receive(1, 1, 80.0, 0)
    override.receive(2, 1, 40.0, 0)
    assert override.pct == 40.0
    override.receive(2, 2, 90.0, MS)
    assert override.pct == 80.0
    assert override.updates == 3


def test_a_silent_observer_brings_the_fail_safe_until_a_new_override() -> None:
    override = OverrideInForce(200.0)
    override.receive(1, 1, 70.0, 0)
    override.check(200 * MS)  # exactly the timeout: not yet
    assert override.pct == 70.0
    override.check(201 * MS)
    assert override.pct == 0.0
    assert override.timeouts == 1
    override.check(500 * MS)
    assert override.pct == 0.0  # latched, counted once
    assert override.timeouts == 1
    override.receive(1, 2, 60.0, 600 * MS)
    assert override.pct == 60.0


def test_a_disconnect_of_an_override_observer_brings_the_fail_safe() -> None:
    override = OverrideInForce(200.0)
    override.receive(1, 1, 100.0, 0)
    override.gone(1, 5 * MS)
    assert override.pct == 0.0
    assert override.disconnects == 1


def test_a_reading_only_observer_that_leaves_changes_nothing() -> None:
    override = OverrideInForce(200.0)
    override.gone(3, 5 * MS)
    assert override.pct == 100.0
    assert override.disconnects == 0


def test_a_non_increasing_seq_is_stale_and_does_not_count_as_life() -> None:
    override = OverrideInForce(200.0)
    override.receive(1, 5, 50.0, 0)
    override.receive(1, 5, 10.0, 150 * MS)
    assert override.pct == 50.0
    assert override.stale == 1
    override.check(250 * MS)  # the stale message did not refresh the timeout
    assert override.pct == 0.0


def test_time_below_full_and_the_minimum_are_accounted() -> None:
    override = OverrideInForce(1000.0)
    override.receive(1, 1, 30.0, 100 * MS)
    override.receive(1, 2, 100.0, 400 * MS)
    override.receive(1, 3, 50.0, 900 * MS)
    summary = override.summary(1000 * MS)
    assert summary.time_below_100_s == pytest.approx(0.4)
    assert summary.min_pct == 30.0
    assert summary.final_pct == 50.0
    assert summary.as_dict()["updates"] == 3


def test_limit_scales_keep_a_braking_floor() -> None:
    assert limit_scales(1.0) == (1.0, 1.0)
    assert limit_scales(0.8) == (0.8, 0.8)
    assert limit_scales(0.0) == (0.0, BRAKE_SCALE_MIN)
    assert limit_scales(0.009) == (0.0, BRAKE_SCALE_MIN)  # below 1 %: a stop
    assert limit_scales(2.0) == (1.0, 1.0)


def test_timeout_must_be_positive() -> None:
    with pytest.raises(ValueError):
        OverrideInForce(0.0)
