"""The JSON report and the trajectory CSV keep SPEC section 7's contract exactly."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from c5g_client.profile import RobotProfile, load_profile
from lpc.errors import ConfigError, ReportError
from lpc.report import (
    build_report,
    check_writable,
    write_report,
    write_trajectory,
)
from run_files.trajectory import read_trajectory
from tests.test_loop import PERIOD_S, joints, make_loop, run

# Written out, not imported: the contract is the SPEC's text, not the module's constants.
SPEC_REPORT_KEYS = [
    "period_s",
    "duration_s",
    "ticks",
    "deadline_misses",
    "max_consecutive_misses",
    "skipped_releases",
    "wake_latency_us",
    "exec_time_us",
    "packets",
    "link",
    "scheduling",
    "modality",
    "faults",
]
SPEC_PERCENTILES = ["p50", "p90", "p99", "p999", "max"]
SPEC_PACKETS = ["received", "applied", "superseded", "stale", "ignored", "rejected", "seq_gaps"]
SPEC_LINK = ["connects", "disconnects", "watchdog_holds"]
SPEC_SCHEDULING = ["policy", "priority", "mlockall", "cpu_affinity"]
SPEC_CSV_HEADER = (
    "t_s,seq,target_1,target_2,target_3,target_4,target_5,target_6,"
    "cmd_1,cmd_2,cmd_3,cmd_4,cmd_5,cmd_6,meas_1,meas_2,meas_3,meas_4,meas_5,meas_6,"
    "wake_us,exec_us,override_pct"
)


@pytest.fixture(scope="module")
def profile() -> RobotProfile:
    return load_profile()


def _summary(profile: RobotProfile, ticks: int = 60):  # type: ignore[no-untyped-def]
    target = profile.home_rad + 0.05

    def exec_ns(tick: int) -> int:
        return 2_300_000 if tick in (20, 21) else 100_000

    loop, _ = make_loop(
        profile,
        ticks=ticks,
        exec_ns=exec_ns,
        packets=lambda tick: [joints(tick + 1, target)] if 5 <= tick < 10 else [],
        fault_after_misses=2,
    )
    return run(loop)


def test_report_has_the_spec_keys_in_order(profile: RobotProfile, tmp_path: Path) -> None:
    summary = _summary(profile)
    path = tmp_path / "report.json"
    write_report(path, build_report(summary))
    report = json.loads(path.read_text())
    assert list(report)[: len(SPEC_REPORT_KEYS)] == SPEC_REPORT_KEYS
    assert list(report["wake_latency_us"]) == SPEC_PERCENTILES
    assert list(report["exec_time_us"]) == SPEC_PERCENTILES
    assert list(report["packets"])[: len(SPEC_PACKETS)] == SPEC_PACKETS
    # SPEC's keys first, then the failed connect attempts.
    assert list(report["link"]) == [*SPEC_LINK, "connect_failures"]
    assert list(report["scheduling"])[: len(SPEC_SCHEDULING)] == SPEC_SCHEDULING
    assert report["period_s"] == PERIOD_S
    assert report["ticks"] == 60
    assert report["deadline_misses"] == 2
    assert report["max_consecutive_misses"] == 2
    assert report["modality"] == "CRCOPEN_POS_ABSOLUTE"
    assert report["packets"]["applied"] == 5
    assert report["link"]["watchdog_holds"] == 0  # 120 ms: shorter than the stale timeout
    (fault,) = report["faults"]
    assert set(fault) == {"kind", "tick", "t_s", "detail"}
    assert fault["kind"] == "timeout" and fault["tick"] == 21
    pm = next(pm for pm in report["post_mortem"] if pm["kind"] == "fault")
    assert pm["columns"] == SPEC_CSV_HEADER.split(",")
    assert len(pm["rows"]) == 22  # ticks 0..21: fewer than 50 happened before the fault
    assert pm["rows"][-1][0] == pytest.approx(21 * PERIOD_S)
    # t0_ns puts the CSV's t_s back on the monotonic clock (the end-to-end join needs it).
    assert report["t0_ns"] == summary.t0_ns == int(summary.trace.release_ns[0])


def test_the_ticks_that_applied_a_packet_have_a_section_of_their_own(profile: RobotProfile) -> None:
    """Five packets, applied at ticks 5-9, whose deadline work takes 300 us (the others'
    100 us, in the scripted link's part): the section counts those five ticks and gives their
    times, not the others'."""
    target = profile.home_rad + 0.05

    def exec_ns(tick: int) -> int:
        return 300_000 if 5 <= tick < 10 else 100_000

    loop, _ = make_loop(
        profile,
        ticks=60,
        exec_ns=exec_ns,
        packets=lambda tick: [joints(tick + 1, target + 0.01 * tick)] if 5 <= tick < 10 else [],
    )
    report = build_report(run(loop))
    section = report["applying_ticks"]
    assert section["ticks"] == report["packets"]["applied"] == 5
    assert list(section["exec_time_us"]) == SPEC_PERCENTILES
    assert list(section["parts_us"]) == list(report["exec_parts_us"])
    assert section["exec_time_us"]["p50"] == section["exec_time_us"]["max"] == 300.0
    assert section["parts_us"]["decode"]["p50"] == 300.0
    assert report["exec_time_us"]["p50"] == report["exec_parts_us"]["decode"]["p50"] == 100.0


def test_trajectory_csv_has_the_spec_header_and_one_row_per_tick(
    profile: RobotProfile, tmp_path: Path
) -> None:
    summary = _summary(profile)
    path = tmp_path / "trajectory.csv"
    write_trajectory(path, summary)
    assert path.read_text().splitlines()[0] == SPEC_CSV_HEADER
    columns = read_trajectory(path)
    assert len(columns["t_s"]) == 60
    assert np.allclose(np.diff(columns["t_s"]), PERIOD_S)
    # seq is the newest applied packet's, 0 before any.
    assert list(columns["seq"][:6]) == [0, 0, 0, 0, 0, 6]
    assert columns["seq"][-1] == 10
    assert np.allclose(columns["cmd_1"], summary.trace.cmd[:, 0], atol=1e-9)
    assert columns["wake_us"][22] == pytest.approx(600.0)


def test_a_robots_extra_columns_follow_the_spec_columns(
    profile: RobotProfile, tmp_path: Path
) -> None:
    summary = _summary(profile)
    path = tmp_path / "trajectory.csv"
    ticks = len(summary.trace)
    extra = {"base_x": np.linspace(0.0, 0.5, ticks), "posture": np.ones(ticks)}
    write_trajectory(path, summary, extra_columns=extra)
    assert path.read_text().splitlines()[0] == SPEC_CSV_HEADER + ",base_x,posture"
    columns = read_trajectory(path)
    assert columns["base_x"] == pytest.approx(extra["base_x"])
    assert columns["cmd_1"] == pytest.approx(summary.trace.cmd[:, 0], abs=1e-9)
    with pytest.raises(ReportError, match="column posture has shape"):
        write_trajectory(path, summary, extra_columns={"posture": np.ones(ticks + 1)})


def test_report_json_is_standard_even_with_non_finite_numbers(tmp_path: Path) -> None:
    path = tmp_path / "r.json"
    write_report(path, {"a": float("inf"), "b": [float("nan"), 1.0]})
    assert json.loads(path.read_text()) == {"a": None, "b": [None, 1.0]}


def test_unwritable_paths_are_refused_before_the_run(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="does not exist"):
        check_writable(tmp_path / "missing" / "r.json", "report")
    with pytest.raises(ConfigError, match="is a directory"):
        check_writable(tmp_path, "report")
    check_writable(tmp_path / "fine.json", "report")
