"""Standard output to a reader that may stop reading: ``teleop-faults --list | head -1``.

A closed pipe is the reader's choice, not the tool's failure: `write_stdout` writes and flushes,
and when the pipe is closed it points descriptor 1 at /dev/null (so that the interpreter's own
flush at exit cannot fail either) and reports False; the tool then ends quietly with the exit
status its work earned.
"""

from __future__ import annotations

import contextlib
import os
import sys

STDOUT_FD = 1


def write_stdout(text: str) -> bool:
    """Write `text` to stdout and flush it; False (and nothing raised) if the reader is gone."""
    try:
        sys.stdout.write(text)
        sys.stdout.flush()
    except BrokenPipeError:
        silence_stdout()
        return False
    return True


def silence_stdout() -> None:
    """Descriptor 1 to /dev/null: what is left in `sys.stdout`'s buffer is dropped quietly."""
    with contextlib.suppress(OSError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        try:
            os.dup2(devnull, STDOUT_FD)
        finally:
            os.close(devnull)
