"""The periodic timer: absolute releases, late ticks, skipped releases (no burst), on a fake clock;
and a smoke run on the real clock that checks counts and order only, never times."""

from __future__ import annotations

import pytest

from lpc.clock import (
    HAVE_TIMERFD,
    FakeClock,
    NanosleepClock,
    SleepClock,
    TimerfdClock,
    monotonic_ns,
    sleep_until_ns,
)
from lpc.errors import ConfigError
from lpc.timer import METHODS, PeriodicTimer

PERIOD_NS = 2_000_000
SPIN_NS = 100_000


def make_timer(start_ns: int = 1_000_000_000) -> tuple[PeriodicTimer, FakeClock]:
    clock = FakeClock(start_ns)
    timer = PeriodicTimer(PERIOD_NS, clock=clock, spin_ns=SPIN_NS)
    timer.start()
    return timer, clock


def test_releases_are_absolute_multiples_of_the_period() -> None:
    timer, clock = make_timer()
    t0 = timer.t0_ns
    releases = []
    for _ in range(5):
        releases.append(timer.wait())
        clock.advance(300_000)  # the tick's work, well within the period
    assert releases == [t0 + k * PERIOD_NS for k in range(5)]
    assert timer.skipped_releases == 0
    assert timer.late_ticks == 0
    assert timer.ticks == 5


def test_wait_sleeps_until_the_spin_margin_then_spins_to_the_release() -> None:
    timer, clock = make_timer()
    timer.wait()  # release 0 is now: no sleep, no spin
    assert (clock.sleeps, clock.spins) == (0, 0)
    clock.advance(500_000)
    release = timer.wait()
    assert (clock.sleeps, clock.spins) == (1, 1)
    assert clock.now_ns() == release


def test_work_does_not_accumulate_drift() -> None:
    """A varying execution time changes nothing in the release times."""
    timer, clock = make_timer()
    t0 = timer.t0_ns
    for k in range(100):
        assert timer.wait() == t0 + k * PERIOD_NS
        clock.advance(100_000 + (k * 37_000) % 1_500_000)


def test_late_within_a_period_runs_at_once_without_skipping() -> None:
    timer, clock = make_timer()
    t0 = timer.t0_ns
    timer.wait()
    clock.advance(PERIOD_NS + 700_000)  # overran release 1 by 0.7 ms
    sleeps = clock.sleeps
    assert timer.wait() == t0 + PERIOD_NS  # release 1, late, run now
    assert clock.sleeps == sleeps  # no sleep: it is already past
    assert timer.late_ticks == 1
    assert timer.skipped_releases == 0
    assert timer.wait() == t0 + 2 * PERIOD_NS  # and back on schedule


def test_overrun_skips_the_lost_releases_and_never_bursts() -> None:
    timer, clock = make_timer()
    t0 = timer.t0_ns
    timer.wait()  # release 0
    clock.advance(3 * PERIOD_NS + 500_000)  # a stall: now = release 3 + 0.5 ms
    release = timer.wait()
    # Releases 1, 2, 3 can no longer be met: skipped; the timer waits for release 4.
    assert release == t0 + 4 * PERIOD_NS
    assert clock.now_ns() == release
    assert timer.skipped_releases == 3
    assert timer.wait() == t0 + 5 * PERIOD_NS
    assert timer.ticks == 3
    assert timer.skipped_releases == 3


def test_overrun_landing_exactly_on_a_release_runs_it() -> None:
    timer, clock = make_timer()
    t0 = timer.t0_ns
    timer.wait()
    clock.advance(2 * PERIOD_NS)  # now == release 2 exactly, release 1 is a period past
    assert timer.wait() == t0 + 2 * PERIOD_NS
    assert timer.skipped_releases == 1


@pytest.mark.parametrize("stall_periods", [2, 3, 7, 50])
def test_skipped_count_is_exact_for_any_stall(stall_periods: int) -> None:
    """Stalled from release 0 to just past release `stall_periods`: releases 1..stall_periods
    are lost (release 1 is more than a period late), the next one is waited for."""
    timer, clock = make_timer()
    t0 = timer.t0_ns
    timer.wait()
    clock.advance(stall_periods * PERIOD_NS + 1)
    assert timer.wait() == t0 + (stall_periods + 1) * PERIOD_NS
    assert timer.skipped_releases == stall_periods


def test_explicit_t0_in_the_future_is_waited_for() -> None:
    clock = FakeClock(0)
    timer = PeriodicTimer(PERIOD_NS, clock=clock, spin_ns=0, method="nanosleep")
    timer.start(t0_ns=5 * PERIOD_NS)
    assert timer.wait() == 5 * PERIOD_NS
    assert clock.now_ns() == 5 * PERIOD_NS
    assert clock.spins == 0


def test_wait_before_start_starts_now() -> None:
    clock = FakeClock(42)
    timer = PeriodicTimer(PERIOD_NS, clock=clock)
    assert timer.wait() == 42


def test_methods_without_spin_do_not_spin() -> None:
    timer = PeriodicTimer(PERIOD_NS, clock=FakeClock(), method="sleep", spin_ns=SPIN_NS)
    assert timer.spin_ns == 0


@pytest.mark.parametrize(
    ("period_ns", "spin_ns"), [(0, 0), (-1, 0), (PERIOD_NS, PERIOD_NS), (PERIOD_NS, -5)]
)
def test_bad_configuration_is_refused(period_ns: int, spin_ns: int) -> None:
    with pytest.raises(ConfigError):
        PeriodicTimer(period_ns, clock=FakeClock(), spin_ns=spin_ns)


def test_unknown_method_is_refused() -> None:
    with pytest.raises(ConfigError):
        PeriodicTimer(PERIOD_NS, method="busy-loop")  # type: ignore[arg-type]


def test_fake_clock_does_not_go_back() -> None:
    clock = FakeClock(100)
    clock.sleep_until_ns(50)
    assert clock.now_ns() == 100
    with pytest.raises(ConfigError):
        clock.advance(-1)


@pytest.mark.parametrize("method", METHODS)
def test_real_clock_smoke_50_ticks(method: str) -> None:
    """50 ticks at 2 ms on the real clock: releases strictly increase by whole periods and
    each tick starts at or after its release (counts and order only, no timing figure)."""
    if method.startswith("timerfd") and not HAVE_TIMERFD:
        pytest.skip("no timerfd here")
    timer = PeriodicTimer(PERIOD_NS, method=method)  # type: ignore[arg-type]
    t0 = timer.start()
    previous = None
    for _ in range(50):
        release = timer.wait()
        assert monotonic_ns() >= release
        assert (release - t0) % PERIOD_NS == 0
        if previous is not None:
            assert release > previous
        previous = release
    assert timer.ticks == 50
    assert previous is not None
    assert timer.ticks + timer.skipped_releases == (previous - t0) // PERIOD_NS + 1
    close = getattr(timer.clock, "close", None)
    if close is not None:
        close()


@pytest.mark.parametrize("factory", [NanosleepClock, SleepClock])
def test_real_sleeps_return_at_or_after_the_deadline(factory: type[NanosleepClock]) -> None:
    clock = factory()
    for _ in range(5):
        deadline = clock.now_ns() + 300_000
        clock.sleep_until_ns(deadline)
        assert clock.now_ns() >= deadline
    clock.sleep_until_ns(clock.now_ns() - 1_000_000)  # in the past: returns at once


@pytest.mark.skipif(not HAVE_TIMERFD, reason="no timerfd here")
def test_timerfd_sleep_returns_at_or_after_the_deadline() -> None:
    with TimerfdClock() as clock:
        for _ in range(5):
            deadline = clock.now_ns() + 300_000
            clock.sleep_until_ns(deadline)
            assert clock.now_ns() >= deadline


def test_module_sleep_until_ns() -> None:
    deadline = monotonic_ns() + 200_000
    sleep_until_ns(deadline)
    assert monotonic_ns() >= deadline


def test_before_spin_runs_after_each_sleep_and_never_when_late_or_inside_the_spin() -> None:
    timer, clock = make_timer()
    calls: list[int] = []
    timer.before_spin = lambda: calls.append(clock.now_ns())
    first = timer.wait()  # release 0 is now: nothing to wait for, no spin
    assert calls == []
    clock.advance(300_000)
    second = timer.wait()
    assert calls == [second - SPIN_NS]  # at the end of the sleep, before the spin
    assert second == first + PERIOD_NS
    clock.advance(PERIOD_NS - SPIN_NS // 2)  # woken inside the next spin window: no time
    third = timer.wait()
    assert len(calls) == 1 and clock.spins == 2 and third == second + PERIOD_NS
    clock.advance(PERIOD_NS + 500_000)  # late for the next release: run at once
    timer.wait()
    assert len(calls) == 1


def test_before_spin_is_not_called_without_a_spin() -> None:
    clock = FakeClock(1_000_000_000)
    timer = PeriodicTimer(PERIOD_NS, clock=clock, method="nanosleep")
    calls: list[int] = []
    timer.before_spin = lambda: calls.append(1)
    timer.start()
    for _ in range(3):
        timer.wait()
        clock.advance(100_000)
    assert calls == []
