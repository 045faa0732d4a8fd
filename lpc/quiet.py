"""Keep a C library's own prints off the terminal: `c_stderr_silenced()` points file descriptor 2
at /dev/null for the time of a block (pybullet prints its build time there when imported, from C,
past Python's `sys.stderr`)."""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator

STDERR_FD = 2


@contextlib.contextmanager
def c_stderr_silenced() -> Iterator[None]:
    """Descriptor 2 goes to /dev/null inside the block and is restored after it. Python's own
    `sys.stderr` is flushed first so that nothing written before the block is lost."""
    with contextlib.suppress(OSError, ValueError):
        sys.stderr.flush()
    try:
        saved = os.dup(STDERR_FD)
    except OSError:  # no descriptor 2 at all: nothing to keep quiet
        yield
        return
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        try:
            os.dup2(devnull, STDERR_FD)
        finally:
            os.close(devnull)
        yield
    finally:
        os.dup2(saved, STDERR_FD)
        os.close(saved)
