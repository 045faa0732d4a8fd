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
from collections.abc import Callable, Iterator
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


def _offenders(importer: Callable[[str], bool], imported: Callable[[str], bool]) -> list[str]:
    """ "a imports b" for every import of a module `importer` accepts of one `imported` accepts."""
    return sorted(
        f"{module} imports {name}"
        for module, imports in GRAPH.items()
        if importer(module)
        for name in imports
        if imported(name)
    )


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
    assert _offenders(lambda m: _top(m) == client, lambda n: _top(n) == "teleop_server") == []


GROUND_FLOOR = frozenset({"protocol", "skeleton", "comau_description", "run_files"})
"""The packages that import no product package but one another."""


def _imports_of(where: str) -> list[tuple[str, str]]:
    """(module, imported module) of every import of the package or module `where`."""
    return [
        (module, name)
        for module, imports in GRAPH.items()
        if module == where or module.startswith(f"{where}.")
        for name in sorted(imports)
    ]


def test_the_run_files_are_on_the_ground_floor() -> None:
    """The run folder's files (names, formats, writers, readers) import no product package but
    the ground floor's, so the server, the LPC and every tool can read them."""
    offenders = [
        f"{module} imports {name}"
        for module, name in _imports_of("run_files")
        if _top(name) not in GROUND_FLOOR
    ]
    assert offenders == []
    assert any(_top(module) == "run_files" for module in GRAPH)


@pytest.mark.parametrize(
    ("where", "forbidden"),
    [
        ("ros2_bridge", "visual"),
        ("visual", "teleop_server"),
        ("run_files.names", "visual"),
    ],
)
def test_a_reader_of_run_files_does_not_reach_into_their_writer_or_a_tool(
    where: str, forbidden: str
) -> None:
    """The bridge takes nothing of the visualisers, the visualisers nothing of the server, the
    demo's file names nothing of the visualisers: what they share is on the ground floor."""
    offenders = [
        f"{module} imports {name}" for module, name in _imports_of(where) if _top(name) == forbidden
    ]
    assert any(module == where or module.startswith(f"{where}.") for module in GRAPH), where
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
MEASUREMENT_TOP = "top"
"""`measurement`'s own modules (errors, run folder, processes): the bottom layer."""
MEASUREMENT_BELOW = {
    **{shared: set(MEASUREMENT_COMMANDS) for shared in MEASUREMENT_SHARED},
    **{command: set(MEASUREMENT_COMMANDS) - {command} for command in MEASUREMENT_COMMANDS},
    MEASUREMENT_TOP: {*MEASUREMENT_COMMANDS, *MEASUREMENT_SHARED},
}
"""What each part of `measurement` must not import: the shared layer no command (a command's code
that two of them need moves down, not sideways), a command no other command, the top modules no
part."""


def _measurement_part(module: str) -> str | None:
    """`demo` of `measurement.demo.cli` (a folder of `measurement`), `MEASUREMENT_TOP` of a module
    at measurement's top (`measurement.errors`), None for the other packages' modules."""
    parts = module.split(".")
    if parts[0] != "measurement":
        return None
    if len(parts) < 2 or not (ROOT / "measurement" / parts[1]).is_dir():
        return MEASUREMENT_TOP
    return parts[1]


def test_measurement_s_parts_are_found() -> None:
    parts = {_measurement_part(module) for module in MODULES} - {None}
    assert parts == set(MEASUREMENT_BELOW)


@pytest.mark.parametrize("part", sorted(MEASUREMENT_BELOW))
def test_a_part_of_measurement_imports_none_above_or_beside_it(part: str) -> None:
    below = MEASUREMENT_BELOW[part]
    assert (
        _offenders(lambda m: _measurement_part(m) == part, lambda n: _measurement_part(n) in below)
        == []
    )
