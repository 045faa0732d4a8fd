"""A configuration model as a tree: its leaves (one flag each) and its nested models (one TOML
table each).

A field whose type is a pydantic model of its own is *nested*: its fields are flags like the
others and its values a table of the file (``[filter]``, ``[filter.one_euro]``). A leaf is known
by its key, the dotted path of field names from the top (``filter.one_euro.beta``): the argparse
destination of its flag, the key an error names in a file, the key ``--print-config`` writes.

A nested field's default (the enclosing model's default instance) is the base its table and
flags change: ``--filter-window 5`` alone keeps the server's filter kind, it does not fall back to
the nested model's own default.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from pydantic import BaseModel
from pydantic.fields import FieldInfo
from pydantic_core import PydanticUndefined

from teleop_cli.errors import UsageError
from teleop_cli.flags import Flag, Nested, flag_of, nested_of, unwrapped

_NO_DEFAULT: Any = PydanticUndefined


@dataclass(frozen=True, slots=True, kw_only=True)
class ConfigField:
    """One leaf of a configuration model: a flag and a key of the file."""

    path: tuple[str, ...]
    """Field names from the top model down (``("filter", "one_euro", "beta")``)."""
    info: FieldInfo
    flag: Flag
    name: str
    """The flag as typed (``--one-euro-beta``), or a positional's metavar (``RUN_DIR``)."""
    group: str | None
    """The help section (None: the options)."""
    default: Any
    """What the top model's defaults give it (``PydanticUndefined``: required)."""

    @property
    def key(self) -> str:
        """``filter.one_euro.beta``: the flag's destination and the file's key."""
        return ".".join(self.path)


@dataclass(frozen=True, slots=True, kw_only=True)
class ConfigTable:
    """A nested model: a table of the file."""

    path: tuple[str, ...]
    model: type[BaseModel]
    nested: Nested
    default: Any
    """The enclosing model's default instance of it (``PydanticUndefined``: none)."""

    @property
    def key(self) -> str:
        return ".".join(self.path)


def model_type(annotation: Any) -> type[BaseModel] | None:
    """The model class of a nested field's annotation (``X`` or ``X | None``); None for others."""
    inner = unwrapped(annotation)
    if isinstance(inner, type) and issubclass(inner, BaseModel):
        return inner
    return None


def _default_of(info: FieldInfo) -> Any:
    if info.default is not PydanticUndefined:
        return info.default
    if info.default_factory is not None:
        return info.default_factory()  # type: ignore[call-arg]
    return _NO_DEFAULT


@dataclass(frozen=True, slots=True)
class ConfigTree:
    """Every leaf and table of a configuration model, in field order."""

    fields: tuple[ConfigField, ...]
    tables: tuple[ConfigTable, ...]

    def field(self, key: str) -> ConfigField | None:
        for leaf in self.fields:
            if leaf.key == key:
                return leaf
        return None

    def table(self, key: str) -> ConfigTable | None:
        for table in self.tables:
            if table.key == key:
                return table
        return None

    def base(self) -> dict[str, Any]:
        """The nested fields' default instances as tables: what a file and flags change."""
        return {
            table.path[0]: table.default.model_dump()
            for table in self.tables
            if len(table.path) == 1 and isinstance(table.default, BaseModel)
        }


def config_tree(model: type[BaseModel]) -> ConfigTree:
    """The leaves and tables of ``model``; flag names are checked to be unique."""
    fields: list[ConfigField] = []
    tables: list[ConfigTable] = []
    _walk(model, (), "", None, _NO_DEFAULT, fields, tables)
    seen: dict[str, str] = {}
    for leaf in fields:
        if leaf.name in seen:  # a programming error of the model, caught by its tests
            raise TypeError(f"{leaf.name} is the flag of both {seen[leaf.name]} and {leaf.key}")
        seen[leaf.name] = leaf.key
    return ConfigTree(fields=tuple(fields), tables=tuple(tables))


def _walk(
    model: type[BaseModel],
    path: tuple[str, ...],
    prefix: str,
    group: str | None,
    instance: Any,
    fields: list[ConfigField],
    tables: list[ConfigTable],
) -> None:
    for name, info in model.model_fields.items():
        own = (*path, name)
        default = getattr(instance, name) if isinstance(instance, BaseModel) else _default_of(info)
        sub = model_type(info.annotation)
        if sub is not None:
            nested = nested_of(info)
            sub_prefix = (
                nested.prefix if nested.prefix is not None else prefix + name.replace("_", "-")
            )
            if sub_prefix and not sub_prefix.endswith("-"):
                sub_prefix += "-"
            tables.append(ConfigTable(path=own, model=sub, nested=nested, default=default))
            _walk(sub, own, sub_prefix, nested.group or group, default, fields, tables)
            continue
        flag = flag_of(info)
        fields.append(
            ConfigField(
                path=own,
                info=info,
                flag=flag,
                name=_name(flag, own, prefix),
                group=flag.group or group,
                default=default,
            )
        )


def _name(flag: Flag, path: tuple[str, ...], prefix: str) -> str:
    """What the command line calls a leaf: its flag, or a positional's metavar (``RUN_DIR``)."""
    if flag.positional:
        if len(path) != 1:  # a programming error of the model, caught by its tests
            raise TypeError(f"{'.'.join(path)}: only a top-level field can be positional")
        return str(flag.metavar or path[0].upper())
    return flag.name or "--" + prefix + path[-1].replace("_", "-")


def nest(flat: Mapping[str, Any]) -> dict[str, Any]:
    """``{"filter.window": 5}`` as ``{"filter": {"window": 5}}``."""
    tree: dict[str, Any] = {}
    for key, value in flat.items():
        *parents, leaf = key.split(".")
        node = tree
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    return tree


def merged(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` with ``over``'s values, tables merged key by key."""
    result = dict(base)
    for key, value in over.items():
        below = result.get(key)
        if isinstance(below, Mapping) and isinstance(value, Mapping):
            result[key] = merged(below, value)
        else:
            result[key] = value
    return result


def lookup(table: Mapping[str, Any], path: tuple[str, ...]) -> tuple[bool, Any]:
    """(True, the value) at ``path`` of nested tables; (False, None) where there is none."""
    node: Any = table
    for part in path:
        if not isinstance(node, Mapping) or part not in node:
            return False, None
        node = node[part]
    return True, node


def normalised_file(tree: ConfigTree, values: Mapping[str, Any], path: object) -> dict[str, Any]:
    """A file's tables with each shorthand spelt out (``filter = "none"`` is ``[filter] kind =
    "none"``); `UsageError` for any other value where a table belongs."""
    result = dict(values)
    for table in tree.tables:  # parents come before their children
        found, value = lookup(result, table.path)
        if not found or isinstance(value, Mapping):
            continue
        if table.nested.shorthand is None:
            keys = ", ".join(table.model.model_fields)
            raise UsageError(
                f"{path}: {table.key}: must be a table ([{table.key}] with {keys}), got {value!r}"
            )
        *parents, last = table.path
        node = result
        for part in parents:
            node[part] = dict(node[part])
            node = node[part]
        node[last] = {table.nested.shorthand: value}
    return result
