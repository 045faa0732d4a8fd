"""A configuration field's command-line form, generated from the field itself.

Every field of a configuration model is a flag: its name is the field's with dashes
(`stale_timeout_ms` is `--stale-timeout-ms`), its type, choices and default are the field's, its
help is the field's ``description``. A ``Flag`` in the field's ``Annotated`` metadata changes only
what cannot be derived::

    duration_s: Annotated[float | None, Flag(name="--duration", metavar="S")] = Field(
        default=None, gt=0.0, description="run this many seconds (default: until SIGINT)"
    )

How each type becomes a flag: ``bool`` is a switch (``--x`` when the default is False, ``--no-x``
when the flag's name says so, both with ``negatable``); an ``Enum`` or ``Literal`` gives choices; a
fixed-length tuple takes that many values; a ``tuple[X, ...]`` takes one or more values after the
flag (``--noise-mm 0 10``), or with ``repeatable`` is given once per item (``--allow A --allow
B``), its items' ``Enum`` or ``Literal`` the choices and their bounds (``tuple[Annotated[float,
Field(ge=0)], ...]``) those of every value; ``int``, ``float``, ``Path`` and ``str`` parse as
themselves; anything else is passed to pydantic as text. A ``Flag(positional=True)`` field is a
positional argument named by its metavar (``RUN_DIR``) instead of a flag. Flags have no argparse
default: what is not given is not in the namespace, so a configuration file's value or the model's
default stands.

A field whose type is a configuration model of its own is nested (``teleop_cli.tree``): each of
its fields is a flag as above, named ``--`` and a prefix (``Nested(prefix=...)``, by default the
nested field's name) and the field's name, unless its ``Flag`` names it.
"""

from __future__ import annotations

import argparse
import enum
import math
import types
import typing
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import annotated_types
from pydantic.fields import FieldInfo
from pydantic_core import PydanticUndefined

from teleop_cli.values import bounds_phrase


@dataclass(frozen=True, slots=True, kw_only=True)
class Flag:
    """What a field's flag needs beyond its type, default and description."""

    name: str | None = None
    """The flag (default: ``--`` and the field's name with dashes)."""
    metavar: str | tuple[str, ...] | None = None
    choices: tuple[Any, ...] | None = None
    """Allowed values, checked by the parser (default: an Enum's or a Literal's values)."""
    negatable: bool = False
    """A bool as ``--x`` and ``--no-x``."""
    repeatable: bool = False
    """A tuple field given once per item (``--allow A --allow B``)."""
    parse: Callable[[str], Any] | None = None
    """Text to value before the choices are checked (default: from the type)."""
    group: str | None = None
    """The help section (default: the enclosing nested field's, else the options)."""
    positional: bool = False
    """A top-level field given as a positional argument (``RUN_DIR``, its metavar) rather than
    a flag; optional on the command line, so that a configuration file can give it instead."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Nested:
    """What a nested field (a field whose type is a configuration model) needs beyond its type.

    Its fields are flags of their own and a table of the file (``teleop_cli.tree``)::

        walk: Annotated[WalkSpeeds, Nested(prefix="", group="--robot nao")] = Field(
            default_factory=WalkSpeeds, description="the constant walking speeds"
        )
    """

    prefix: str | None = None
    """What the derived flags of its fields start with, after ``--`` (default: the field's name
    with dashes and a dash, after the enclosing prefix: ``camera.hfov_deg`` is
    ``--camera-hfov-deg``); "" for none. A field's ``Flag(name=...)`` is used as it is."""
    group: str | None = None
    """The help section of its flags (default: the enclosing one)."""
    shorthand: str | None = None
    """The field a bare value stands for in the file: with ``shorthand="kind"``,
    ``filter = "none"`` is ``[filter]`` ``kind = "none"``."""


def flag_of(info: FieldInfo) -> Flag:
    """The field's ``Flag`` (the default one when it has none)."""
    for item in info.metadata:
        if isinstance(item, Flag):
            return item
    return Flag()


def nested_of(info: FieldInfo) -> Nested:
    """The nested field's ``Nested`` (the default one when it has none)."""
    for item in info.metadata:
        if isinstance(item, Nested):
            return item
    return Nested()


def unwrapped(annotation: Any) -> Any:
    """``X`` of ``X | None``; unions of several types stay as they are."""
    if typing.get_origin(annotation) in (types.UnionType, typing.Union):
        args = [a for a in typing.get_args(annotation) if a is not type(None)]
        if len(args) == 1:
            return args[0]
    return annotation


def item_type(annotation: Any) -> tuple[Any, tuple[Any, ...]]:
    """The type of a tuple's items and their constraints: ``(float, (Ge(ge=0),))`` of
    ``Annotated[float, Field(ge=0)]``, ``(X, ())`` of a plain ``X`` or ``X | None``."""
    if typing.get_origin(annotation) is not typing.Annotated:
        return unwrapped(annotation), ()
    base, *extras = typing.get_args(annotation)
    metadata: list[Any] = []
    for extra in extras:
        metadata += extra.metadata if isinstance(extra, FieldInfo) else [extra]
    return unwrapped(base), tuple(metadata)


def _choices_of(annotation: Any) -> tuple[Any, ...] | None:
    """An ``Enum``'s values or a ``Literal``'s; None for other types."""
    if isinstance(annotation, type) and issubclass(annotation, enum.Enum):
        return tuple(member.value for member in annotation)
    if typing.get_origin(annotation) is typing.Literal:
        return typing.get_args(annotation)
    return None


def _scalar_parser(annotation: Any) -> Callable[[str], Any]:
    if annotation in (int, float, Path):
        parse: Callable[[str], Any] = annotation
        return parse
    return str


def _shown(value: Any) -> str:
    if isinstance(value, enum.Enum):
        value = value.value
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, tuple | list):
        return " ".join(_shown(v) for v in value) if value else "none"
    return str(value)


def argument_options(dest: str, info: FieldInfo, *, name: str, default: Any) -> dict[str, Any]:
    """The keyword arguments of ``add_argument`` for the flag `name` of one field; `default` is
    the value it has when not given (shown in the help)."""
    flag = flag_of(info)
    annotation = unwrapped(info.annotation)
    if default is PydanticUndefined:
        default = None
    description = (info.description or "").replace("%", "%%")
    options: dict[str, Any] = {"dest": dest, "default": argparse.SUPPRESS}
    shown_default: str | None = None
    if annotation is bool:
        if name.startswith("--no-"):
            options["action"] = "store_false"
        elif flag.negatable:
            options["action"] = argparse.BooleanOptionalAction
            shown_default = None if default is None else ("on" if default else "off")
        else:
            options["action"] = "store_true"
    else:
        origin, args = typing.get_origin(annotation), typing.get_args(annotation)
        parse = flag.parse
        choices = flag.choices
        if origin is tuple and args and args[-1] is not Ellipsis:
            options["nargs"] = len(args)
            parse = parse or _scalar_parser(unwrapped(args[0]))
        elif origin is tuple and args:  # tuple[X, ...]
            if flag.repeatable:
                options["action"] = "append"
            else:
                options["nargs"] = "+"
            item, _ = item_type(args[0])
            parse = parse or _scalar_parser(item)
            choices = choices or _choices_of(item)
        else:
            choices = choices or _choices_of(annotation)
        options["type"] = parse or _scalar_parser(annotation)
        if choices is not None:
            options["choices"] = choices
        if flag.metavar is not None:
            options["metavar"] = flag.metavar
        if default is not None and not (isinstance(default, tuple) and not default):
            shown_default = _shown(default)
    if shown_default is not None:
        description = f"{description} (default {shown_default})".strip()
    options["help"] = description or None
    return options


def range_phrase(info: FieldInfo) -> str | None:
    """What a numeric field (or a tuple of numbers) accepts, in words: ``a finite number > 0``,
    ``an integer from 1 to 65535``; None for other fields."""
    annotation = unwrapped(info.annotation)
    metadata = tuple(info.metadata)
    if typing.get_origin(annotation) is tuple:
        annotation, of_items = item_type(typing.get_args(annotation)[0])
        metadata += of_items
    if annotation not in (int, float):
        return None
    bounds: dict[str, float] = {}
    for item in metadata:
        for kind, cls in (
            ("gt", annotated_types.Gt),
            ("ge", annotated_types.Ge),
            ("lt", annotated_types.Lt),
            ("le", annotated_types.Le),
        ):
            if isinstance(item, cls):
                bounds[kind] = float(getattr(item, kind))
    return bounds_phrase(integer=annotation is int, **bounds)


def is_number_error(error_type: str) -> bool:
    """True for pydantic errors that a range phrase explains (a bound, a parse, inf or nan)."""
    return error_type in {
        "greater_than",
        "greater_than_equal",
        "less_than",
        "less_than_equal",
        "finite_number",
        "int_parsing",
        "int_from_float",
        "int_type",
        "float_parsing",
        "float_type",
    }


def shown_input(value: Any) -> str:
    """A rejected value as the user wrote it (``inf``, ``-5``, ``'x'``)."""
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return repr(value) if isinstance(value, str) else _shown(value)
