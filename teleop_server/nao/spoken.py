"""Where the recognised utterances come from: a commands file (read and checked before the
stream starts) or standard input (read line by line as it arrives, by a thread).

`SpokenFeed.due(elapsed_s)` hands out, in time order, the utterances whose time has come on the
stream's clock (seconds since its first frame). From standard input a bad line cannot stop a
stream already running: it is logged (one line) and skipped; a time already past applies at the
next frame (``0 altxatu`` typed live acts at once).
"""

from __future__ import annotations

import collections
import logging
import queue
import threading
from collections.abc import Iterable
from typing import TextIO

from teleop_server.nao.commands import SpokenLine, parse_line

logger = logging.getLogger("teleop_server")


class SpokenFeed:
    """Utterances in time order; `due` takes those whose time has come."""

    __slots__ = ("_incoming", "_pending", "_reader")

    def __init__(self, lines: Iterable[SpokenLine] = ()) -> None:
        self._pending = collections.deque(sorted(lines, key=lambda line: line.t_s))
        self._incoming: queue.SimpleQueue[SpokenLine] = queue.SimpleQueue()
        self._reader: threading.Thread | None = None

    @classmethod
    def from_stream(cls, stream: TextIO, name: str = "<stdin>") -> SpokenFeed:
        """A feed that reads `stream` in a daemon thread until its end."""
        feed = cls()
        feed._reader = threading.Thread(
            target=feed._read, args=(stream, name), name="spoken-commands", daemon=True
        )
        feed._reader.start()
        return feed

    def _read(self, stream: TextIO, name: str) -> None:
        for number, line in enumerate(stream, start=1):
            try:
                spoken = parse_line(line)
            except ValueError as exc:
                logger.warning("%s:%d: %s: line skipped", name, number, exc)
                continue
            if spoken is not None:
                self._incoming.put(spoken)

    def due(self, elapsed_s: float) -> list[SpokenLine]:
        """The utterances at or before `elapsed_s`, oldest first (each handed out once)."""
        pending = self._pending
        arrived = False
        while True:
            try:
                pending.append(self._incoming.get_nowait())
            except queue.Empty:
                break
            arrived = True
        if arrived:
            self._pending = pending = collections.deque(sorted(pending, key=lambda s: s.t_s))
        out = []
        while pending and pending[0].t_s <= elapsed_s:
            out.append(pending.popleft())
        return out
