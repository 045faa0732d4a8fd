"""teleop_cli.model_cli beyond flags: a positional field, switches that are no setting, a parsed
namespace, `parse_or_status`, the start every model-configured tool shares, and the tuples of
any length (one or more values after the flag, or a repeated flag, with their items' choices and
bounds)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Annotated, Literal

import pytest
from pydantic import BaseModel, ConfigDict, Field

from teleop_cli.errors import EXIT_USAGE, UsageError
from teleop_cli.flags import Flag
from teleop_cli.model_cli import EXIT_PRINTED, ModelCommandLine, Parsed
from teleop_cli.values import host_and_port


class Job(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    run_dir: Annotated[Path, Flag(positional=True, metavar="RUN_DIR")] = Field(
        description="the run folder"
    )
    rate_hz: Annotated[float, Flag(name="--rate")] = Field(
        default=2.0, gt=0.0, description="how often"
    )


CLI = ModelCommandLine(Job, prog="job", description="A job.", switches={"--list": "list, exit"})


def test_a_positional_field_is_given_by_position() -> None:
    parsed = CLI.parse(["here", "--rate", "3"])
    assert parsed.config == Job(run_dir=Path("here"), rate_hz=3.0)
    assert parsed.switches == frozenset()


def test_a_positional_field_can_come_from_the_file_and_the_command_line_wins(
    tmp_path: Path,
) -> None:
    path = tmp_path / "job.toml"
    path.write_text('run_dir = "from-file"\n')
    assert CLI.parse(["--config", str(path)]).config.run_dir == Path("from-file")
    assert CLI.parse(["--config", str(path), "given"]).config.run_dir == Path("given")


def test_a_missing_positional_is_one_line_naming_its_metavar() -> None:
    with pytest.raises(UsageError) as caught:
        CLI.parse([])
    assert str(caught.value) == "RUN_DIR: Field required"


def test_a_positional_shows_in_the_usage_by_its_metavar() -> None:
    text = CLI.build_parser().format_help()
    assert "[RUN_DIR]" in text and "the run folder" in text and "--list" in text


def test_a_switch_is_reported_and_is_not_a_setting(tmp_path: Path) -> None:
    parsed = CLI.parse(["x", "--list"])
    assert parsed.switches == frozenset({"--list"})
    assert "list" not in CLI.as_toml(parsed.config)


def test_a_nested_field_cannot_be_positional() -> None:
    class Inner(BaseModel):
        path: Annotated[Path, Flag(positional=True)] = Path()

    class Outer(BaseModel):
        inner: Inner = Field(default_factory=Inner)

    with pytest.raises(TypeError, match="only a top-level field"):
        ModelCommandLine(Outer, prog="o", description="O.")


def test_a_namespace_of_the_parser_is_validated_as_parse_does() -> None:
    namespace = CLI.build_parser().parse_args(["there"])
    assert CLI.from_namespace(namespace).config == Job(run_dir=Path("there"))


def test_parse_or_status_returns_what_to_run_or_the_status(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    parsed = CLI.parse_or_status(["x"])
    assert isinstance(parsed, Parsed) and parsed.config.run_dir == Path("x")
    assert CLI.parse_or_status(["x", "--rate", "inf"]) == EXIT_USAGE
    assert capsys.readouterr().err == (
        "job: error: --rate: must be a finite number > 0, got inf (see --help)\n"
    )
    assert CLI.parse_or_status(["x", "--rate", "0"], see_help=False) == EXIT_USAGE
    assert capsys.readouterr().err == "job: error: --rate: must be a finite number > 0, got 0\n"
    assert CLI.parse_or_status(["--help"]) == 0
    assert "RUN_DIR" in capsys.readouterr().out
    assert CLI.parse_or_status(["x", "--print-config"]) == EXIT_PRINTED
    printed = tmp_path / "printed.toml"
    printed.write_text(capsys.readouterr().out)
    assert CLI.parse(["--config", str(printed)]).config == Job(run_dir=Path("x"))


class Sweep(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    sigma_mm: Annotated[tuple[Annotated[float, Field(ge=0.0)], ...], Flag(metavar="SIGMA")] = Field(
        default=(0.0, 10.0), description="one run each"
    )
    shape: Annotated[tuple[Literal["round", "square"], ...], Flag(repeatable=True)] = Field(
        default=(), description="shapes"
    )


SWEEP = ModelCommandLine(Sweep, prog="sweep", description="A sweep.")


def test_a_tuple_of_any_length_takes_one_or_more_values_after_its_flag(tmp_path: Path) -> None:
    assert SWEEP.parse([]).config.sigma_mm == (0.0, 10.0)
    assert SWEEP.parse(["--sigma-mm", "5"]).config.sigma_mm == (5.0,)
    assert SWEEP.parse(["--sigma-mm", "1", "2", "3"]).config.sigma_mm == (1.0, 2.0, 3.0)
    assert "--sigma-mm SIGMA [SIGMA ...]" in SWEEP.build_parser().format_usage()
    with pytest.raises(UsageError, match=r"^--sigma-mm: expected at least one argument$"):
        SWEEP.parse(["--sigma-mm"])
    config = SWEEP.parse(["--sigma-mm", "4", "8", "--shape", "square"]).config
    path = tmp_path / "sweep.toml"
    path.write_text(SWEEP.as_toml(config))
    assert SWEEP.parse(["--config", str(path)]).config == config


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--sigma-mm", "1", "-2"], "--sigma-mm: must be a finite number >= 0, got -2"),
        (["--sigma-mm", "nan"], "--sigma-mm: must be a finite number >= 0, got nan"),
        (["--shape", "round", "--shape", "oval"], "--shape: invalid choice: 'oval'"),
    ],
)
def test_a_tuple_s_items_have_the_choices_and_bounds_of_their_type(
    argv: list[str], message: str
) -> None:
    with pytest.raises(UsageError, match=f"^{re.escape(message)}"):
        SWEEP.parse(argv)


def test_a_bad_item_in_the_file_names_the_file_and_key(tmp_path: Path) -> None:
    path = tmp_path / "sweep.toml"
    path.write_text("sigma_mm = [1.0, -3.0]\n")
    with pytest.raises(UsageError, match=r"sigma_mm: must be a finite number >= 0, got -3$"):
        SWEEP.parse(["--config", str(path)])


@pytest.mark.parametrize(
    ("text", "parts"),
    [("h:1", ("h", 1)), ("127.0.0.1:5100", ("127.0.0.1", 5100)), ("[::1]:65535", ("::1", 65535))],
)
def test_host_and_port_splits_an_address(text: str, parts: tuple[str, int]) -> None:
    assert host_and_port(text) == parts


@pytest.mark.parametrize("text", ["localhost", "h:0", "h:65536", ":5", "h:x", "[]:5"])
def test_host_and_port_refuses_what_is_not_an_address(text: str) -> None:
    with pytest.raises(ValueError, match=r"^must be HOST:PORT, got "):
        host_and_port(text)
