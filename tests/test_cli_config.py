"""teleop_cli: a pydantic model's flags, its TOML file and its one-line errors, on a small model
and on the two programs' real models."""

from __future__ import annotations

import argparse
import enum
import re
import tomllib
from pathlib import Path
from typing import Annotated, Literal

import pytest
from pydantic import BaseModel, ConfigDict, Field

from c5g_client.config import ClientConfig
from nao_client.config import NaoClientConfig
from teleop_cli.errors import EXIT_USAGE, UsageError
from teleop_cli.flags import Flag, Nested
from teleop_cli.model_cli import ModelCommandLine
from teleop_cli.parser import ArgumentParser, parse_arguments
from teleop_cli.values import number
from teleop_server.config import ServerConfig


class Colour(enum.StrEnum):
    RED = "red"
    BLUE = "blue"


class Example(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    name: str = Field(default="x", description="a name")
    count: int = Field(default=3, ge=1, le=10, description="how many")
    duration_s: Annotated[float | None, Flag(name="--duration", metavar="S")] = Field(
        default=None, gt=0.0, description="how long"
    )
    colour: Colour = Field(default=Colour.RED, description="a colour")
    shape: Literal["round", "square"] = Field(default="round", description="a shape")
    fast: bool = Field(default=False, description="go fast")
    safe: Annotated[bool, Flag(name="--no-safe")] = Field(default=True, description="unsafe")
    live: Annotated[bool, Flag(negatable=True)] = Field(default=True, description="live")
    offset_mm: tuple[float, float, float] = Field(default=(1.0, 2.0, 3.0), description="offset")
    tags: Annotated[tuple[str, ...], Flag(repeatable=True)] = Field(default=(), description="tag")
    out_path: Annotated[Path | None, Flag(name="--out")] = Field(default=None, description="out")


CLI = ModelCommandLine(Example, prog="example", description="An example.")


def test_without_flags_the_model_defaults_stand() -> None:
    parsed = CLI.parse([])
    assert parsed.config == Example()
    assert not parsed.print_config


def test_every_field_is_a_flag_of_its_type() -> None:
    config = CLI.parse(
        [
            "--name", "y", "--count", "4", "--duration", "2.5", "--colour", "blue",
            "--shape", "square", "--fast", "--no-safe", "--no-live",
            "--offset-mm", "4", "5", "6", "--tags", "a", "--tags", "b", "--out", "o.json",
        ]
    ).config  # fmt: skip
    assert config == Example(
        name="y",
        count=4,
        duration_s=2.5,
        colour=Colour.BLUE,
        shape="square",
        fast=True,
        safe=False,
        live=False,
        offset_mm=(4.0, 5.0, 6.0),
        tags=("a", "b"),
        out_path=Path("o.json"),
    )


def test_help_shows_the_descriptions_and_defaults() -> None:
    text = CLI.build_parser().format_help()
    assert "how many (default 3)" in text
    assert "--duration S" in text
    assert "--live, --no-live" in text
    assert "--config FILE" in text and "--print-config" in text


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--duration", "inf"], "--duration: must be a finite number > 0, got inf"),
        (["--duration", "nan"], "--duration: must be a finite number > 0, got nan"),
        (["--duration", "-1"], "--duration: must be a finite number > 0, got -1"),
        (["--count", "0"], "--count: must be an integer from 1 to 10, got 0"),
        (["--offset-mm", "1", "inf", "3"], "--offset-mm: must be a finite number, got inf"),
    ],
)
def test_a_bad_value_names_the_flag_and_what_it_takes(argv: list[str], message: str) -> None:
    with pytest.raises(UsageError) as caught:
        CLI.parse(argv)
    assert str(caught.value) == message


def test_a_parser_error_is_a_usage_error_not_an_exit() -> None:
    with pytest.raises(UsageError, match="invalid choice"):
        CLI.parse(["--colour", "green"])
    with pytest.raises(UsageError, match="unrecognized arguments"):
        ArgumentParser(prog="p").parse_args(["--nope"])


def test_the_file_sets_fields_and_flags_override_it(tmp_path: Path) -> None:
    path = tmp_path / "run.toml"
    path.write_text('count = 5\nduration_s = 2\ncolour = "blue"\ntags = ["a"]\n')
    config = CLI.parse(["--config", str(path), "--count", "6"]).config
    assert (config.count, config.duration_s, config.colour, config.tags) == (
        6,
        2.0,
        Colour.BLUE,
        ("a",),
    )


def test_print_config_reads_back_to_the_same_configuration(tmp_path: Path) -> None:
    parsed = CLI.parse(["--print-config", "--duration", "4", "--tags", "t", "--no-live"])
    assert parsed.print_config
    text = CLI.as_toml(parsed.config)
    assert "out_path" in text.splitlines()[1]  # unset fields are named in a comment
    path = tmp_path / "printed.toml"
    path.write_text(text)
    assert CLI.parse(["--config", str(path)]).config == parsed.config


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("count = 0\n", "{path}: count: must be an integer from 1 to 10, got 0"),
        ("duration_s = inf\n", "{path}: duration_s: must be a finite number > 0, got inf"),
        ("cuont = 2\n", "{path}: cuont: not a configuration key (did you mean count?)"),
        ("count = \n", "{path}: not valid TOML: "),
        ('colour = "green"\n', "{path}: colour: "),
    ],
)
def test_a_bad_file_is_one_line_naming_the_file_and_key(
    tmp_path: Path, text: str, message: str
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(UsageError) as caught:
        CLI.parse(["--config", str(path)])
    assert str(caught.value).startswith(message.format(path=path))
    assert "\n" not in str(caught.value)


def test_a_flag_that_fixes_a_bad_file_value_wins(tmp_path: Path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text("count = 0\n")
    assert CLI.parse(["--config", str(path), "--count", "2"]).config.count == 2


def test_a_missing_or_undecodable_file_is_one_line(tmp_path: Path) -> None:
    with pytest.raises(UsageError, match="cannot read the configuration"):
        CLI.parse(["--config", str(tmp_path / "missing.toml")])
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(UsageError, match="not UTF-8"):
        CLI.parse(["--config", str(binary)])


class Deep(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    rate_hz: Annotated[float, Flag(name="--deep-rate", metavar="HZ")] = Field(
        default=2.0, gt=0.0, description="a rate"
    )
    label: str | None = Field(default=None, description="a label")


class Inner(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    kind: Annotated[Literal["a", "b"], Flag(name="--thing")] = Field(
        default="a", description="which thing"
    )
    size_mm: float = Field(default=1.0, gt=0.0, description="its size")
    deep: Annotated[Deep, Nested(prefix="deep", group="deep things")] = Field(default_factory=Deep)


class WithTables(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    count: int = Field(default=3, ge=1, description="how many")
    thing: Annotated[Inner, Nested(shorthand="kind", group="things")] = Field(
        default=Inner(kind="b"), description="the thing"
    )


NESTED = ModelCommandLine(WithTables, prog="nested", description="Nested.")


def test_a_nested_models_fields_are_flags_named_by_prefix_or_flag() -> None:
    config = NESTED.parse(["--thing", "a", "--thing-size-mm", "2", "--deep-rate", "3"]).config
    assert config.thing == Inner(kind="a", size_mm=2.0, deep=Deep(rate_hz=3.0))
    assert NESTED.flag("thing.deep.rate_hz") == "--deep-rate"
    assert NESTED.flag("thing.deep.label") == "--deep-label"


def test_a_nested_flag_alone_keeps_the_enclosing_default() -> None:
    """``--thing-size-mm`` changes the size of the model's default thing (kind b), not of a
    thing of Inner's own defaults (kind a)."""
    assert NESTED.parse(["--thing-size-mm", "2"]).config.thing == Inner(kind="b", size_mm=2.0)
    assert NESTED.parse([]).config == WithTables()


def test_nested_help_shows_the_sections_and_the_enclosing_default() -> None:
    text = NESTED.build_parser().format_help()
    assert "things:" in text and "deep things:" in text
    assert "which thing (default b)" in text
    assert "--deep-rate HZ" in text


def test_a_nested_model_is_a_table_of_the_file_and_flags_override_it(tmp_path: Path) -> None:
    path = tmp_path / "run.toml"
    path.write_text("count = 4\n[thing]\nsize_mm = 2\n[thing.deep]\nrate_hz = 5\n")
    config = NESTED.parse(["--config", str(path), "--deep-rate", "6"]).config
    assert config == WithTables(count=4, thing=Inner(kind="b", size_mm=2.0, deep=Deep(rate_hz=6)))


def test_a_bare_value_is_the_shorthand_of_its_table(tmp_path: Path) -> None:
    path = tmp_path / "run.toml"
    path.write_text('thing = "a"\n')
    config = NESTED.parse(["--config", str(path), "--thing-size-mm", "5"]).config
    assert config.thing == Inner(kind="a", size_mm=5.0)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[thing.deep]\nrate_hz = 0\n", "{path}: thing.deep.rate_hz: must be a finite number > 0"),
        ("[thing]\nsise_mm = 1\n", "{path}: thing.sise_mm: not a configuration key (did you"
         " mean thing.size_mm?)"),
        ("deep_rate = 1\n", "{path}: deep_rate: not a configuration key (did you mean"
         " thing.deep.rate_hz?)"),
        ("[thing]\ndeep = 3\n", "{path}: thing.deep: must be a table ([thing.deep] with"
         " rate_hz, label), got 3"),
        ('thing = "c"\n', "{path}: thing.kind: "),
    ],
)  # fmt: skip
def test_a_bad_nested_value_names_the_file_and_dotted_key(
    tmp_path: Path, text: str, message: str
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(UsageError) as caught:
        NESTED.parse(["--config", str(path)])
    assert str(caught.value).startswith(message.format(path=path))


def test_a_bad_nested_flag_names_the_flag() -> None:
    with pytest.raises(UsageError) as caught:
        NESTED.parse(["--deep-rate", "0"])
    assert str(caught.value) == "--deep-rate: must be a finite number > 0, got 0"


def test_nested_print_config_reads_back_and_names_unset_keys(tmp_path: Path) -> None:
    parsed = NESTED.parse(["--thing-size-mm", "7", "--deep-rate", "8"])
    text = NESTED.as_toml(parsed.config)
    assert "thing.deep.label" in text.splitlines()[1]
    assert tomllib.loads(text)["thing"]["deep"] == {"rate_hz": 8.0}
    path = tmp_path / "printed.toml"
    path.write_text(text)
    assert NESTED.parse(["--config", str(path)]).config == parsed.config


def test_two_fields_with_one_flag_name_are_refused() -> None:
    class Clash(BaseModel):
        deep_rate: float = 1.0
        thing: Inner = Field(default_factory=Inner)

    with pytest.raises(TypeError, match="--deep-rate is the flag of both"):
        ModelCommandLine(Clash, prog="p", description="")


@pytest.mark.parametrize("model", [ClientConfig, NaoClientConfig, ServerConfig])
def test_the_programs_defaults_print_and_read_back(model: type[BaseModel], tmp_path: Path) -> None:
    cli = ModelCommandLine(model, prog="p", description="")
    printed = cli.as_toml(model())
    tomllib.loads(printed)
    path = tmp_path / "defaults.toml"
    path.write_text(printed)
    assert cli.parse(["--config", str(path)]).config == model()


@pytest.mark.parametrize(
    ("model", "period_ms", "rate_hz"),
    [
        (ClientConfig, 0.4, 100.0),
        (ClientConfig, 16.0, 62.5),
        (NaoClientConfig, 10.0, 100.0),
        (NaoClientConfig, 20.0, 50.0),
    ],
)
def test_the_state_rate_is_100_hz_or_the_loop_rate_when_that_is_lower(
    model: type[ClientConfig | NaoClientConfig], period_ms: float, rate_hz: float
) -> None:
    """Every period a robot allows runs with the default state rate (a fixed 100 Hz was above
    the 16 ms and 20 ms loops' rates and refused them)."""
    config = model(period_ms=period_ms)
    assert config.state_rate_hz is None
    assert config.state_rate_in_effect_hz == rate_hz
    assert model(period_ms=period_ms, state_rate_hz=10.0).state_rate_in_effect_hz == 10.0


def test_a_state_rate_above_the_loop_rate_names_both_flags() -> None:
    cli = ModelCommandLine(ClientConfig, prog="c5g-client", description="")
    with pytest.raises(UsageError, match=r"--state-rate-hz 100 is above the loop's 62\.5 Hz"):
        cli.parse(["--period-ms", "16", "--state-rate-hz", "100"])


@pytest.mark.parametrize(
    ("model", "page"), [(ServerConfig, "server.md"), (ClientConfig, "client.md")]
)
def test_the_documented_examples_are_valid_configuration_files(
    model: type[BaseModel], page: str
) -> None:
    """The TOML example of the server's and of the client's page in docs/ loads, through
    --config as a user's file would."""
    text = (Path(__file__).resolve().parents[1] / "docs" / page).read_text(encoding="utf-8")
    blocks = re.findall(r"```toml\n(.*?)```", text, flags=re.S)
    assert len(blocks) == 1
    cli = ModelCommandLine(model, prog="p", description="")
    cli.validate({}, tomllib.loads(blocks[0]), Path(page))


def test_the_configuration_page_s_examples_load_and_its_keys_exist() -> None:
    """Every TOML example of docs/configuration.md loads into the model its first line names
    (``# server.toml: teleop-server ...``), through --config as a user would; every dotted key
    the page's table lists is a key of the server's model."""
    page = (Path(__file__).resolve().parents[1] / "docs" / "configuration.md").read_text("utf-8")
    models: dict[str, type[BaseModel]] = {
        "teleop-server": ServerConfig,
        "c5g-client": ClientConfig,
        "nao-client": NaoClientConfig,
    }
    blocks = re.findall(r"```toml\n(.*?)```", page, flags=re.S)
    assert len(blocks) >= 3
    for text in blocks:
        tool = re.match(r"# \S+: (\S+)", text)
        assert tool is not None, text
        cli = ModelCommandLine(models[tool.group(1)], prog="p", description="")
        cli.validate({}, tomllib.loads(text), Path("configuration.md"))
    server = ModelCommandLine(ServerConfig, prog="p", description="")
    rows = re.findall(r"^\| `\[([a-z_.]+)\]` \| [^|]+ \| (.+) \|$", page, flags=re.M)
    assert len(rows) == 6  # filter, filter.one_euro, filter.one_euro_wrist, wrist, gestures, walk
    for table, keys in rows:
        for key, flag in re.findall(r"`([a-z_]+)` \(`(--[a-z-]+)`\)", keys):
            assert server.flag(f"{table}.{key}") == flag


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("inf", "--n: must be a finite number > 0, got inf"),
        ("nan", "--n: must be a finite number > 0, got nan"),
        ("-1", "--n: must be a finite number > 0, got -1"),
        ("x", "--n: must be a finite number > 0, got 'x'"),
    ],
)
def test_a_number_flag_refuses_what_is_outside_its_bounds_naming_the_flag(
    text: str, message: str
) -> None:
    parser = ArgumentParser(prog="p")
    parser.add_argument("--n", type=number(gt=0))
    parser.add_argument("--k", type=number(integer=True, ge=1, le=99))
    with pytest.raises(UsageError) as caught:
        parser.parse_args(["--n", text])
    assert str(caught.value) == message
    with pytest.raises(UsageError, match="--k: must be an integer from 1 to 99, got 100"):
        parser.parse_args(["--k", "100"])
    assert parser.parse_args(["--n", "0.5", "--k", "7"]) == argparse.Namespace(n=0.5, k=7)


def test_parse_arguments_returns_the_status_of_a_usage_error_or_of_help(
    capsys: pytest.CaptureFixture[str],
) -> None:
    parser = ArgumentParser(prog="p")
    parser.add_argument("--n", type=number(gt=0), default=1.0)

    def check(args: argparse.Namespace) -> None:
        if args.n > 10:
            raise UsageError("--n: too many")

    assert parse_arguments("p", parser, ["--n", "2"], check) == argparse.Namespace(n=2.0)
    assert parse_arguments("p", parser, ["--n", "20"], check) == EXIT_USAGE
    assert capsys.readouterr().err == "p: error: --n: too many (see --help)\n"
    assert parse_arguments("p", parser, ["--help"], check) == 0
    assert "--n" in capsys.readouterr().out
