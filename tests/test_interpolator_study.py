"""The interpolator study on a few seconds of each source: rows, determinism, the thesis finding."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from c5g_client.profile import load_profile
from measurement.study import cli as study_mod
from measurement.study.cli import (
    COMBINATIONS,
    THESIS,
    Combination,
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


def rows_of(one: study_mod.SourceStudy) -> dict[tuple[str, str, str], study_mod.InterpolatorResult]:
    return {(r.filter.split("(")[0], r.interpolator, r.feedforward): r for r in one.results}


REQUIRED_KEYS = {"source", "filter", "interpolator", "feedforward", "operator_lag_ms",
                 "rms_err_deg", "rms_err_at_lag_deg", "violations", "peak_v_ratio",
                 "peak_a_ratio", "peak_j_ratio", "rms_jerk_deg_s3"}  # fmt: skip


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


def test_one_row_per_combination_and_source(studies: dict[str, study_mod.SourceStudy]) -> None:
    for one in studies.values():
        assert [(r.interpolator, r.feedforward) for r in one.results] == [
            (c.interpolator, c.feedforward) for c in COMBINATIONS
        ]
        for r in one.results:
            assert r.rms_error_deg <= r.max_error_deg
            assert set(r.violations) == {"position", "velocity", "acceleration", "jerk"}
            assert set(r.as_dict()) >= REQUIRED_KEYS


def test_ruckig_keeps_every_limit_with_and_without_feedforward(
    studies: dict[str, study_mod.SourceStudy],
) -> None:
    for one in studies.values():
        for r in one.results:
            if r.interpolator == "ruckig":
                assert r.violation_count == 0, (r.filter, r.feedforward)


def test_ruckig_follows_closer_and_sooner_than_stop_and_go(
    studies: dict[str, study_mod.SourceStudy],
) -> None:
    # Thesis 4.2.4: the stop-and-go interpolator made the robot slow; online generation fixed it.
    for one in studies.values():
        rows = rows_of(one)
        ruckig = rows["moving-average", "ruckig", "none"]
        stop_and_go = rows["moving-average", "stop-and-go", "none"]
        assert ruckig.rms_error_deg < stop_and_go.rms_error_deg
        assert ruckig.lag_s is not None
        assert stop_and_go.lag_s is None or ruckig.lag_s < stop_and_go.lag_s
        assert stop_and_go.stops > 0
        assert ruckig.stops == 0


def test_the_low_lag_settings_follow_the_operator_sooner_than_the_thesis(
    studies: dict[str, study_mod.SourceStudy],
) -> None:
    """The One Euro filter with feed-forward trails the operator by less than the thesis's
    settings, with a smaller error, on both sources (4 s of each here; the README has the whole
    runs)."""
    for one in studies.values():
        rows = rows_of(one)
        thesis = rows["moving-average", "ruckig", "none"].operator
        new = rows["one-euro", "ruckig", "velocity"].operator
        assert thesis.lag_ms is not None and new.lag_ms is not None
        assert new.lag_ms < thesis.lag_ms
        assert new.rms_err_deg < thesis.rms_err_deg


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
    assert table[0].startswith("| source | filter | interpolator | feed-forward |")
    assert len(table) == 2 + 2 * len(COMBINATIONS)  # noise 0 and 10 mm
    document = json.loads(out_json.read_text())
    assert [r["interpolator"] for r in document["rows"]] == 2 * [
        c.interpolator for c in COMBINATIONS
    ]
    assert all(set(row) >= REQUIRED_KEYS for row in document["rows"])
    assert document["period_s"] == PERIOD_S
    assert out_png.read_bytes()[:4] == b"\x89PNG"


def test_cli_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--duration", "0"]) == 2
    assert main(["--source", str(tmp_path / "missing.bvh")]) == 1
    assert "missing.bvh" in capsys.readouterr().err
    assert main(["--one-euro-beta", "-1"]) == 2
    assert "--one-euro-beta: must be a finite number from 0 to 1e+06, got -1" in (
        capsys.readouterr().err
    )


def test_cli_combines_the_values_given(tmp_path: Path) -> None:
    out_json = tmp_path / "study.json"
    code = main(["--source", "synthetic", "--noise-mm", "10", "--duration", "2",
                 "--filter", "one-euro", "--filter", "none", "--interpolator", "ruckig",
                 "--interpolator", "pid", "--json", str(out_json)])  # fmt: skip
    assert code == 0
    rows = json.loads(out_json.read_text())["rows"]
    combos = {(r["filter"].split("(")[0], r["interpolator"], r["feedforward"]) for r in rows}
    assert combos == {("one-euro", "ruckig", "none"), ("one-euro", "ruckig", "velocity"),
                      ("one-euro", "pid", "none"), ("none", "ruckig", "none"),
                      ("none", "ruckig", "velocity"), ("none", "pid", "none")}  # fmt: skip
    assert all("noise 10 mm" in r["source"] for r in rows)


def test_thesis_settings_are_the_first_combination_defaults() -> None:
    assert Combination(filter="moving-average", interpolator="ruckig", feedforward="none") == THESIS


def test_rows_carry_the_arm_error(studies: dict[str, study_mod.SourceStudy]) -> None:
    """Every row has the arm error (SPEC 4) of the targets sent (exact without a filter, outside
    the bands) and of the command, and joints 4 and 5's lag and RMS."""
    for one in studies.values():
        for r in one.results:
            row = r.as_dict()
            assert "error_deg" not in row["wrist"]  # the old wrist error is gone
            sent, cmd = row["arm_error"]["sent"], row["arm_error"]["cmd"]
            assert sent["jumps_per_min"] >= 0.0
            for key in ("reach_error_deg", "hand_error_deg"):
                assert set(sent[key]) == {"rows", "p50", "p95", "max", "rms"}
                if r.interpolator != "stop-and-go":  # the thesis's eORL stops at every target
                    # The command follows the operator (the inverted mapping was 100-150° off).
                    assert cmd[key]["p50"] < 20.0, (r.source, r.filter, key, cmd[key])
            if r.filter == "none":
                assert sent["reach_error_deg"]["p50"] < 1e-6
                assert sent["hand_error_deg"]["p50"] < 1e-6
            assert len(row["wrist"]["lag_ms"]) == len(row["wrist"]["rms_err_deg"]) == 2
    table = study_mod.markdown_table([r for one in studies.values() for r in one.results])
    assert "sent reach/hand err p95 (deg)" in table and "lag j4/j5 (ms)" in table
