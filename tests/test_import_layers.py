"""The packages form layers: no import cycle between top-level packages, none between the modules
of one package, and no client imports the server.

Every import counts, also one inside a function (a lazy import is still a dependency: it only
moves the failure to run time). Read from the source with `ast`, nothing is imported.
"""

from __future__ import annotations

import ast
import graphlib
import itertools
import tomllib
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _packages() -> list[str]:
    """The project's top-level packages: pyproject's `packages.find` include list."""
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    include = pyproject["tool"]["setuptools"]["packages"]["find"]["include"]
    return sorted({name.rstrip("*") for name in include if (ROOT / name.rstrip("*")).is_dir()})


PACKAGES = _packages()


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {
        _module_name(path): path
        for package in PACKAGES
        for path in sorted((ROOT / package).rglob("*.py"))
    }


MODULES = _modules()


def _imported(module: str, path: Path) -> Iterator[str]:
    """The project modules `module` imports, anywhere in its file."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative: from the module's package upwards
                anchor = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join([*anchor, base] if base else anchor)
            # `from pkg import sub` imports the module pkg.sub when there is one.
            names = [
                f"{base}.{alias.name}" if f"{base}.{alias.name}" in MODULES else base
                for alias in node.names
            ]
        else:
            continue
        for name in names:
            while name and name not in MODULES:  # `import a.b.c` of a function's module
                name = name.rpartition(".")[0]
            if name and name != module:
                yield name


GRAPH = {module: set(_imported(module, path)) for module, path in MODULES.items()}


def _top(module: str) -> str:
    return module.split(".", 1)[0]


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    try:
        graphlib.TopologicalSorter(graph).prepare()
    except graphlib.CycleError as exc:
        cycle: list[str] = exc.args[1]
        return cycle
    return None


def _witness(source: str, target: str) -> str:
    """One module of `source` that imports `target` (for the message)."""
    for module, imports in GRAPH.items():
        if _top(module) == source and any(_top(name) == target for name in imports):
            return module
    return "?"  # pragma: no cover - only called for an edge that exists


def test_the_project_s_packages_are_found() -> None:
    assert {"protocol", "teleop_server", "c5g_client", "visual", "measurement"} <= set(PACKAGES)
    assert len(MODULES) > 100


def test_no_import_cycle_between_top_level_packages() -> None:
    folders: dict[str, set[str]] = {package: set() for package in PACKAGES}
    for module, imports in GRAPH.items():
        folders[_top(module)] |= {_top(name) for name in imports} - {_top(module)}
    cycle = _cycle(folders)
    if cycle is not None:
        steps = " -> ".join(f"{a} ({_witness(a, b)})" for a, b in itertools.pairwise(cycle))
        pytest.fail(f"packages import each other: {steps} -> {cycle[-1]}")


@pytest.mark.parametrize("package", PACKAGES)
def test_no_import_cycle_between_the_modules_of_a_package(package: str) -> None:
    inside = {
        module: {name for name in imports if _top(name) == package}
        for module, imports in GRAPH.items()
        if _top(module) == package
    }
    cycle = _cycle(inside)
    assert cycle is None, f"modules of {package} import each other: {' -> '.join(cycle or [])}"


@pytest.mark.parametrize("client", ["c5g_client", "nao_client", "lpc"])
def test_no_client_imports_the_server(client: str) -> None:
    """A client knows the wire (`protocol`), never the server's code."""
    offenders = sorted(
        f"{module} imports {name}"
        for module, imports in GRAPH.items()
        if _top(module) == client
        for name in imports
        if _top(name) == "teleop_server"
    )
    assert offenders == []


def test_a_cycle_is_found_where_there_is_one() -> None:
    """The check itself: a made-up loop of three is reported as that loop."""
    cycle = _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}})
    assert cycle is not None and set(cycle) == {"a", "b", "c"}


MEASUREMENT_COMMANDS = ("demo", "jitter", "study")
"""The subpackages of `measurement` that are a command each (`teleop-demo`, `c5g-jitter`,
`c5g-compare-interpolators`)."""
MEASUREMENT_SHARED = ("analysis", "plots")
"""The subpackages below the commands: what more than one of them uses."""


def _measurement_part(module: str) -> str | None:
    """`demo` of `measurement.demo.cli` (a folder of `measurement`); None for a module at
    measurement's top (`measurement.errors`) and for the other packages'."""
    parts = module.split(".")
    if (
        parts[0] != "measurement"
        or len(parts) < 2
        or not (ROOT / "measurement" / parts[1]).is_dir()
    ):
        return None
    return parts[1]


def test_measurement_s_parts_are_found() -> None:
    parts = {_measurement_part(module) for module in MODULES} - {None}
    assert parts == {*MEASUREMENT_COMMANDS, *MEASUREMENT_SHARED}


@pytest.mark.parametrize("shared", MEASUREMENT_SHARED)
def test_measurement_s_shared_layer_imports_no_command(shared: str) -> None:
    """`measurement.analysis` and `measurement.plots` sit below the three commands: they never
    import one (a command's code that two of them need moves down, not sideways)."""
    offenders = sorted(
        f"{module} imports {name}"
        for module, imports in GRAPH.items()
        if _measurement_part(module) == shared
        for name in imports
        if _measurement_part(name) in MEASUREMENT_COMMANDS
    )
    assert offenders == []


@pytest.mark.parametrize("command", MEASUREMENT_COMMANDS)
def test_measurement_s_commands_import_no_other_command(command: str) -> None:
    """Each command's folder is its own: what two commands share is in `analysis` or `plots`."""
    offenders = sorted(
        f"{module} imports {name}"
        for module, imports in GRAPH.items()
        if _measurement_part(module) == command
        for name in imports
        if _measurement_part(name) in MEASUREMENT_COMMANDS and _measurement_part(name) != command
    )
    assert offenders == []


def test_measurement_s_top_modules_import_no_part() -> None:
    """`measurement`'s own modules (errors, run folder, processes) are the bottom layer."""
    offenders = sorted(
        f"{module} imports {name}"
        for module, imports in GRAPH.items()
        if module.startswith("measurement") and _measurement_part(module) is None
        for name in imports
        if _measurement_part(name) is not None
    )
    assert offenders == []
