"""The TOML configuration file: read into a table of field values, written from a model.

A file holds the fields of one configuration model by their names (``duration_s = 5``); a nested
model's fields are a table of their own (``[filter]`` ``window = 5``; ``teleop_cli.tree``). A
path is relative to the working directory, as on the command line. Writing leaves out the fields
that are unset (TOML has no null) and lists them, by key, in a comment.
"""

from __future__ import annotations

import textwrap
import tomllib
from pathlib import Path
from typing import Any

import tomli_w
from pydantic import BaseModel

from teleop_cli.errors import UsageError


def read_table(path: Path) -> dict[str, Any]:
    """The key/value table of a TOML file; `UsageError` naming the file when it cannot be read."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise UsageError(f"{path}: cannot read the configuration: {exc.strerror or exc}") from exc
    except UnicodeDecodeError as exc:
        raise UsageError(f"{path}: not UTF-8 text: {exc.reason}") from exc
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise UsageError(f"{path}: not valid TOML: {exc}") from exc


def model_as_toml(config: BaseModel, *, title: str) -> str:
    """``config`` as a TOML file that `read_table` reads back to the same values."""
    values = config.model_dump(mode="json")
    unset: list[str] = []
    values = _without_none(values, "", unset)
    header = [f"# {title}"]
    if unset:
        header += textwrap.wrap(
            f"unset (their defaults): {', '.join(unset)}",
            width=98,
            initial_indent="# ",
            subsequent_indent="#   ",
        )
    body = tomli_w.dumps(values)
    return "\n".join(header) + "\n" + body


def _without_none(values: dict[str, Any], prefix: str, unset: list[str]) -> dict[str, Any]:
    """`values` without its None leaves, whose keys (``filter.x``) go to `unset`."""
    kept: dict[str, Any] = {}
    for name, value in values.items():
        if value is None:
            unset.append(prefix + name)
        elif isinstance(value, dict):
            kept[name] = _without_none(value, f"{prefix}{name}.", unset)
        else:
            kept[name] = value
    return kept
