"""`ArgumentParser`: argparse's parser that raises `UsageError` instead of printing the usage and
exiting, so that every tool's `main(argv) -> int` prints one line and returns `EXIT_USAGE`."""

from __future__ import annotations

import argparse
import math
import sys
from typing import TYPE_CHECKING, NoReturn

from teleop_cli.errors import UsageError
from teleop_cli.output import write_stdout

if TYPE_CHECKING:
    from _typeshed import SupportsWrite


class ArgumentParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are `UsageError` (one line, the tool decides the exit),
    and whose ``--help`` to a reader that is gone (``--help | head -0``) ends quietly."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(message)

    def _print_message(self, message: str, file: SupportsWrite[str] | None = None) -> None:
        if message and (file is None or file is sys.stdout):
            write_stdout(message)
        else:
            super()._print_message(message, file)


def require_finite_positive(flag: str, value: float | None) -> None:
    """UsageError naming `flag` unless `value` is None or a finite number > 0 (the words the
    model-based command lines use for the same rule)."""
    if value is not None and not (math.isfinite(value) and value > 0):
        raise UsageError(f"{flag}: must be a finite number > 0, got {value:g}")
