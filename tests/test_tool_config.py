"""The tools configured by one pydantic model (`teleop_cli.model_cli`), each case a real process:
``--print-config`` reads back through ``--config`` to the same settings, a flag overrides the
file, and a bad key or value in the file or on the command line is one line and exit 2."""

from __future__ import annotations

import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest

from tests.test_tool_endings import run_tool

EXIT_USAGE = 2


@dataclass(frozen=True, slots=True)
class Tool:
    """One tool and what its cases need of it."""

    name: str
    command: str
    """A valid command line, split at spaces, that gives `flag` (and is not all defaults: the
    round trip carries them)."""
    flag: str
    """A flag of `command`; its key in the file is its name with underscores."""
    file_value: str
    """Another value of `flag`'s key, as TOML."""
    bad_value: str
    """A value the model refuses, as TOML and, unquoted, as the flag's text."""

    @property
    def argv(self) -> list[str]:
        return self.command.split()

    @property
    def key(self) -> str:
        return self.flag.removeprefix("--").replace("-", "_")

    @property
    def flag_value(self) -> str:
        return self.argv[self.argv.index(self.flag) + 1]

    def __str__(self) -> str:
        return self.name


TOOLS = (
    Tool("teleop-export", "runs/one --mcap one.mcap --arm right", "--arm", '"left"', '"middle"'),
    Tool("teleop-render", "runs/one --out a.gif --fps 12.5 --no-progress", "--fps", "25.0", "241"),
    Tool("teleop-view", "--client h:5100 --robot nao --rate-hz 20", "--rate-hz", "30.0", "500"),
    Tool("c5g-collision", "--client h:5100 --d-min-m 0.1 --no-status", "--d-min-m", "0.05", "-1"),
    Tool("teleop-faults", "--scenario silence --port 0 --hold-s 2", "--hold-s", "5.0", "-1"),
)  # fmt: skip


def _one_error_line(done: subprocess.CompletedProcess[str], tool: Tool) -> str:
    assert done.returncode == EXIT_USAGE, done.stderr
    assert done.stderr.startswith(f"{tool.name}: error: ") and done.stderr.count("\n") == 1
    return done.stderr


@pytest.mark.parametrize("tool", TOOLS, ids=str)
def test_print_config_reads_back_through_config_to_the_same_settings(
    tool: Tool, tmp_path: Path
) -> None:
    printed = run_tool(tool.name, *tool.argv, "--print-config", cwd=tmp_path)
    assert printed.returncode == 0, printed.stderr
    path = tmp_path / "printed.toml"
    path.write_text(printed.stdout, encoding="utf-8")
    again = run_tool(tool.name, "--config", str(path), "--print-config", cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    assert again.stdout == printed.stdout


def _config_with(tool: Tool, tmp_path: Path, value: str) -> Path:
    """The file `tool.argv` prints, with `tool.key` set to `value` (TOML)."""
    printed = run_tool(tool.name, *tool.argv, "--print-config", cwd=tmp_path)
    assert printed.returncode == 0, printed.stderr
    kept = [line for line in printed.stdout.splitlines() if not line.startswith(f"{tool.key} =")]
    path = tmp_path / "run.toml"
    path.write_text("\n".join([*kept, f"{tool.key} = {value}", ""]), encoding="utf-8")
    return path


@pytest.mark.parametrize("tool", TOOLS, ids=str)
def test_a_flag_overrides_the_file(tool: Tool, tmp_path: Path) -> None:
    path = _config_with(tool, tmp_path, tool.file_value)
    from_file = run_tool(tool.name, "--config", str(path), "--print-config", cwd=tmp_path)
    assert f"{tool.key} = {tool.file_value}\n" in from_file.stdout, from_file.stderr
    flag = (tool.flag, tool.flag_value)
    overridden = run_tool(tool.name, "--config", str(path), *flag, "--print-config", cwd=tmp_path)
    assert overridden.returncode == 0, overridden.stderr
    printed = run_tool(tool.name, *tool.argv, "--print-config", cwd=tmp_path)
    assert overridden.stdout == printed.stdout


@pytest.mark.parametrize("tool", TOOLS, ids=str)
def test_a_misspelt_key_is_one_line_with_a_did_you_mean(tool: Tool, tmp_path: Path) -> None:
    path = tmp_path / "typo.toml"
    path.write_text(f"{tool.key}x = {tool.file_value}\n", encoding="utf-8")
    err = _one_error_line(
        run_tool(tool.name, *tool.argv, "--config", str(path), cwd=tmp_path), tool
    )
    assert f"{path}: {tool.key}x: not a configuration key (did you mean {tool.key}?)" in err


@pytest.mark.parametrize("tool", TOOLS, ids=str)
def test_a_bad_value_is_one_line_naming_the_key_or_the_flag(tool: Tool, tmp_path: Path) -> None:
    path = _config_with(tool, tmp_path, tool.bad_value)
    in_file = run_tool(tool.name, "--config", str(path), cwd=tmp_path)
    assert f": error: {path}: {tool.key}: " in _one_error_line(in_file, tool)
    as_flag = run_tool(tool.name, *tool.argv, tool.flag, tool.bad_value.strip('"'), cwd=tmp_path)
    assert f": error: {tool.flag}: " in _one_error_line(as_flag, tool)
