"""The import rules of docs/architecture.md, read from the source (the AST of every module):

- the runtime (`lpc/`) imports no robot: only the standard library, its own modules, `protocol`,
  `teleop_cli` and the libraries it names (numpy, pydantic; pybullet for the kits' helper);
- a loop is built by the composition root (`lpc.assemble`) and nowhere else: no client, tool,
  benchmark or test constructs a `ControlLoop`, and the root's other parts (the timer, the link,
  the state stream, the dry tick) are constructed only by it, apart from the few named places
  that measure one part alone;
- both command lines reach the loop through `lpc.assemble` and `lpc.run` (checked by running
  them);
- the ROS-PC's server and the Comau's pipeline are built by its root (`teleop_server.assembly`)
  and nowhere else outside the tests;
- the tools that show, export, bridge or watch a robot (`visual`, `collision`, `ros2_bridge`,
  `ros2_wire`) import no robot package: they get the robot from its kit's description by name
  (`kits.describe`).
"""

from __future__ import annotations

import ast
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

import lpc
from tests.conftest import REPO_ROOT, free_port

RUNTIME = REPO_ROOT / "lpc"
RUNTIME_MAY_IMPORT = frozenset(
    {"lpc", "protocol", "run_files", "teleop_cli", "numpy", "pydantic", "pybullet"}
)
"""Besides the standard library: the runtime's own modules, the wire format, the run files' formats
(the CSV's columns), the CLI helpers."""
ROOT = Path("lpc/assembly.py")
ROOT_ONLY = ("ControlLoop", "PeriodicTimer", "Link", "StateServer", "DryTick")
"""What only the composition root constructs."""
MEASURES_ONE_PART = {
    # Each measures or tests one part alone, not a loop (the reason is the file's docstring).
    Path("measurement/jitter/rows.py"): {"PeriodicTimer"},  # c5g-jitter: the timer's wake-ups
    Path("benchmarks/bench_timer.py"): {"PeriodicTimer"},  # the timer's methods compared
    Path("benchmarks/bench_control.py"): {"Link"},  # the link's read bound
    Path("tests/test_timer.py"): {"PeriodicTimer"},
    Path("tests/test_deadlines.py"): {"PeriodicTimer"},
    Path("tests/test_link.py"): {"Link"},
    Path("tests/test_warm.py"): {"Link", "DryTick"},
    Path("tests/test_loop.py"): {"DryTick"},  # a dry tick that counts its passes, given to the root
    Path("tests/test_state_server.py"): {"StateServer"},
    Path("tests/test_override_loop.py"): {"StateServer"},  # given to the root
}
SKIPPED_DIRS = frozenset({".venv", ".uv", ".git", "build", "node_modules", "__pycache__"})


def python_files(root: Path) -> Iterator[Path]:
    for path in sorted(root.rglob("*.py")):
        if not SKIPPED_DIRS.intersection(path.relative_to(REPO_ROOT).parts):
            yield path


def imported_modules(tree: ast.AST) -> Iterator[tuple[int, str]]:
    """(line, module) of every import, at any depth (in functions, under TYPE_CHECKING), and of
    every `importlib.import_module("...")` / `__import__("...")` of a constant name."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.lineno, node.module
        elif isinstance(node, ast.Call) and node.args:
            func = node.func
            name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")
            first = node.args[0]
            if name in ("import_module", "__import__") and isinstance(first, ast.Constant):
                yield node.lineno, str(first.value)


def constructed(tree: ast.AST) -> Iterator[tuple[int, str]]:
    """(line, name) of every call of a bare or dotted name (``Name(...)``, ``mod.Name(...)``)."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            func = node.func
            if isinstance(func, ast.Name):
                yield node.lineno, func.id
            elif isinstance(func, ast.Attribute):
                yield node.lineno, func.attr


def test_the_rules_see_imports_everywhere_and_calls() -> None:
    """The walkers themselves: an import in a function and under TYPE_CHECKING, a dynamic one,
    and a construction through a module are all found."""
    tree = ast.parse(
        "from typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n    import c5g_client.kit\n"
        "def f():\n    from nao_client import kit\n    return lpc.loop.ControlLoop()\n"
        "importlib.import_module('teleop_server.cli')\n"
    )
    modules = {module for _, module in imported_modules(tree)}
    assert {"c5g_client.kit", "nao_client", "teleop_server.cli"} <= modules
    assert "ControlLoop" in {name for _, name in constructed(tree)}


def test_the_runtime_imports_no_robot() -> None:
    stdlib = sys.stdlib_module_names
    found = []
    for path in python_files(RUNTIME):
        for line, module in imported_modules(ast.parse(path.read_text(encoding="utf-8"))):
            top = module.partition(".")[0]
            if top not in stdlib and top not in RUNTIME_MAY_IMPORT:
                found.append(f"{path.relative_to(REPO_ROOT)}:{line} imports {module}")
    assert not found, "lpc/ must import no robot or tool:\n" + "\n".join(found)
    assert len(list(python_files(RUNTIME))) > 20  # the walk saw the package


ROBOT_PACKAGES = frozenset({"c5g_client", "nao_client"})
SHOWS_ANY_ROBOT = ("visual", "collision", "ros2_bridge", "ros2_wire")
"""Tools that show, export, bridge or watch a robot: they get it from its kit's description by
name (`kits.describe`), never from a robot package."""


def test_the_tools_that_show_a_robot_get_it_from_its_kit_by_name() -> None:
    found = []
    for package in SHOWS_ANY_ROBOT:
        for path in python_files(REPO_ROOT / package):
            for line, module in imported_modules(ast.parse(path.read_text(encoding="utf-8"))):
                if module.partition(".")[0] in ROBOT_PACKAGES:
                    found.append(f"{path.relative_to(REPO_ROOT)}:{line} imports {module}")
    assert not found, "a tool imports a robot instead of kits.describe:\n" + "\n".join(found)
    kits = python_files(REPO_ROOT / "kits")
    imported = {m for path in kits for _, m in imported_modules(ast.parse(path.read_text()))}
    assert {"c5g_client.kit", "nao_client.kit"} <= imported  # the one place that maps them


GROUND_FLOOR = {
    "skeleton": frozenset(),
    "comau_description": frozenset({"protocol"}),
    "run_files": frozenset({"protocol"}),
}
"""The packages both ends read: the skeleton's frames and vectors, the Comau's description
(its profile, URDF and kinematics, as a ROS ``*_description`` package) and the run folder's files
(their names, formats, writers and readers; the joint count of a packet, from `protocol`). They
import nothing of the project above them."""
THIRD_PARTY = frozenset({"numpy", "pydantic"})


def test_the_ground_floor_imports_nothing_above_it() -> None:
    stdlib = sys.stdlib_module_names
    found = []
    for package, allowed in GROUND_FLOOR.items():
        files = list(python_files(REPO_ROOT / package))
        assert files, package
        for path in files:
            for line, module in imported_modules(ast.parse(path.read_text(encoding="utf-8"))):
                top = module.partition(".")[0]
                if top not in stdlib and top not in THIRD_PARTY | allowed | {package}:
                    found.append(f"{path.relative_to(REPO_ROOT)}:{line} imports {module}")
    assert not found, "the ground floor imports from above:\n" + "\n".join(found)


def test_the_ros_pc_reads_the_robot_from_its_description_not_from_the_lpcs_kit() -> None:
    """The ROS-PC's retargeting needs the Comau's kinematics (the forearm frame of the
    continuous wrist): it reads them from `comau_description`, never from the LPC's kit."""
    found = []
    for path in python_files(REPO_ROOT / "teleop_server"):
        for line, module in imported_modules(ast.parse(path.read_text(encoding="utf-8"))):
            if module.partition(".")[0] in ROBOT_PACKAGES:
                found.append(f"{path.relative_to(REPO_ROOT)}:{line} imports {module}")
    assert not found, "the server imports a robot kit:\n" + "\n".join(found)
    wrist = ast.parse(
        (REPO_ROOT / "teleop_server" / "comau" / "wrist.py").read_text(encoding="utf-8")
    )
    assert any(m.startswith("comau_description") for _, m in imported_modules(wrist))


def test_only_the_composition_root_builds_a_loop_or_its_parts() -> None:
    found = []
    for path in python_files(REPO_ROOT):
        relative = path.relative_to(REPO_ROOT)
        if relative == ROOT or relative == Path("tests/test_architecture.py"):
            continue
        allowed = MEASURES_ONE_PART.get(relative, set())
        for line, name in constructed(ast.parse(path.read_text(encoding="utf-8"))):
            if name in ROOT_ONLY and name not in allowed:
                found.append(f"{relative}:{line} constructs {name}")
    assert not found, "only lpc/assembly.py builds loops and their parts:\n" + "\n".join(found)
    root_calls = {name for _, name in constructed(ast.parse((REPO_ROOT / ROOT).read_text()))}
    assert set(ROOT_ONLY) <= root_calls  # the root does build every one of them


SERVER_ROOT = Path("teleop_server/assembly.py")
COMAU_SETUP = Path("teleop_server/comau/setup.py")
SERVER_ROOT_ONLY = {"TeleopServer": SERVER_ROOT, "TargetPipeline": COMAU_SETUP}
"""What only the ROS-PC's composition root constructs outside the tests, and where (a robot's
pipeline is built by its kit's own setup, which the root calls)."""


def test_only_the_ros_pc_root_builds_the_server_and_the_comau_pipeline() -> None:
    """`teleop-server`, the measurement tools and the benchmarks get the server and the
    pipeline from `teleop_server.assembly`, so what is measured is what is served."""
    found = []
    for path in python_files(REPO_ROOT):
        relative = path.relative_to(REPO_ROOT)
        if relative.parts[0] == "tests":
            continue
        for line, name in constructed(ast.parse(path.read_text(encoding="utf-8"))):
            if name in SERVER_ROOT_ONLY and relative != SERVER_ROOT_ONLY[name]:
                found.append(f"{relative}:{line} constructs {name}")
    assert not found, "only the ROS-PC's root and its kits' setups build them:\n" + "\n".join(found)
    for name, where in SERVER_ROOT_ONLY.items():
        assert name in {
            built for _, built in constructed(ast.parse((REPO_ROOT / where).read_text()))
        }


@pytest.mark.parametrize(
    ("module", "kit"),
    [("c5g_client.cli", "ComauKit"), ("nao_client.cli", "NaoKit")],
)
def test_both_command_lines_build_their_loop_with_the_root_and_run_it_with_lpc_run(
    module: str, kit: str, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """Each CLI's run, in this process against no server: its loop comes from `lpc.assemble`
    with its robot's kit, and `lpc.run` runs it (exit 3: never connected)."""
    import importlib

    seen: list[tuple[str, str]] = []
    real_assemble, real_run = lpc.assemble, lpc.run

    def spy_assemble(config: Any, robot: Any, **parts: Any) -> Any:
        seen.append(("assemble", type(robot).__name__))
        return real_assemble(config, robot, **parts)

    def spy_run(assembled: Any, *, prog: str) -> int:
        seen.append(("run", prog))
        return real_run(assembled, prog=prog)

    monkeypatch.setattr(lpc, "assemble", spy_assemble)
    monkeypatch.setattr(lpc, "run", spy_run)
    cli = importlib.import_module(module)
    report = tmp_path / "report.json"
    status = cli.main(
        ["--port", str(free_port()), "--duration", "0.1", "--no-realtime", "--report", str(report)]
    )
    assert status == 3
    assert seen == [("assemble", kit), ("run", cli.PROG)]
    assert report.is_file()
