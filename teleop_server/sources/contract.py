"""What every skeleton source is (the one contract the server, the worker thread and the wrappers
read): a `name`, its declared `traits`, and `frames()`.

- `SourceTraits.blocking`: `frames()` blocks on I/O or computation (a camera, the pose model):
  the server runs it in a worker thread (`teleop_server.threaded_frames`);
- `SourceTraits.live`: the frames come in real time (a camera, a video played at its rate): the
  server does not pace them;
- `SourceTraits.replayable`: `frames()` starts again from the first frame (`--loop-source`); a
  camera that ended does not.

A recording or the synthetic operator is `RECORDED` (none of the first two, replayable). A
wrapper (`--duration` on a file, the stillness gate) declares its inner source's traits.
(ROS 2 commands are another kind of source, `teleop_server.server.LiveSource`: items pushed as
they arrive, not frames pulled.)
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from teleop_server.skeleton import SkeletonFrame

__all__ = ["RECORDED", "Source", "SourceTraits"]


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
