"""A source that passes on another's frames, changed: the base of the wrappers of a source (the
duration's cut, `--calibrate-s`'s stillness gate), which keeps the inner source's name and traits
and closes it when closed."""

from __future__ import annotations

import abc
from collections.abc import Iterator

from teleop_server.contracts import Source
from teleop_server.skeleton import SkeletonFrame

__all__ = ["WrappedSource"]


class WrappedSource(abc.ABC):
    """A `Source` of `inner`'s frames, as the subclass's `frames` passes them on."""

    def __init__(self, inner: Source) -> None:
        self._inner = inner
        self.name = inner.name
        self.traits = inner.traits

    def close(self) -> None:
        self._inner.close()

    @abc.abstractmethod
    def frames(self) -> Iterator[SkeletonFrame]:
        """The frames of the inner source, as this wrapper passes them on."""
