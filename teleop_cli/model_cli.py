"""`ModelCommandLine`: one pydantic configuration model as a tool's command line and TOML file.

The model is the single source: the parser's flags are generated from its fields (``flags``), a
``--config FILE`` holds the same fields by name, and the effective configuration is the model's
defaults, overridden by the file, overridden by the flags given. A nested model (a field whose
type is a model: ``tree``) is a table of the file and its fields are flags like the others.
``--print-config`` asks for the effective configuration as TOML; a tool's other requests that
are not settings (``--list``) are ``switches``. Every error is one line that
names what the user wrote: the flag (``--duration: must be a finite number > 0, got inf``) or the
file and its key (``run.toml: duration_s: ...``, ``server.toml: filter.window: ...``).
"""

from __future__ import annotations

import argparse
import difflib
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Generic, TypeVar

from pydantic import BaseModel, ValidationError

from teleop_cli.errors import EXIT_USAGE, UsageError
from teleop_cli.flags import argument_options, is_number_error, range_phrase, shown_input
from teleop_cli.output import write_stdout
from teleop_cli.parser import ArgumentParser
from teleop_cli.toml_file import model_as_toml, read_table
from teleop_cli.tree import ConfigTree, config_tree, lookup, merged, nest, normalised_file

ModelT = TypeVar("ModelT", bound=BaseModel)

# Namespace attributes of the two flags that are not fields (never a field's name: a leading _).
_CONFIG_DEST = "_config_path"
_PRINT_DEST = "_print_config"
_SWITCH_DEST = "_switch_"
_ABSENT: Any = object()
"""A positional's default when not given (not SUPPRESS: argparse would parse that text)."""
EXIT_PRINTED = 0
"""The exit status after ``--print-config`` (or ``--help``) has printed what was asked."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Parsed(Generic[ModelT]):
    """A parsed command line: the validated configuration and whether to only print it."""

    config: ModelT
    print_config: bool
    switches: frozenset[str] = frozenset()
    """The ``switches`` given (``{"--list"}``)."""


class ModelCommandLine(Generic[ModelT]):
    """The command line of a tool configured by ``model``."""

    def __init__(
        self,
        model: type[ModelT],
        *,
        prog: str,
        description: str,
        epilog: str | None = None,
        switches: Mapping[str, str] | None = None,
    ) -> None:
        """``switches``: flags that ask the tool for something other than a run and are no
        setting (not in the file, not printed), by flag with their help (``{"--list": ...}``)."""
        self.model = model
        self.switches = dict(switches or {})
        self.tree: ConfigTree = config_tree(model)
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
        for flag, text in self.switches.items():
            parser.add_argument(
                flag,
                dest=_SWITCH_DEST + flag,
                action="store_true",
                default=argparse.SUPPRESS,
                help=text,
            )
        groups: dict[str, argparse._ArgumentGroup] = {}
        for leaf in self.tree.fields:
            options = argument_options(leaf.key, leaf.info, name=leaf.name, default=leaf.default)
            if leaf.flag.positional:  # its destination is its name: the field's
                del options["dest"]
                options["default"] = _ABSENT
                options.setdefault("metavar", leaf.name)
                parser.add_argument(leaf.key, nargs="?", **options)
            elif leaf.group is None:
                parser.add_argument(leaf.name, **options)
            else:
                if leaf.group not in groups:
                    groups[leaf.group] = parser.add_argument_group(leaf.group)
                groups[leaf.group].add_argument(leaf.name, **options)
        return parser

    def parse(self, argv: Sequence[str] | None) -> Parsed[ModelT]:
        """The validated configuration of a command line; `UsageError` (one line) if bad."""
        return self.from_namespace(self.build_parser().parse_args(argv))

    def from_namespace(self, namespace: argparse.Namespace) -> Parsed[ModelT]:
        """The validated configuration of what `build_parser`'s parser returned."""
        given = {key: value for key, value in vars(namespace).items() if value is not _ABSENT}
        path: Path | None = given.pop(_CONFIG_DEST, None)
        print_config = bool(given.pop(_PRINT_DEST, False))
        switches = frozenset(
            flag for flag in self.switches if given.pop(_SWITCH_DEST + flag, False)
        )
        from_file = read_table(path) if path is not None else {}
        return Parsed(
            config=self.validate(given, from_file, path),
            print_config=print_config,
            switches=switches,
        )

    def parse_or_status(
        self, argv: Sequence[str] | None, *, see_help: bool = True
    ) -> Parsed[ModelT] | int:
        """A tool's start: the parsed command line to act on, or the exit status to return now:
        `EXIT_USAGE` after the one-line error on stderr (with `` (see --help)`` when
        ``see_help``), `EXIT_PRINTED` after ``--print-config`` printed the configuration or
        ``--help`` its text."""
        try:
            parsed = self.parse(argv)
        except UsageError as exc:
            hint = " (see --help)" if see_help else ""
            print(f"{self.prog}: error: {exc}{hint}", file=sys.stderr)
            return EXIT_USAGE
        except SystemExit as exc:  # --help prints and "exits": a return here, as every tool's
            return exc.code if isinstance(exc.code, int) else EXIT_PRINTED
        if parsed.print_config:
            write_stdout(self.as_toml(parsed.config))
            return EXIT_PRINTED
        return parsed

    def validate(
        self,
        from_flags: Mapping[str, Any],
        from_file: Mapping[str, Any] | None = None,
        path: Path | None = None,
    ) -> ModelT:
        """The model of the file's values overridden by the flags'; `UsageError` if bad.

        `from_flags` is keyed by the fields' keys (``filter.window``), `from_file` is the file's
        nested tables; a nested field's default is the base both change.
        """
        file_values = normalised_file(self.tree, from_file or {}, path)
        values = merged(merged(self.tree.base(), file_values), nest(from_flags))
        try:
            return self.model.model_validate(values)
        except ValidationError as exc:
            raise UsageError(self._describe(exc, from_flags, file_values, path)) from exc

    def flag(self, key: str) -> str:
        """The flag that sets the field ``key`` (``filter.window``: ``--filter-window``)."""
        leaf = self.tree.field(key)
        if leaf is None:
            raise KeyError(key)
        return leaf.name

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
        parts: list[str] = []
        for error in exc.errors():
            message = str(error["msg"]).removeprefix("Value error, ")
            loc = tuple(str(part) for part in error["loc"])
            leaf = next(
                (
                    self.tree.field(".".join(loc[:n]))
                    for n in range(len(loc), 0, -1)
                    if self.tree.field(".".join(loc[:n])) is not None
                ),
                None,
            )
            if leaf is None:
                if error["type"] == "extra_forbidden":  # only a file can name an unknown key
                    key = ".".join(loc)
                    parts.append(f"{path}: {key}: not a configuration key{self._hint(key)}")
                elif loc and self.tree.table(".".join(loc)) is None:
                    parts.append(f"{'.'.join(loc)}: {message}")
                else:
                    parts.append(message)
                continue
            phrase = range_phrase(leaf.info)
            if phrase is not None and is_number_error(error["type"]):
                message = f"must be {phrase}, got {shown_input(error['input'])}"
            in_file, _ = lookup(from_file, leaf.path)
            if in_file and leaf.key not in from_flags:
                parts.append(f"{path}: {leaf.key}: {message}")
            else:
                parts.append(f"{leaf.name}: {message}")
        return "; ".join(parts)

    def _hint(self, key: str) -> str:
        """`` (did you mean filter.window?)``: the closest key, or the key of the closest flag
        (a flat ``one_euro_beta`` is ``--one-euro-beta``'s ``filter.one_euro.beta``)."""
        by_name: dict[str, str] = {}
        for leaf in self.tree.fields:
            by_name[leaf.key] = leaf.key
            by_name.setdefault(leaf.name.removeprefix("--").replace("-", "_"), leaf.key)
        close = difflib.get_close_matches(key, list(by_name), n=1)
        return f" (did you mean {by_name[close[0]]}?)" if close else ""
