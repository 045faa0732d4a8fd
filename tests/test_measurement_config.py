"""`teleop-demo`, `c5g-jitter` and `c5g-compare-interpolators` configured by one pydantic model
each: ``--print-config`` reads back through ``--config``, a flag overrides the file, and a bad key
or value is one line naming it, exit 2, before anything runs; the demo's robots are the kits';
the study's filter parameters are the server's."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import pytest

import kits
from measurement.demo import cli as demo
from measurement.demo.robots import DEMO_ROBOTS
from measurement.jitter import cli as jitter
from measurement.study import cli as study
from teleop_cli.errors import EXIT_USAGE
from teleop_server.filters.value_filter import FilterSettings

Main = Callable[[Sequence[str] | None], int]
STUDY_FLAGS = ["--source", "synthetic", "--source", "x.bvh", "--noise-mm", "5", "10",
               "--duration", "3", "--filter", "one-euro", "--interpolator", "pid",
               "--one-euro-wrist-beta", "4"]  # fmt: skip
COMMANDS: dict[str, tuple[Main, list[str]]] = {
    # each command's main, and flags that change a few fields from their defaults
    "teleop-demo": (demo.main, ["--robot", "nao", "--duration", "3", "--no-video", "--mirror"]),
    "c5g-jitter": (jitter.main, ["--period-ms", "4", "--duration", "3", "--no-realtime"]),
    "c5g-compare-interpolators": (study.main, STUDY_FLAGS),
}


def _printed(main: Main, argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    assert main([*argv, "--print-config"]) == 0
    return capsys.readouterr().out


@pytest.mark.parametrize("command", COMMANDS)
def test_print_config_reads_back_through_config(
    command: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    main, flags = COMMANDS[command]
    printed = _printed(main, flags, capsys)
    assert "duration_s = 3.0" in printed
    path = tmp_path / "run.toml"
    path.write_text(printed, encoding="utf-8")
    assert _printed(main, ["--config", str(path)], capsys) == printed


@pytest.mark.parametrize("command", COMMANDS)
def test_a_flag_overrides_the_file(
    command: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    main, _ = COMMANDS[command]
    path = tmp_path / "run.toml"
    path.write_text("duration_s = 3.0\n", encoding="utf-8")
    assert "duration_s = 3.0" in _printed(main, ["--config", str(path)], capsys)
    printed = _printed(main, ["--config", str(path), "--duration", "5"], capsys)
    assert "duration_s = 5.0" in printed and "duration_s = 3.0" not in printed


def _refused(main: Main, argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    """The one line on stderr of a command line refused as a usage error."""
    assert main(argv) == EXIT_USAGE
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    return err


@pytest.mark.parametrize("command", COMMANDS)
def test_a_bad_key_in_the_file_is_one_line_with_the_closest_key(
    command: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "run.toml"
    path.write_text("duraton_s = 3.0\n", encoding="utf-8")
    err = _refused(COMMANDS[command][0], ["--config", str(path)], capsys)
    assert f"{path}: duraton_s: not a configuration key (did you mean duration_s?)" in err


@pytest.mark.parametrize("command", COMMANDS)
def test_a_bad_value_is_one_line_naming_its_key_or_flag(
    command: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    main = COMMANDS[command][0]
    path = tmp_path / "run.toml"
    path.write_text("duration_s = -1.0\n", encoding="utf-8")
    err = _refused(main, ["--config", str(path)], capsys)
    assert f"{path}: duration_s: must be a finite number > 0, got -1" in err
    err = _refused(main, ["--duration", "0"], capsys)
    assert "--duration: must be a finite number > 0, got 0" in err


def test_a_file_s_robot_is_checked_as_the_flag_s(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """What does not apply to the robot is refused whether the file or a flag says it."""
    path = tmp_path / "run.toml"
    path.write_text('robot = "nao"\nmode = "ik"\n', encoding="utf-8")
    assert demo.main(["--config", str(path)]) == EXIT_USAGE
    assert "--mode does not apply" in capsys.readouterr().err
    assert demo.main(["--config", str(path), "--mode", "joints", "--print-config"]) == 0


def test_the_demo_has_an_entry_for_every_kit() -> None:
    assert set(DEMO_ROBOTS) == set(kits.ROBOTS)
    assert demo.DemoConfig().robot == kits.DEFAULT_ROBOT


def test_a_scene_applies_to_a_robot_whose_entry_says_so(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    scene = tmp_path / "scene.json"
    scene.write_text("{}", encoding="utf-8")
    for name, robot in DEMO_ROBOTS.items():
        status = demo.main(["--robot", name, "--scene", str(scene), "--print-config"])
        assert status == (0 if robot.scene else EXIT_USAGE)
        assert ("--scene watches" in capsys.readouterr().err) is not robot.scene


def test_the_study_s_filter_parameters_are_checked_as_the_server_s(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A bad filter parameter names its key in the file or its flag, in the server's bounds."""
    path = tmp_path / "run.toml"
    path.write_text("filter_window = 0\n[one_euro]\nbeta = -1.0\n", encoding="utf-8")
    err = _refused(study.main, ["--config", str(path)], capsys)
    assert f"{path}: filter_window: must be an integer from 1 to 10000, got 0" in err
    assert f"{path}: one_euro.beta: must be a finite number from 0 to 1e+06, got -1" in err
    err = _refused(study.main, ["--noise-mm", "1", "-2"], capsys)
    assert "--noise-mm: must be a finite number >= 0, got -2" in err
    path.write_text("one_euro_beta = 1.0\n", encoding="utf-8")
    err = _refused(study.main, ["--config", str(path)], capsys)
    assert "one_euro_beta: not a configuration key (did you mean one_euro.beta?)" in err


def test_the_study_s_config_gives_the_server_s_filter_of_each_kind(tmp_path: Path) -> None:
    path = tmp_path / "run.toml"
    path.write_text("filter_window = 7\n[one_euro_wrist]\nbeta = 4.0\n", encoding="utf-8")
    config = study.COMMAND_LINE.parse(["--config", str(path), "--one-euro-beta", "2"]).config
    moving = config.filter_settings("moving-average")
    assert moving == FilterSettings(kind="moving-average", window=7, one_euro=config.one_euro,
                                    one_euro_wrist=config.one_euro_wrist)  # fmt: skip
    one_euro = config.filter_settings("one-euro")
    assert (one_euro.one_euro.beta, one_euro.one_euro_wrist.beta) == (2.0, 4.0)
    assert study.StudyConfig().filter_settings("one-euro") == FilterSettings(kind="one-euro")
