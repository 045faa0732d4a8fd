"""The interpolator study on a few seconds of each source: rows, determinism, the thesis finding."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from c5g_client.profile import load_profile
from measurement import interpolator_study as study_mod
from measurement.interpolator_study import (
    STUDY_ORDER,
    TargetStream,
    main,
    study,
    tick_targets,
)
from teleop_server.sources import DEFAULT_BVH_PATH

PERIOD_S = 0.002
SOURCES = [str(DEFAULT_BVH_PATH), "synthetic"]


@pytest.fixture(scope="module")
def studies() -> dict[str, study_mod.SourceStudy]:
    profile = load_profile()
    return {spec: study(spec, duration_s=4.0, profile=profile) for spec in SOURCES}


def test_newest_target_at_its_arrival_tick_older_ones_superseded() -> None:
    profile = load_profile()
    values = np.zeros((4, 6))
    values[:, 0] = [0.1, 0.2, 0.3, 0.4]
    # Arrivals at 0, 1 ms, 1.5 ms (the same tick as 1 ms: the first superseded), 5 ms.
    stream = TargetStream(name="t", arrival_s=np.array([0.0, 0.001, 0.0015, 0.005]), values=values)
    ticks = tick_targets(stream, profile, PERIOD_S, extra_ticks=2)
    assert ticks.target[:, 0].tolist() == pytest.approx([0.1, 0.3, 0.3, 0.4, 0.4, 0.4])
    assert ticks.new.tolist() == [True, True, False, True, False, False]
    assert ticks.last_arrival_tick == 3
    assert ticks.superseded == 1


def test_targets_are_clamped_like_the_client() -> None:
    profile = load_profile()
    values = np.zeros((1, 6))
    values[0, 2] = math.radians(30.0)  # joint 3's upper limit is 0 degrees
    ticks = tick_targets(
        TargetStream(name="t", arrival_s=np.zeros(1), values=values), profile, PERIOD_S,
        extra_ticks=0,
    )  # fmt: skip
    assert ticks.target[0, 2] == pytest.approx(0.0)
    assert ticks.clamped == 1


def test_one_row_per_interpolator_and_source(studies: dict[str, study_mod.SourceStudy]) -> None:
    for one in studies.values():
        assert [r.interpolator for r in one.results] == list(STUDY_ORDER)
        for r in one.results:
            assert r.rms_error_deg <= r.max_error_deg
            assert set(r.violations) == {"position", "velocity", "acceleration", "jerk"}


def test_ruckig_keeps_every_limit(studies: dict[str, study_mod.SourceStudy]) -> None:
    for one in studies.values():
        ruckig = next(r for r in one.results if r.interpolator == "ruckig")
        assert ruckig.violations == {"position": 0, "velocity": 0, "acceleration": 0, "jerk": 0}


def test_ruckig_follows_closer_and_sooner_than_stop_and_go(
    studies: dict[str, study_mod.SourceStudy],
) -> None:
    # Thesis 4.2.4: the stop-and-go interpolator made the robot slow; online generation fixed it.
    for one in studies.values():
        rows = {r.interpolator: r for r in one.results}
        ruckig, stop_and_go = rows["ruckig"], rows["stop-and-go"]
        assert ruckig.rms_error_deg < stop_and_go.rms_error_deg
        assert ruckig.lag_s is not None
        assert stop_and_go.lag_s is None or ruckig.lag_s < stop_and_go.lag_s
        assert stop_and_go.stops > 0
        assert ruckig.stops == 0


def test_the_study_is_deterministic(studies: dict[str, study_mod.SourceStudy]) -> None:
    again = study("synthetic", duration_s=4.0)
    assert [r.as_dict() for r in again.results] == [
        r.as_dict() for r in studies["synthetic"].results
    ]


def test_cli_prints_the_table_and_writes_json_and_plot(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out_json, out_png = tmp_path / "study.json", tmp_path / "study.png"
    code = main(["--source", "synthetic", "--duration", "2", "--json", str(out_json),
                 "--plot", str(out_png)])  # fmt: skip
    assert code == 0
    table = capsys.readouterr().out.splitlines()
    assert table[0].startswith("| source | interpolator |")
    assert len(table) == 2 + len(STUDY_ORDER)
    document = json.loads(out_json.read_text())
    assert [r["interpolator"] for r in document["rows"]] == list(STUDY_ORDER)
    assert document["period_s"] == PERIOD_S
    assert out_png.read_bytes()[:4] == b"\x89PNG"


def test_cli_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--duration", "0"]) == 2
    assert main(["--source", str(tmp_path / "missing.bvh")]) == 1
    assert "missing.bvh" in capsys.readouterr().err
