"""A measurement command's line: its configuration model's flags and file, parsed once.

`command_main` is a command's `main`, the way `teleop-server` does it: the validated
configuration run, or the status to return at once (`parsed_config`: the one-line usage error on
stderr, ``--help`` or ``--print-config`` printed).
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from typing import TypeVar

from pydantic import BaseModel

from teleop_cli.errors import EXIT_USAGE, UsageError
from teleop_cli.model_cli import ModelCommandLine
from teleop_cli.output import write_stdout

ConfigT = TypeVar("ConfigT", bound=BaseModel)
EXIT_OK = 0


def parsed_config(
    command_line: ModelCommandLine[ConfigT], argv: Sequence[str] | None
) -> ConfigT | int:
    """The configuration of `argv`, or the exit status: `EXIT_USAGE` after the one-line error on
    stderr, `EXIT_OK` after ``--help`` or ``--print-config`` (the effective configuration as
    TOML) printed."""
    try:
        parsed = command_line.parse(argv)
    except UsageError as exc:
        print(f"{command_line.prog}: error: {exc} (see --help)", file=sys.stderr)
        return EXIT_USAGE
    except SystemExit as exc:  # --help prints and "exits": return instead
        return exc.code if isinstance(exc.code, int) else EXIT_OK
    if parsed.print_config:
        write_stdout(command_line.as_toml(parsed.config))
        return EXIT_OK
    return parsed.config


def command_main(
    command_line: ModelCommandLine[ConfigT],
    run: Callable[[ConfigT], int],
    argv: Sequence[str] | None,
) -> int:
    """`run`'s status with the configuration of `argv`, or `parsed_config`'s status."""
    config = parsed_config(command_line, argv)
    if isinstance(config, int):
        return config
    return run(config)
