"""`teleop-server` command line: usage errors, startup failures, convert-bvh, in-process runs."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from teleop_server.assembly import serving_settings
from teleop_server.cli import EXIT_FAILURE, EXIT_OK, EXIT_USAGE, main
from teleop_server.config import ServerConfig
from teleop_server.sources import DEFAULT_BVH_PATH
from tests.conftest import ProcessGroup
from tests.test_server import (
    IO_TIMEOUT_S,
    connect,
    decode_all,
    finish,
    read_until_eof,
    start_server,
    write_recording,
)


def _one_error_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("teleop-server: error: ")
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize(
    ("argv", "names"),
    [
        (["--port", "70000"], "--port"),
        (["--port", "http"], "--port"),
        (["--mode", "cartesian"], "--mode"),
        (["--arm", "both"], "--arm"),
        (["--filter-window", "0"], "--filter-window"),
        (["--rate", "0"], "--rate"),
        (["--rate", "nan"], "--rate"),
        (["--duration", "-1"], "--duration"),
        (["--pace", "fast"], "--pace"),
        (["--wait-clients", "-1"], "--wait-clients"),
        (["--once", "--loop-source"], "--loop-source"),
        (["--wait-clients", "3", "--max-clients", "2"], "--max-clients"),
        (["--allow", "not-a-network"], "--allow"),
        (["--client-queue", "0"], "--client-queue"),
        (["--loop", "tokio"], "--loop"),
        (["--no-such-flag"], "--no-such-flag"),
        (["--ik-scale", "0"], "--ik-scale"),
        (["--ik-offset-mm", "1", "2"], "--ik-offset-mm"),
        (["--ik-orientation-deg", "0", "nan", "0"], "--ik-orientation-deg"),
        (["--hand-length", "-0.1"], "--hand-length"),
        (["--duration", "inf"], "--duration: must be a finite number > 0, got inf"),
        (["--rate", "inf"], "--rate: must be a finite number > 0 and <= 100000, got inf"),
        (["--ik-scale", "nan"], "--ik-scale: must be a finite number > 0, got nan"),
        (["--seed", "-1"], "--seed: must be an integer >= 0, got -1"),
        (["--rt-priority", "-1"], "--rt-priority: must be an integer from 0 to 99, got -1"),
        (["--filter", "kalman"], "--filter"),
        (["--one-euro-min-cutoff", "0"], "--one-euro-min-cutoff"),
        (["--one-euro-beta", "-1"], "--one-euro-beta"),
        (["--one-euro-d-cutoff", "inf"], "--one-euro-d-cutoff"),
        (["--one-euro-wrist-min-cutoff", "0"], "--one-euro-wrist-min-cutoff: must be a finite"),
        (["--one-euro-wrist-beta", "-1"], "--one-euro-wrist-beta: must be a finite"),
        (["--one-euro-wrist-d-cutoff", "nan"], "--one-euro-wrist-d-cutoff: must be a finite"),
        (["--noise-mm", "-1"], "--noise-mm"),
        (["--noise-mm", "nan"], "--noise-mm"),
        (["--source", "x.jsonl", "--noise-mm", "5"], "--noise-mm"),
        (["--seed", "-3"], "--seed"),
    ],
)
def test_a_bad_flag_value_is_one_line_naming_the_flag_and_exit_2(
    capsys: pytest.CaptureFixture[str], argv: list[str], names: str
) -> None:
    assert main(argv) == EXIT_USAGE
    assert names in _one_error_line(capsys)


def test_print_config_prints_the_file_and_flags_merged_and_exits_0(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    path = tmp_path / "server.toml"
    path.write_text('mode = "ik"\nallow = ["10.0.0.0/8"]\nik_offset_mm = [3000, 0, 1000]\n')
    assert main(["--config", str(path), "--rate", "60", "--print-config"]) == EXIT_OK
    out = capsys.readouterr().out
    printed = tomllib.loads(out)
    assert printed["mode"] == "ik"
    assert printed["rate_hz"] == 60.0
    assert printed["allow"] == ["10.0.0.0/8"]
    assert printed["ik_offset_mm"] == [3000.0, 0.0, 1000.0]
    again = tmp_path / "printed.toml"
    again.write_text(out)
    assert main(["--config", str(again), "--print-config"]) == EXIT_OK
    assert capsys.readouterr().out == out


def test_a_bad_configuration_file_is_one_line_naming_file_and_key_and_exit_2(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    path = tmp_path / "server.toml"
    path.write_text("[filter]\nwindow = 0\n")
    assert main(["--config", str(path)]) == EXIT_USAGE
    line = _one_error_line(capsys)
    assert f"{path}: filter.window: must be an integer from 1 to 10000, got 0" in line


@pytest.mark.parametrize(
    ("text", "key", "hint"),
    [
        ("filter_window = 5\n", "filter_window", "filter.window"),
        ("one_euro_beta = 2\n", "one_euro_beta", "filter.one_euro.beta"),
        ("walk_speed_m_s = 0.1\n", "walk_speed_m_s", "walk.forward_m_s"),
        ("step_threshold_m = 0.3\n", "step_threshold_m", "gestures.step_threshold_m"),
    ],
)
def test_a_flat_key_of_a_nested_group_points_to_its_table_key(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, text: str, key: str, hint: str
) -> None:
    path = tmp_path / "server.toml"
    path.write_text(text)
    assert main(["--config", str(path)]) == EXIT_USAGE
    line = _one_error_line(capsys)
    assert f"{path}: {key}: not a configuration key (did you mean {hint}?)" in line


def test_the_filter_name_alone_is_the_filter_table_s_kind(tmp_path: Path) -> None:
    from teleop_server.cli import COMMAND_LINE

    path = tmp_path / "server.toml"
    path.write_text('filter = "moving-average"\n')
    config = COMMAND_LINE.parse(["--config", str(path), "--filter-window", "7"]).config
    assert (config.filter.kind, config.filter.window) == ("moving-average", 7)


def test_help_exits_zero(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--help"]) == EXIT_OK
    out = capsys.readouterr().out
    for flag in ("--source", "--mode", "--pace", "--wait-clients", "--once", "--send-log"):
        assert flag in out
    assert "convert-bvh" in out


def test_defaults_are_the_documented_ones() -> None:
    config = ServerConfig()
    assert (config.host, config.port, config.mode, config.arm) == (
        "127.0.0.1",
        5000,
        "joints",
        "left",
    )
    assert (config.pace, config.rate_hz, config.filter.window) == ("realtime", 30.0, 20)
    assert (config.wait_clients, config.once, config.send_log) == (0, False, None)
    assert (config.filter.kind, config.noise_mm) == ("one-euro", 0.0)


def test_filter_flags_choose_the_filter_and_its_parameters() -> None:
    from teleop_server.cli import COMMAND_LINE

    args = ["--filter", "one-euro", "--one-euro-min-cutoff", "0.5", "--one-euro-beta", "2",
            "--one-euro-d-cutoff", "3"]  # fmt: skip
    settings = COMMAND_LINE.parse(args).config.filter
    assert settings.kind == "one-euro"
    p = settings.one_euro
    assert (p.min_cutoff_hz, p.beta, p.d_cutoff_hz) == (0.5, 2.0, 3.0)
    window = COMMAND_LINE.parse(
        ["--filter", "moving-average", "--filter-window", "7"]
    ).config.filter
    assert (window.kind, window.window) == ("moving-average", 7)
    # A parameter alone changes the server's default filter, which stays One Euro.
    beta = COMMAND_LINE.parse(["--one-euro-beta", "0.5"]).config.filter
    assert (beta.kind, beta.one_euro.beta, beta.one_euro.min_cutoff_hz) == ("one-euro", 0.5, 1.0)


def test_the_wrist_group_has_flags_and_a_table_of_its_own(tmp_path: Path) -> None:
    """`--one-euro-wrist-*` and `[filter.one_euro_wrist]` set joints 4-5's parameters and
    leave the arm's (`--one-euro-*`) as they are, and the reverse."""
    from teleop_server.cli import COMMAND_LINE

    args = ["--one-euro-wrist-min-cutoff", "5", "--one-euro-wrist-beta", "20",
            "--one-euro-wrist-d-cutoff", "2", "--one-euro-beta", "4"]  # fmt: skip
    settings = COMMAND_LINE.parse(args).config.filter
    w = settings.one_euro_wrist
    assert (w.min_cutoff_hz, w.beta, w.d_cutoff_hz) == (5.0, 20.0, 2.0)
    assert (settings.one_euro.beta, settings.one_euro.min_cutoff_hz) == (4.0, 1.0)
    path = tmp_path / "server.toml"
    path.write_text("[filter.one_euro_wrist]\nbeta = 6\n")
    settings = COMMAND_LINE.parse(["--config", str(path)]).config.filter
    assert (settings.kind, settings.one_euro_wrist.beta) == ("one-euro", 6.0)
    assert settings.one_euro_wrist.min_cutoff_hz == 3.0 and settings.one_euro.beta == 3.0


def test_allow_admits_only_peers_in_the_networks() -> None:
    """`--allow` as the server gets it from the root (its serving settings)."""
    settings = serving_settings(ServerConfig(allow=("10.0.0.0/8", "::1/128")))  # type: ignore[arg-type]
    assert settings.admits("10.1.2.3")
    assert settings.admits("::1")
    assert settings.admits("::ffff:10.0.0.7")
    assert not settings.admits("127.0.0.1")
    assert not settings.admits("garbage")
    assert serving_settings(ServerConfig()).admits("192.0.2.1")


def test_an_unknown_source_is_one_line_and_exit_1(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, port: int
) -> None:
    missing = tmp_path / "missing.jsonl"
    assert main(["--source", str(missing), "--port", str(port)]) == EXIT_FAILURE
    assert "missing.jsonl" in _one_error_line(capsys)
    assert main(["--source", "kinect", "--port", str(port)]) == EXIT_FAILURE
    assert "kinect" in _one_error_line(capsys)


def test_a_malformed_recording_names_its_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, port: int
) -> None:
    recording = write_recording(tmp_path / "rec.jsonl", 5)
    recording.write_text(recording.read_text() + '{"t": 1.0, "joints": {"neck": [0, 0]}}\n')
    argv = ["--source", str(recording), "--pace", "none", "--once", "--port", str(port)]
    assert main(argv) == EXIT_FAILURE
    assert "rec.jsonl" in _one_error_line_of(capsys.readouterr().err)


def _one_error_line_of(err: str) -> str:
    errors = [line for line in err.splitlines() if line.startswith("teleop-server: error: ")]
    assert len(errors) == 1, err
    assert "Traceback" not in err
    return errors[0]


def test_a_port_in_use_is_one_line_and_exit_1(
    capsys: pytest.CaptureFixture[str], port: int
) -> None:
    with socket.socket() as holder:
        holder.bind(("127.0.0.1", port))
        holder.listen()
        assert main(["--port", str(port), "--duration", "1"]) == EXIT_FAILURE
    line = _one_error_line_of(capsys.readouterr().err)
    assert f"127.0.0.1:{port}" in line
    assert "already in use" in line


def test_a_host_that_is_not_this_machine_is_one_line_and_exit_1(
    capsys: pytest.CaptureFixture[str], port: int
) -> None:
    # 203.0.113.0/24 is TEST-NET-3: never a local address, and no name lookup is involved.
    assert main(["--host", "203.0.113.7", "--port", str(port)]) == EXIT_FAILURE
    assert "203.0.113.7" in _one_error_line_of(capsys.readouterr().err)


def test_once_without_clients_runs_in_process_and_writes_the_send_log(
    tmp_path: Path, port: int
) -> None:
    recording = write_recording(tmp_path / "rec.jsonl", 25, invalid=(3,))
    send_log = tmp_path / "send.log"
    argv = ["--source", str(recording), "--pace", "none", "--once", "--port", str(port),
            "--send-log", str(send_log), "--loop", "asyncio"]  # fmt: skip
    assert main(argv) == EXIT_OK
    rows = [[int(x) for x in line.split()] for line in send_log.read_text().splitlines()]
    assert [row[0] for row in rows] == list(range(1, 25))
    assert all(len(row) == 3 and 0 < row[1] <= row[2] for row in rows)


def test_convert_bvh_end_to_end_then_stream_the_recording(
    processes: ProcessGroup, port: int, tmp_path: Path
) -> None:
    recording = tmp_path / "sample.jsonl"
    convert = processes.start("teleop-server", "convert-bvh", str(DEFAULT_BVH_PATH), str(recording))
    _, err = convert.communicate(timeout=IO_TIMEOUT_S)
    assert convert.returncode == 0, err
    lines = recording.read_text().splitlines()
    assert len(lines) > 100
    first = json.loads(lines[0])
    assert {"t", "joints"} <= first.keys()
    assert {"neck", "left_shoulder", "right_shoulder", "left_hand"} <= first["joints"].keys()
    log_path = tmp_path / "server.log"
    server = start_server(
        processes, port, log_path, "--source", str(recording), "--pace", "none", "--once",
        "--wait-clients", "1", "--mode", "ik",
    )  # fmt: skip
    with connect(port) as sock:
        packets = decode_all(read_until_eof(sock))
    code, log = finish(server, log_path)
    assert code == 0, log
    assert [p.seq for p in packets] == list(range(1, len(packets) + 1))
    assert len(packets) == len(lines)  # every frame of the sample has the driving hand


def test_convert_bvh_of_a_bad_file_is_one_line_and_exit_1(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n")
    assert main(["convert-bvh", str(bad), str(tmp_path / "out.jsonl")]) == EXIT_FAILURE
    assert "bad.bvh" in _one_error_line(capsys)
    assert main(["convert-bvh", str(bad)]) == EXIT_USAGE
    _one_error_line(capsys)


def test_python_dash_m_runs_the_same_command() -> None:
    result = subprocess.run(
        [sys.executable, "-m", "teleop_server", "--port", "-1"],
        capture_output=True,
        text=True,
        timeout=IO_TIMEOUT_S,
        check=False,
    )
    assert result.returncode == EXIT_USAGE
    assert "--port" in result.stderr


def test_rt_priority_is_best_effort_and_said_in_the_log(
    processes: ProcessGroup, port: int, tmp_path: Path
) -> None:
    recording = write_recording(tmp_path / "rec.jsonl", 10)
    log_path = tmp_path / "server.log"
    server = start_server(
        processes, port, log_path, "--source", str(recording), "--pace", "none", "--once",
        "--rt-priority", "5",
    )  # fmt: skip
    code, log = finish(server, log_path)
    assert code == 0, log
    assert (
        "running under SCHED_FIFO priority 5" in log or "SCHED_FIFO priority 5 not obtained" in log
    )


def test_ik_scale_offset_and_orientation_flags_reach_the_packets(
    processes: ProcessGroup, port: int, tmp_path: Path
) -> None:
    """SPEC 4 (eq. 4.14): x = s p_X + x0, y = -s p_Y + y0, z = s p_Z + z0. With the scale halved
    and other offsets, every packet is the default's affine image; the orientation is the flag's."""
    recording = write_recording(tmp_path / "rec.jsonl", 10)
    runs = {}
    for name, extra in (
        ("default", ()),
        ("custom", ("--ik-scale", "500", "--ik-offset-mm", "1000", "10", "900",
                    "--ik-orientation-deg", "10", "120", "-5")),
    ):  # fmt: skip
        log_path = tmp_path / f"{name}.log"
        server = start_server(
            processes, port, log_path, "--source", str(recording), "--mode", "ik",
            "--pace", "none", "--once", "--wait-clients", "1", *extra,
        )  # fmt: skip
        with connect(port) as sock:
            data = read_until_eof(sock)
        code, log = finish(server, log_path)
        assert code == 0, log
        runs[name] = decode_all(data)
    assert len(runs["default"]) == len(runs["custom"]) == 10
    for default, custom in zip(runs["default"], runs["custom"], strict=True):
        x, y, z = default.values[:3]
        p_x, minus_p_y, p_z = (x - 2000.0) / 1000.0, y / 1000.0, (z - 1200.0) / 1000.0
        expected = (500 * p_x + 1000, 500 * minus_p_y + 10, 500 * p_z + 900)
        assert custom.values[:3] == pytest.approx(expected, abs=1e-9)
        assert custom.values[3:] == (10.0, 120.0, -5.0)
        assert default.values[3:] == (0.0, 135.0, 0.0)
