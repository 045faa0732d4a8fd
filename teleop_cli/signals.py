"""SIGINT and SIGTERM as one clean way to stop a command.

Inside `interrupt_on_signals()` both signals raise `Interrupted` (a KeyboardInterrupt that knows
which signal it was) in the main thread, so a command stops what it does in one place, says what
was done and exits with `interrupted_status` (128 + the signal number, as a shell reports a
process a signal ended). Outside it the previous handlers are back.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from types import FrameType

HANDLED = (signal.SIGINT, signal.SIGTERM)


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM arrived; `signum` says which."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name


def _raise(signum: int, frame: FrameType | None) -> None:
    raise Interrupted(signum)


@contextlib.contextmanager
def interrupt_on_signals() -> Iterator[None]:
    """SIGINT and SIGTERM raise `Interrupted` inside the block (in the main thread only:
    elsewhere, where Python runs no signal handler, the block runs as it is)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {sig: signal.signal(sig, _raise) for sig in HANDLED}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def signal_name(exc: KeyboardInterrupt) -> str:
    """SIGINT or SIGTERM: which signal `exc` stands for (a plain KeyboardInterrupt is SIGINT)."""
    return exc.name if isinstance(exc, Interrupted) else "SIGINT"


def interrupted_status(exc: KeyboardInterrupt) -> int:
    """128 + the signal number: the exit status of a command `exc` stopped."""
    signum = exc.signum if isinstance(exc, Interrupted) else int(signal.SIGINT)
    return 128 + signum
