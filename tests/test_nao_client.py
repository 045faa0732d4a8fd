"""`nao-client`: its target stage (a/w packets) and its command line."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lpc.outcome import EXIT_OK
from nao_client.cli import main
from nao_client.config import NaoClientConfig
from nao_client.profile import load_nao_profile
from nao_client.target import NaoTargetStage
from protocol import Mode, Packet
from teleop_cli.errors import EXIT_USAGE

PROFILE = load_nao_profile()


class Walk:
    def __init__(self) -> None:
        self.calls: list[tuple[float, float, float, bool]] = []

    def set_walk(self, vx_m_s: float, vy_m_s: float, omega_rad_s: float, standing: bool) -> None:
        self.calls.append((vx_m_s, vy_m_s, omega_rad_s, standing))


def _compute(stage: NaoTargetStage, mode: Mode, values: tuple[float, ...]) -> tuple[bool, list]:
    current = np.full(6, 0.5)
    out = np.zeros(6)
    ok = stage.compute(Packet(seq=1, values=values, mode=mode), current, current, out)
    return ok, out.tolist()


def test_arm_packets_are_clamped_into_naos_limits_and_counted() -> None:
    stage = NaoTargetStage(PROFILE, Walk())
    ok, out = _compute(stage, Mode.ARM_ANGLES, (1.5, 0.1, -0.5, 1.5, -0.1, 0.5))
    assert ok and out == pytest.approx([1.5, 0.1, -0.5, 1.5, -0.1, 0.5]) and stage.clamped == 0
    ok, out = _compute(stage, Mode.ARM_ANGLES, (0.0, 1.57, 0.0, 0.0, -1.57, 0.0))
    assert ok and stage.clamped == 1
    assert out == pytest.approx([0.0, 1.32645, -0.0349066, 0.0, -1.32645, 0.0349066])
    assert not stage.listening and stage.modality_name == "NAO"


def test_walk_packets_go_to_the_robot_and_keep_the_arm_target() -> None:
    walk = Walk()
    stage = NaoTargetStage(PROFILE, walk)
    ok, out = _compute(stage, Mode.WALKING, (0.05, 0.0, -0.3, 1.0, 0.0, 0.0))
    assert ok and out == [0.5] * 6
    assert walk.calls == [(0.05, 0.0, -0.3, True)]


@pytest.mark.parametrize(
    "values",
    [
        (0.0, 0.0, 0.0, 0.5, 0.0, 0.0),
        (0.0, 0.0, 0.0, 1.0, 1.0, 0.0),
        (3.0, 0.0, 0.0, 1.0, 0.0, 0.0),
        (0.0, 0.0, 9.0, 1.0, 0.0, 0.0),
    ],
)
def test_a_walk_packet_nao_cannot_obey_is_rejected(values: tuple[float, ...]) -> None:
    walk = Walk()
    stage = NaoTargetStage(PROFILE, walk)
    ok, _ = _compute(stage, Mode.WALKING, values)
    assert not ok and stage.walk_rejected == 1 and walk.calls == []


def test_defaults_are_naos_period() -> None:
    config = NaoClientConfig()
    assert config.period_ms == 10.0
    assert config.period_ns == 10_000_000


@pytest.mark.parametrize(
    ("argv", "names"),
    [
        (["--period-ms", "2"], "--period-ms"),
        (["--walk-timeout-s", "0"], "--walk-timeout-s"),
        (["--modality", "absolute"], "--modality"),
        (["--port", "0"], "--port"),
    ],
)
def test_a_bad_flag_is_one_line_and_exit_2(
    argv: list[str], names: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(argv) == EXIT_USAGE
    err = capsys.readouterr().err
    assert err.startswith("nao-client: error: ") and err.count("\n") == 1 and names in err, err


def test_an_unwritable_report_is_refused_before_the_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["--report", str(tmp_path / "missing" / "r.json")]) == EXIT_USAGE
    assert "--report" in capsys.readouterr().err


def test_print_config_shows_naos_keys(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--print-config", "--period-ms", "20"]) == EXIT_OK
    out = capsys.readouterr().out
    assert "period_ms = 20.0" in out and "walk_timeout_s" in out and "modality" not in out
