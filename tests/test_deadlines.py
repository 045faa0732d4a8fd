"""The deadline accounting of a run on a fake clock: misses, the consecutive count, skipped
releases inside and past the run, and the timeout fault due exactly once, at N missed cycles."""

from __future__ import annotations

import pytest

from lpc.clock import FakeClock
from lpc.deadlines import END, Deadlines
from lpc.errors import ConfigError
from lpc.timer import PeriodicTimer

PERIOD_NS = 2_000_000
ON_TIME_NS = 100_000


def run_ticks(
    exec_ns: list[int], *, duration_ticks: int | None = None, fault_after: int | None = None
) -> tuple[Deadlines, list[int], list[bool]]:
    """Tick until END (or the script is used up), each tick taking exec_ns[k]; the releases run
    and what `account` returned for each."""
    clock = FakeClock(start_ns=1_000_000_000)
    deadlines = Deadlines(
        PeriodicTimer(PERIOD_NS, clock=clock),
        duration_ns=None if duration_ticks is None else duration_ticks * PERIOD_NS,
        fault_after_misses=fault_after,
    )
    deadlines.start(clock.now_ns())
    releases, due = [], []
    for work_ns in exec_ns:
        release = deadlines.wait()
        if release == END:
            break
        clock.advance(work_ns)
        releases.append(release)
        due.append(deadlines.account(release, clock.now_ns()))
    return deadlines, releases, due


def test_the_period_is_the_timers() -> None:
    assert Deadlines(PeriodicTimer(400_000, clock=FakeClock())).period_ns == 400_000


def test_misses_and_the_longest_run_of_them_are_counted() -> None:
    late = PERIOD_NS + 1_000  # ends after the next release, but less than a period after it
    script = [ON_TIME_NS, late, late, ON_TIME_NS, late, ON_TIME_NS, ON_TIME_NS]
    deadlines, _, due = run_ticks(script)
    assert deadlines.deadline_misses == 3
    assert deadlines.max_consecutive_misses == 2
    assert deadlines.consecutive_misses == 0
    assert deadlines.skipped_releases == 0
    assert due == [False] * len(script)


def test_an_end_exactly_at_the_next_release_is_not_a_miss() -> None:
    deadlines, _, _ = run_ticks([PERIOD_NS, ON_TIME_NS])
    assert deadlines.deadline_misses == 0


def test_the_fault_is_due_once_at_the_nth_missed_cycle() -> None:
    late = PERIOD_NS + 1_000
    deadlines, _, due = run_ticks([late] * 6, fault_after=3)
    assert due == [False, False, True, False, False, False]
    assert deadlines.fault_due
    assert deadlines.fault_detail == "3 consecutive missed cycles"


def test_skipped_releases_count_as_missed_cycles() -> None:
    """One overrun of 2.5 periods: one late tick and two releases skipped, three lost cycles; the
    fault after 3 comes due at the next tick, after 4 it does not."""
    script = [ON_TIME_NS, 5_100_000, ON_TIME_NS, ON_TIME_NS]
    deadlines, releases, due = run_ticks(script, fault_after=3)
    assert due == [False, False, True, False]
    assert deadlines.skipped_releases == 2
    assert releases[2] - releases[1] == 3 * PERIOD_NS
    _, _, due = run_ticks(script, fault_after=4)
    assert not any(due)


def test_an_on_time_tick_resets_the_count_of_missed_cycles() -> None:
    late = PERIOD_NS + 1_000
    _, _, due = run_ticks([late, late, ON_TIME_NS, late, late, ON_TIME_NS], fault_after=3)
    assert not any(due)


def test_the_run_ends_at_its_duration_and_skips_past_it_are_not_its() -> None:
    """The second-to-last tick overruns past the end: the releases it skips beyond the run's end
    are not counted, so ticks + skipped_releases is the run's releases."""
    script = [ON_TIME_NS] * 8 + [5_100_000] + [ON_TIME_NS] * 10
    deadlines, releases, _ = run_ticks(script, duration_ticks=10)
    assert len(releases) == 9
    assert deadlines.skipped_releases == 1
    assert len(releases) + deadlines.skipped_releases == deadlines.duration_ticks == 10


@pytest.mark.parametrize("kwargs", [{"duration_ns": 0}, {"fault_after_misses": 0}])
def test_bad_settings_are_refused(kwargs: dict[str, int]) -> None:
    with pytest.raises(ConfigError):
        Deadlines(PeriodicTimer(PERIOD_NS, clock=FakeClock()), **kwargs)  # type: ignore[arg-type]
