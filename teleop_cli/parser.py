"""`ArgumentParser`: argparse's parser that raises `UsageError` instead of printing the usage and
exiting, so that every tool's `main(argv) -> int` prints one line and returns `EXIT_USAGE`."""

from __future__ import annotations

import argparse
from typing import NoReturn

from teleop_cli.errors import UsageError


class ArgumentParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are `UsageError` (one line, the tool decides the exit)."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(message)
