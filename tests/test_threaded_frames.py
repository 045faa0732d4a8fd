"""A blocking source's frames in a worker thread: in order, bounded ahead, errors raised to the
loop at their frame, and closing stops the worker and runs the source's own clean-up."""

from __future__ import annotations

import asyncio
import contextlib
import threading
import time
from collections.abc import Iterator

import numpy as np
import pytest

from teleop_server.contracts import SourceTraits
from teleop_server.errors import SourceError
from teleop_server.serving.threaded_frames import DEPTH, source_frames
from teleop_server.skeleton import SkeletonFrame


def _frame(i: int) -> SkeletonFrame:
    return SkeletonFrame(t_s=i * 0.01, joints={"neck": np.array([0.0, 0.0, 2.0])})


class _Slow:
    """A blocking source: each frame takes a little while; records which thread made it."""

    name = "slow"
    traits = SourceTraits(blocking=True)

    def __init__(self, count: int, *, fail_at: int | None = None) -> None:
        self.count = count
        self.fail_at = fail_at
        self.made = 0
        self.threads: set[str] = set()
        self.closed = threading.Event()

    def frames(self) -> Iterator[SkeletonFrame]:
        try:
            for i in range(self.count):
                if i == self.fail_at:
                    raise SourceError(f"frame {i} cannot be read")
                time.sleep(0.002)
                self.threads.add(threading.current_thread().name)
                self.made += 1
                yield _frame(i)
        finally:
            self.closed.set()


async def _take(source: _Slow, count: int) -> list[float]:
    times = []
    async with contextlib.aclosing(source_frames(source)) as frames:
        async for frame in frames:
            times.append(frame.t_s)
            if len(times) == count:
                break
    return times


def test_frames_come_in_order_from_a_worker_thread() -> None:
    source = _Slow(20)
    times = asyncio.run(_take(source, 20))
    assert times == pytest.approx([i * 0.01 for i in range(20)])
    assert source.threads == {"source slow"}
    assert source.closed.is_set()


def test_closing_early_stops_the_worker_a_few_frames_ahead_and_cleans_up() -> None:
    source = _Slow(1000)
    assert len(asyncio.run(_take(source, 5))) == 5
    assert source.closed.wait(5.0)
    assert source.made <= 5 + DEPTH + 1  # never ran away


def test_an_error_of_the_source_is_raised_at_its_frame() -> None:
    source = _Slow(10, fail_at=4)
    with pytest.raises(SourceError, match="frame 4"):
        asyncio.run(_take(source, 10))
    assert source.made == 4
