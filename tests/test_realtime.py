"""The real-time set-up degrades without privileges, says what it obtained, and restores."""

from __future__ import annotations

import gc
import os

import pytest
from pydantic import ValidationError

from lpc.errors import ConfigError
from lpc.realtime import RealtimeSettings, SchedulingReport, realtime_session


def test_everything_off_changes_nothing() -> None:
    gc_was = gc.isenabled()
    affinity = os.sched_getaffinity(0)
    settings = RealtimeSettings(realtime=False)
    with realtime_session(settings) as report:
        assert report.policy == "SCHED_OTHER"
        assert report.mlockall is False
        assert report.gc_frozen is False
        assert report.cpu_dma_latency_us is None
        assert report.cpu_affinity == sorted(affinity)
        assert gc.isenabled() == gc_was
    assert os.sched_getaffinity(0) == affinity


def test_session_freezes_and_restores_the_gc() -> None:
    gc.enable()
    settings = RealtimeSettings(realtime=True, mlock=False, dma_latency=False, priority=1)
    with realtime_session(settings) as report:
        assert report.gc_frozen is True
        assert gc.isenabled() is False
        assert gc.get_freeze_count() > 0
    assert gc.isenabled() is True
    assert gc.get_freeze_count() == 0


def test_full_session_reports_what_it_got_and_restores() -> None:
    """With or without privileges: each step either succeeded or has a note; all is undone."""
    policy_before = os.sched_getscheduler(0)
    affinity = os.sched_getaffinity(0)
    with realtime_session(RealtimeSettings()) as report:
        if report.policy == "SCHED_FIFO":
            assert os.sched_getscheduler(0) == os.SCHED_FIFO
            assert os.sched_getparam(0).sched_priority == report.priority == 80
        else:
            assert any("SCHED_FIFO" in note for note in report.notes)
        if not report.mlockall:
            assert any("mlockall" in note for note in report.notes)
        if report.cpu_dma_latency_us is None:
            assert any("cpu_dma_latency" in note for note in report.notes)
        assert report.cpu_affinity in ([max(affinity)], sorted(affinity))
        assert len(report.notes) == len(set(report.notes))
    assert os.sched_getscheduler(0) == policy_before
    assert os.sched_getaffinity(0) == affinity
    assert gc.isenabled()


def test_explicit_cpu_is_pinned() -> None:
    affinity = os.sched_getaffinity(0)
    cpu = min(affinity)
    settings = RealtimeSettings(cpu=cpu, mlock=False, dma_latency=False, freeze_gc=False)
    with realtime_session(settings) as report:
        assert report.cpu_affinity == [cpu]
        assert os.sched_getaffinity(0) == {cpu}
    assert os.sched_getaffinity(0) == affinity


def test_a_cpu_that_does_not_exist_degrades_with_a_note() -> None:
    settings = RealtimeSettings(realtime=True, cpu=4095, mlock=False, dma_latency=False)
    with realtime_session(settings) as report:
        assert any("affinity" in note for note in report.notes)
        assert report.cpu_affinity == sorted(os.sched_getaffinity(0))


@pytest.mark.parametrize("priority", [0, 100])
def test_priority_outside_1_99_is_refused(priority: int) -> None:
    with pytest.raises(ValidationError):
        RealtimeSettings(priority=priority)


def test_report_validates_its_policy() -> None:
    with pytest.raises(ConfigError, match="policy"):
        SchedulingReport(
            policy="SCHED_RR",
            priority=0,
            mlockall=False,
            cpu_affinity=[0],
            gc_frozen=False,
            cpu_dma_latency_us=None,
        )
