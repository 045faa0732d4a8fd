"""A source's frames as an async iterator, computed in a worker thread when they take time.

Most sources hand out frames in microseconds (a recording in memory, the synthetic operator); the
server iterates them on its event loop. A source whose ``traits.blocking`` is set (a camera or a
video: decoding and a pose estimate, tens of milliseconds a frame) is iterated in a worker thread
instead, so that the event loop keeps serving its clients, its timers and its signals while an image
is estimated. The worker runs at most `DEPTH` frames ahead of the loop: it then waits rather than
queueing (a live source, the camera, drops its stale images itself, see
`teleop_server.sources.vision.latest`). An error of the source in the worker is raised to the loop
at the frame where it happened."""

from __future__ import annotations

import asyncio
import contextlib
import threading
from collections.abc import AsyncGenerator, Iterator

from teleop_server.contracts import Source
from teleop_server.skeleton import SkeletonFrame

__all__ = ["DEPTH", "ThreadedFrames", "source_frames"]

DEPTH = 2
"""Frames the worker may have computed that the loop has not taken yet."""
STOP_POLL_S = 0.1
"""How often a worker that waits for the loop looks whether it should stop."""
JOIN_TIMEOUT_S = 5.0
"""How long closing waits for the worker's current frame (a camera read times out sooner)."""


class _End:
    """The worker's last item: the frames ended, or failed with `error`."""

    __slots__ = ("error",)

    def __init__(self, error: BaseException | None) -> None:
        self.error = error


class ThreadedFrames:
    """`async for frame in ThreadedFrames(frames)`: `frames` runs in a worker thread."""

    def __init__(self, frames: Iterator[SkeletonFrame], *, name: str = "frames") -> None:
        self._frames = frames
        self._name = name
        self._queue: asyncio.Queue[SkeletonFrame | _End] = asyncio.Queue()
        self._room = threading.Semaphore(DEPTH)
        self._stop = threading.Event()
        self._loop: asyncio.AbstractEventLoop | None = None
        self._thread: threading.Thread | None = None
        self._ended = False

    def __aiter__(self) -> ThreadedFrames:
        return self

    async def __anext__(self) -> SkeletonFrame:
        if self._ended:
            raise StopAsyncIteration
        if self._thread is None:
            self._loop = asyncio.get_running_loop()
            self._thread = threading.Thread(
                target=self._work, name=f"source {self._name}", daemon=True
            )
            self._thread.start()
        item = await self._queue.get()
        if isinstance(item, _End):
            self._ended = True
            if item.error is not None:
                raise item.error
            raise StopAsyncIteration
        self._room.release()
        return item

    def _deliver(self, item: SkeletonFrame | _End) -> None:
        loop = self._loop
        if loop is None or loop.is_closed():
            return
        with contextlib.suppress(RuntimeError):  # the loop closed: nobody waits any more
            loop.call_soon_threadsafe(self._queue.put_nowait, item)

    def _work(self) -> None:
        error: BaseException | None = None
        try:
            while not self._stop.is_set():
                while not self._room.acquire(timeout=STOP_POLL_S):
                    if self._stop.is_set():
                        return
                frame = next(self._frames, None)
                if frame is None:
                    return
                self._deliver(frame)
        except Exception as exc:
            error = exc
        finally:
            close = getattr(self._frames, "close", None)
            if close is not None:
                try:
                    close()
                except Exception as exc:  # the source's own clean-up failed
                    error = error or exc
            self._deliver(_End(error))

    async def aclose(self) -> None:
        """Stop the worker after its current frame and wait for it (bounded)."""
        self._ended = True
        self._stop.set()
        thread = self._thread
        if thread is not None and thread.is_alive():
            await asyncio.to_thread(thread.join, JOIN_TIMEOUT_S)


async def source_frames(source: Source) -> AsyncGenerator[SkeletonFrame, None]:
    """The source's frames, from a worker thread for a source whose traits say it blocks."""
    if source.traits.blocking:
        threaded = ThreadedFrames(source.frames(), name=source.name)
        try:
            async for frame in threaded:
                yield frame
        finally:
            await threaded.aclose()
    else:
        for frame in source.frames():
            yield frame
