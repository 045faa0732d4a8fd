"""The tools configured by one pydantic model (`teleop_cli.model_cli`), each case a real process:
``--print-config`` reads back through ``--config`` to the same settings, a flag overrides the
file, and a bad key or value in the file or on the command line is one line and exit 2."""

from __future__ import annotations

import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest

from measurement.processes import console_script

TOOL_TIMEOUT_S = 60.0
EXIT_USAGE = 2


@dataclass(frozen=True, slots=True, kw_only=True)
class Tool:
    """One tool and what its cases need of it."""

    name: str
    argv: tuple[str, ...]
    """A command line that is valid (not all defaults: the round trip carries them)."""
    key: str
    """A key of the file, set to `file_value` there and to `flag_value` by `flag` (as `argv`
    sets it)."""
    flag: str
    file_value: str
    """As TOML."""
    flag_value: str
    typo: str
    """A key misspelt: the did-you-mean names `key`."""
    bad_value: str
    """As TOML and as the flag's text: refused by the model."""

    def __str__(self) -> str:
        return self.name


TOOLS = (
    Tool(
        name="teleop-export",
        argv=("runs/one", "--mcap", "one.mcap", "--arm", "right"),
        key="arm",
        flag="--arm",
        file_value='"left"',
        flag_value="right",
        typo="armm",
        bad_value='"middle"',
    ),
    Tool(
        name="teleop-render",
        argv=("runs/one", "--out", "one.gif", "--fps", "12.5", "--duration", "3", "--no-progress"),
        key="fps",
        flag="--fps",
        file_value="25.0",
        flag_value="12.5",
        typo="fpss",
        bad_value="241",
    ),
    Tool(
        name="teleop-view",
        argv=("--client", "127.0.0.1:5100", "--robot", "nao", "--rate-hz", "20", "--port", "0"),
        key="rate_hz",
        flag="--rate-hz",
        file_value="30.0",
        flag_value="20",
        typo="rate",
        bad_value="500",
    ),
    Tool(
        name="c5g-collision",
        argv=("--client", "127.0.0.1:5100", "--d-min-m", "0.1", "--duration", "5", "--no-status"),
        key="d_min_m",
        flag="--d-min-m",
        file_value="0.05",
        flag_value="0.1",
        typo="d_min",
        bad_value="-1",
    ),
    Tool(
        name="teleop-faults",
        argv=("--scenario", "silence", "--port", "0", "--hold-s", "2"),
        key="hold_s",
        flag="--hold-s",
        file_value="5.0",
        flag_value="2",
        typo="hold",
        bad_value="-1",
    ),
)


def run_tool(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [*console_script(args[0]), *args[1:]],
        capture_output=True,
        text=True,
        timeout=TOOL_TIMEOUT_S,
        cwd=cwd,
        check=False,
    )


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
    path.write_text(f"{tool.typo} = {tool.file_value}\n", encoding="utf-8")
    err = _one_error_line(
        run_tool(tool.name, *tool.argv, "--config", str(path), cwd=tmp_path), tool
    )
    assert f"{path}: {tool.typo}: not a configuration key (did you mean {tool.key}?)" in err


@pytest.mark.parametrize("tool", TOOLS, ids=str)
def test_a_bad_value_is_one_line_naming_the_key_or_the_flag(tool: Tool, tmp_path: Path) -> None:
    path = _config_with(tool, tmp_path, tool.bad_value)
    in_file = run_tool(tool.name, "--config", str(path), cwd=tmp_path)
    assert f": error: {path}: {tool.key}: " in _one_error_line(in_file, tool)
    as_flag = run_tool(tool.name, *tool.argv, tool.flag, tool.bad_value.strip('"'), cwd=tmp_path)
    assert f": error: {tool.flag}: " in _one_error_line(as_flag, tool)
