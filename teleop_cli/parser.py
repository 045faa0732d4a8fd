"""`ArgumentParser`: argparse's parser that raises `UsageError` instead of printing the usage and
exiting, so that every tool's `main(argv) -> int` prints one line and returns `EXIT_USAGE`."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, NoReturn

from teleop_cli.errors import EXIT_USAGE, UsageError
from teleop_cli.output import write_stdout

if TYPE_CHECKING:
    from _typeshed import SupportsWrite


class ArgumentParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are `UsageError` (one line, the tool decides the exit),
    and whose ``--help`` to a reader that is gone (``--help | head -0``) ends quietly."""

    def error(self, message: str) -> NoReturn:
        # "argument --port: ..." becomes "--port: ...", as a configuration model's errors read.
        raise UsageError(message.removeprefix("argument "))

    def _print_message(self, message: str, file: SupportsWrite[str] | None = None) -> None:
        if message and (file is None or file is sys.stdout):
            write_stdout(message)
        else:
            super()._print_message(message, file)


def parse_arguments(
    prog: str,
    parser: argparse.ArgumentParser,
    argv: Sequence[str] | None,
    check: Callable[[argparse.Namespace], None] | None = None,
) -> argparse.Namespace | int:
    """The parsed command line, or the exit status to return: `EXIT_USAGE` after the one-line
    error on stderr (a `UsageError` of the parser or of ``check``), the status of ``--help``."""
    try:
        args = parser.parse_args(argv)
        if check is not None:
            check(args)
    except UsageError as exc:
        print(f"{prog}: error: {exc} (see --help)", file=sys.stderr)
        return EXIT_USAGE
    except SystemExit as exc:  # --help and --version print and "exit": return instead
        return exc.code if isinstance(exc.code, int) else 0
    return args
