"""Exceptions of the command-line plumbing shared by every tool.

Error tree::

    CommandLineError          root
    └── UsageError            a bad command line, flag value or configuration file: the tool
                              prints the one-line message and exits with `EXIT_USAGE` (2)
"""

from __future__ import annotations

EXIT_USAGE = 2
"""The exit status of a usage error, and of nothing else (argparse's convention)."""


class CommandLineError(Exception):
    """Root of every error of teleop_cli."""


class UsageError(CommandLineError):
    """A command line, flag value or configuration file that cannot be run; one line."""
