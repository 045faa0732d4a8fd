"""The server's deadline timer: absolute monotonic deadlines, never early, on both loops."""

from __future__ import annotations

import asyncio
import sys
import time
from collections.abc import Callable

import pytest
import uvloop

from teleop_server.serving.pacing import DeadlineTimer

LOOPS: dict[str, Callable[[], asyncio.AbstractEventLoop]] = {
    "asyncio": asyncio.new_event_loop,
    "uvloop": uvloop.new_event_loop,
}


def _run(factory: Callable[[], asyncio.AbstractEventLoop], coro_fn: Callable[[], object]) -> object:
    loop = factory()
    try:
        return loop.run_until_complete(coro_fn())  # type: ignore[arg-type]
    finally:
        loop.close()


@pytest.mark.parametrize("loop_name", sorted(LOOPS))
@pytest.mark.parametrize("use_timerfd", [True, False])
def test_sleep_until_never_returns_before_the_deadline(loop_name: str, use_timerfd: bool) -> None:
    async def scenario() -> list[int]:
        with DeadlineTimer(asyncio.get_running_loop(), use_timerfd=use_timerfd) as timer:
            start_ns = time.monotonic_ns()
            deadlines = [start_ns + k * 500_000 for k in range(1, 21)]
            early = []
            for deadline_ns in deadlines:
                await timer.sleep_until(deadline_ns)
                early.append(deadline_ns - time.monotonic_ns())
            return early

    early = _run(LOOPS[loop_name], scenario)
    assert isinstance(early, list)
    assert all(gap_ns <= 0 for gap_ns in early)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="timerfd is Linux only")
@pytest.mark.parametrize("loop_name", sorted(LOOPS))
def test_linux_uses_a_timerfd_and_falls_back_on_request(loop_name: str) -> None:
    async def scenario() -> tuple[str, str]:
        loop = asyncio.get_running_loop()
        with DeadlineTimer(loop) as precise, DeadlineTimer(loop, use_timerfd=False) as coarse:
            return precise.kind, coarse.kind

    assert _run(LOOPS[loop_name], scenario) == ("timerfd", "loop timer")


def test_a_past_deadline_returns_at_once_and_a_cancelled_wait_leaves_the_timer_usable() -> None:
    async def scenario() -> bool:
        with DeadlineTimer(asyncio.get_running_loop()) as timer:
            await timer.sleep_until(time.monotonic_ns() - 1_000_000)
            waiting = asyncio.create_task(timer.sleep_until(time.monotonic_ns() + 10**10))
            await asyncio.sleep(0.01)
            waiting.cancel()
            with pytest.raises(asyncio.CancelledError):
                await waiting
            deadline_ns = time.monotonic_ns() + 2_000_000
            await timer.sleep_until(deadline_ns)
            return time.monotonic_ns() >= deadline_ns

    assert _run(uvloop.new_event_loop, scenario) is True
