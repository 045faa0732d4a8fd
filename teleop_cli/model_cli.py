"""`ModelCommandLine`: one pydantic configuration model as a tool's command line and TOML file.

The model is the single source: the parser's flags are generated from its fields (``flags``), a
``--config FILE`` holds the same fields by name, and the effective configuration is the model's
defaults, overridden by the file, overridden by the flags given. ``--print-config`` asks for that
configuration as TOML. Every error is one line that names what the user wrote: the flag
(``--duration: must be a finite number > 0, got inf``) or the file and its key
(``run.toml: duration_s: ...``).
"""

from __future__ import annotations

import argparse
import difflib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Generic, TypeVar

from pydantic import BaseModel, ValidationError

from teleop_cli.errors import UsageError
from teleop_cli.flags import (
    argument_options,
    flag_name,
    flag_of,
    is_number_error,
    range_phrase,
    shown_input,
)
from teleop_cli.parser import ArgumentParser
from teleop_cli.toml_file import model_as_toml, read_table

ModelT = TypeVar("ModelT", bound=BaseModel)

# Namespace attributes of the two flags that are not fields (never a field's name: a leading _).
_CONFIG_DEST = "_config_path"
_PRINT_DEST = "_print_config"


@dataclass(frozen=True, slots=True, kw_only=True)
class Parsed(Generic[ModelT]):
    """A parsed command line: the validated configuration and whether to only print it."""

    config: ModelT
    print_config: bool


class ModelCommandLine(Generic[ModelT]):
    """The command line of a tool configured by ``model``."""

    def __init__(
        self,
        model: type[ModelT],
        *,
        prog: str,
        description: str,
        epilog: str | None = None,
    ) -> None:
        self.model = model
        self.prog = prog
        self._description = description
        self._epilog = epilog

    def build_parser(self) -> ArgumentParser:
        """The parser: ``--config``, ``--print-config`` and one flag per field of the model."""
        parser = ArgumentParser(prog=self.prog, description=self._description, epilog=self._epilog)
        parser.add_argument(
            "--config",
            dest=_CONFIG_DEST,
            type=Path,
            metavar="FILE",
            default=argparse.SUPPRESS,
            help="read the configuration from this TOML file (keys: the names --print-config "
            "shows); flags given override it",
        )
        parser.add_argument(
            "--print-config",
            dest=_PRINT_DEST,
            action="store_true",
            default=argparse.SUPPRESS,
            help="print the effective configuration as TOML and exit",
        )
        groups: dict[str, argparse._ArgumentGroup] = {}
        for field, info in self.model.model_fields.items():
            name, options = argument_options(field, info)
            group = flag_of(field, info).group
            if group is None:
                parser.add_argument(name, **options)
            else:
                if group not in groups:
                    groups[group] = parser.add_argument_group(group)
                groups[group].add_argument(name, **options)
        return parser

    def parse(self, argv: Sequence[str] | None) -> Parsed[ModelT]:
        """The validated configuration of a command line; `UsageError` (one line) if bad."""
        given = dict(vars(self.build_parser().parse_args(argv)))
        path: Path | None = given.pop(_CONFIG_DEST, None)
        print_config = bool(given.pop(_PRINT_DEST, False))
        from_file = read_table(path) if path is not None else {}
        return Parsed(config=self.validate(given, from_file, path), print_config=print_config)

    def validate(
        self,
        from_flags: Mapping[str, Any],
        from_file: Mapping[str, Any] | None = None,
        path: Path | None = None,
    ) -> ModelT:
        """The model of the file's values overridden by the flags'; `UsageError` if bad."""
        file_values = dict(from_file or {})
        try:
            return self.model.model_validate({**file_values, **from_flags})
        except ValidationError as exc:
            raise UsageError(self._describe(exc, from_flags, file_values, path)) from exc

    def flag(self, field: str) -> str:
        """The flag that sets ``field``."""
        return flag_name(field, self.model.model_fields[field])

    def as_toml(self, config: ModelT) -> str:
        """``config`` as a TOML file that ``--config`` reads back."""
        return model_as_toml(config, title=f"{self.prog} configuration (--print-config)")

    def _describe(
        self,
        exc: ValidationError,
        from_flags: Mapping[str, Any],
        from_file: Mapping[str, Any],
        path: Path | None,
    ) -> str:
        fields = self.model.model_fields
        parts: list[str] = []
        for error in exc.errors():
            message = str(error["msg"]).removeprefix("Value error, ")
            field = str(error["loc"][0]) if error["loc"] else None
            if field is None:
                parts.append(message)
                continue
            if field not in fields:  # only a file can name a field that does not exist
                close = difflib.get_close_matches(field, list(fields), n=1)
                hint = f" (did you mean {close[0]}?)" if close else ""
                parts.append(f"{path}: {field}: not a configuration key{hint}")
                continue
            phrase = range_phrase(fields[field])
            if phrase is not None and is_number_error(error["type"]):
                message = f"must be {phrase}, got {shown_input(error['input'])}"
            if field in from_file and field not in from_flags:
                parts.append(f"{path}: {field}: {message}")
            else:
                parts.append(f"{self.flag(field)}: {message}")
        return "; ".join(parts)
