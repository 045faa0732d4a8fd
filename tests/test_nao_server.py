"""`teleop-server --robot nao`: the a/w stream over real TCP, its flags and its errors."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from protocol import NAO_MODES, Mode, Packet
from teleop_server.cli import EXIT_FAILURE, EXIT_USAGE, main
from teleop_server.nao.gestures import GestureConfig
from teleop_server.nao.walk import WalkSpeeds
from tests.conftest import ProcessGroup
from tests.test_server import connect, finish, read_until_eof, start_server
from tests.test_server import decode_all as decode_whole_packets

FRAMES = 60  # 2 s of the 30 Hz synthetic operator


def decode_all(data: bytes) -> list[Packet]:
    """Every packet of a NAO stream: whole packets, each of a NAO mode."""
    packets = decode_whole_packets(data)
    assert all(packet.mode in NAO_MODES for packet in packets)
    return packets


def test_the_nao_stream_has_one_arm_packet_per_frame_and_walk_packets(
    processes: ProcessGroup, port: int, tmp_path: Path
) -> None:
    commands = tmp_path / "commands.txt"
    commands.write_text("0.5 altxatu\n1.0 kaixo\n", encoding="utf-8")
    log = tmp_path / "server.log"
    server = start_server(
        processes, port, log, "--robot", "nao", "--source", "synthetic", "--duration", "2",
        "--pace", "none", "--once", "--wait-clients", "1", "--commands", str(commands),
    )  # fmt: skip
    with connect(port) as sock:
        packets = decode_all(read_until_eof(sock))
    code, text = finish(server, log)
    assert code == 0, text
    assert [p.seq for p in packets] == list(range(1, len(packets) + 1))
    arms = [p for p in packets if p.mode is Mode.ARM_ANGLES]
    walks = [p for p in packets if p.mode is Mode.WALKING]
    assert len(arms) == FRAMES
    assert len(arms) + len(walks) == len(packets)
    assert packets[0].mode is Mode.ARM_ANGLES and packets[1].mode is Mode.WALKING
    assert walks[0].values == (0.0,) * 6  # crouched, still
    assert (0.0, 0.0, 0.0, 1.0, 0.0, 0.0) in [w.values for w in walks]  # "altxatu": stands up
    assert "kaixo" in text and "repeat" in text
    assert "spoken: 1 obeyed, 1 answered repeat" in text


def test_commands_from_standard_input(processes: ProcessGroup, port: int, tmp_path: Path) -> None:
    log = tmp_path / "server.log"
    with log.open("wb") as err:
        server = processes.start(
            "teleop-server", "--port", str(port), "--robot", "nao", "--duration", "2",
            "--pace", "realtime", "--once", "--wait-clients", "1", "--commands", "-",
            stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=err,
        )  # fmt: skip
    assert server.stdin is not None
    with connect(port) as sock:
        server.stdin.write(b"0 zutik jarri\n")
        server.stdin.close()
        packets = decode_all(read_until_eof(sock))
    code, text = finish(server, log)
    assert code == 0, text
    walks = [p.values for p in packets if p.mode is Mode.WALKING]
    assert walks[-1] == (0.0, 0.0, 0.0, 1.0, 0.0, 0.0), text


def test_nao_flags_reach_the_configuration() -> None:
    from teleop_server.cli import COMMAND_LINE

    argv = ["--robot", "nao", "--step-threshold", "0.3", "--turn-speed", "0.2"]
    config = COMMAND_LINE.parse(argv).config
    assert config.gestures == GestureConfig(step_threshold_m=0.3)
    assert config.walk == WalkSpeeds(turn_rad_s=0.2)


@pytest.mark.parametrize(
    ("argv", "names"),
    [
        (["--commands", "x.txt"], "--commands applies to --robot nao only"),
        (["--robot", "pepper"], "--robot"),
        (["--robot", "nao", "--step-threshold", "0"], "--step-threshold"),
        (["--robot", "nao", "--turn-threshold", "95"], "--turn-threshold"),
        (["--robot", "nao", "--walk-speed", "nan"], "--walk-speed"),
        (["--robot", "nao", "--turn-speed", "-1"], "--turn-speed"),
    ],
)
def test_a_bad_nao_flag_is_one_line_and_exit_2(
    argv: list[str], names: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(argv) == EXIT_USAGE
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and names in err, err


def test_a_bad_commands_file_names_its_line_and_exit_1(
    tmp_path: Path, port: int, capsys: pytest.CaptureFixture[str]
) -> None:
    commands = tmp_path / "commands.txt"
    commands.write_text("1 altxatu\nsoon eseri\n", encoding="utf-8")
    argv = ["--robot", "nao", "--commands", str(commands), "--port", str(port), "--once"]
    assert main(argv) == EXIT_FAILURE
    err = capsys.readouterr().err
    assert "commands.txt:2: a line starts with its time in seconds" in err
    assert "Traceback" not in err
    assert main(["--robot", "nao", "--commands", str(tmp_path / "none.txt")]) == EXIT_FAILURE
    assert "cannot read the commands file" in capsys.readouterr().err
