"""What the server needs of its parts: a skeleton source (`Source`, or a `LiveSource` for ROS 2)
and the robot's retargeting pipeline (`FramePipeline`).

Every frame source (the one contract the server, the worker thread and the wrappers read) has a
`name`, its declared `traits`, and `frames()`.

- `SourceTraits.blocking`: `frames()` blocks on I/O or computation (a camera, the pose model):
  the server runs it in a worker thread (`teleop_server.serving.threaded_frames`);
- `SourceTraits.live`: the frames come in real time (a camera, a video played at its rate): the
  server does not pace them;
- `SourceTraits.replayable`: `frames()` starts again from the first frame (`--loop-source`); a
  camera that ended does not.

A recording or the synthetic operator is `RECORDED` (none of the first two, replayable). A
wrapper (`--duration` on a file, the stillness gate) declares its inner source's traits.
ROS 2 is the other kind of source, a `LiveSource`: an async iterator of items as they arrive (a
skeleton frame or a ready joint command), not frames pulled. The server iterates every source the
same way, as an async iterator (`teleop_server.serving.server`).
"""

from __future__ import annotations

from collections.abc import AsyncGenerator, Iterator, Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from protocol import Mode
from teleop_server.skeleton import SkeletonFrame

__all__ = ["RECORDED", "FramePipeline", "LiveSource", "Source", "SourceTraits"]


@dataclass(frozen=True, slots=True)
class SourceTraits:
    """How the server runs a source (the module docstring)."""

    blocking: bool = False
    live: bool = False
    replayable: bool = True


RECORDED = SourceTraits()
"""A recording or the synthetic operator: paced by the server, in its loop, replayable."""


@runtime_checkable
class Source(Protocol):
    """A stream of skeleton frames in order of `t_s`."""

    @property
    def name(self) -> str: ...

    @property
    def traits(self) -> SourceTraits: ...

    def frames(self) -> Iterator[SkeletonFrame]:
        """The frames from the first one; every call starts again (for looping)."""
        ...

    def close(self) -> None:
        """Release what the source holds (a camera, the pose model's threads); idempotent."""
        ...


@runtime_checkable
class LiveSource(Protocol):
    """A source whose items arrive when they arrive (ROS 2): ``async for item in source``, a
    skeleton frame or a ready packet (mode, six values) each, until the source is stopped; the
    iteration's end logs the `summary` and closes the source."""

    @property
    def name(self) -> str: ...

    def __aiter__(self) -> AsyncGenerator[SkeletonFrame | tuple[Mode, tuple[float, ...]], None]:
        """The items (an async generator: the server closes it when it stops)."""
        ...

    def summary(self) -> str: ...

    def close(self) -> None: ...


class FramePipeline(Protocol):
    """What the server needs of the retargeting pipeline: the packets (mode, six values) of one
    frame, in the order they go out; none for a frame without values."""

    def packets(self, frame: SkeletonFrame) -> Sequence[tuple[Mode, tuple[float, ...]]]: ...

    def describe_retargeting(self) -> str:
        """What the start line says of the retargeting: the robot, what it sends, the heading
        (``robot comau, mode joints, arm left, same heading, wrist continuous (band 10°)``)."""
        ...

    def describe_needs(self) -> str:
        """What a frame must hold to give values (``the neck, both shoulders and the left
        hand``): the reason the shutdown gives for a run without packets."""
        ...

    def describe_filter(self) -> str:
        """The filter as it runs, in the units of the values it filters (for the log)."""
        ...

    def summary(self) -> str | None:
        """One line for the shutdown log (the NAO's commands), or None: nothing to add."""
        ...
