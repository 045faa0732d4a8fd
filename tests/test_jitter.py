"""c5g-jitter: cyclictest output parsing, the JSON contract, and a short real run of all rows."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from measurement.analysis.percentiles import cyclictest_command, parse_cyclictest, run_cyclictest
from measurement.errors import LogError, MeasurementError
from measurement.jitter.cli import ROW_NAMES, JitterRow, main, merge_rows, rows_to_json
from measurement.jitter.load import background_load

CYCLICTEST_OUTPUT = """\
# /dev/cpu_dma_latency set to 0us
# Histogram
000000 000000
000001 000000
000002 000003
000003 000005
000004 000001
000005 000000
# Total: 000000009
# Min Latencies: 00002
# Avg Latencies: 00003
# Max Latencies: 00912
# Histogram Overflows: 00002
# Histogram Overflow at cycle number:
# Thread 0: 00004 00007
"""
PERCENTILE_KEYS = {"p50", "p90", "p99", "p999", "max"}


def test_cyclictest_histogram_becomes_samples() -> None:
    result = parse_cyclictest(CYCLICTEST_OUTPUT)
    assert result.ticks == 11  # 9 in the histogram + 2 overflows
    assert result.overflows == 2
    assert result.max_us == 912
    assert sorted(result.latency_ns.tolist()) == ([2000] * 3 + [3000] * 5 + [4000] + [912_000] * 2)
    p = result.percentiles_us()
    assert p["p50"] == 3.0
    assert p["max"] == 912.0


def test_cyclictest_output_without_histogram_is_refused() -> None:
    with pytest.raises(LogError, match="histogram"):
        parse_cyclictest("T: 0 ( 1234) P:80 I:2000 C:  10000 Min: 3 Act: 5 Avg: 4 Max: 20\n")


def test_cyclictest_command_line() -> None:
    command = cyclictest_command(interval_us=2000, loops=500, priority=80, cpu=1)
    assert command == ["cyclictest", "-p", "80", "-i", "2000", "-m", "-l", "500", "-q",
                       "-h", "20000", "-a", "1"]  # fmt: skip
    other = cyclictest_command(interval_us=2000, loops=5, priority=None, cpu=None)
    assert "-p" not in other
    assert "-a" not in other


def test_missing_cyclictest_says_how_to_install_it() -> None:
    reason = run_cyclictest(["/nonexistent/cyclictest", "-l", "1"], timeout_s=5)
    assert isinstance(reason, str)
    assert reason.startswith("unavailable")
    assert "rt-tests" in reason


def test_json_keys_for_available_and_unavailable_rows() -> None:
    rows = [
        JitterRow(name="project-loop", latency_ns=np.array([1000, 2000, 3000], dtype=np.int64)),
        JitterRow(name="cyclictest", available=False, note="unavailable: not found"),
    ]
    document = rows_to_json(rows, period_s=0.002, duration_s=1.0, load=False, scheduling=None)
    assert {"period_s", "duration_s", "rows"} <= set(document)
    first, second = document["rows"]
    for row in (first, second):
        assert {"name", "wake_latency_us", "deadline_misses", "ticks"} <= set(row)
        assert set(row["wake_latency_us"]) == PERCENTILE_KEYS
    assert first["wake_latency_us"]["p50"] == 2.0
    assert first["ticks"] == 3
    assert second["available"] is False
    assert second["wake_latency_us"]["p99"] is None
    json.dumps(document, allow_nan=False)


def test_unknown_row_name_is_refused() -> None:
    with pytest.raises(MeasurementError, match="unknown jitter row"):
        JitterRow(name="fast-loop")


def test_background_load_is_cleaned_up() -> None:
    with background_load(max(os.sched_getaffinity(0))) as processes:
        assert processes
        assert all(p.poll() is None for p in processes)
    assert all(p.poll() is not None for p in processes)


def test_short_run_writes_all_five_rows(tmp_path: Path) -> None:
    out, plot = tmp_path / "jitter.json", tmp_path / "jitter.png"
    status = main(["--duration", "0.5", "--rounds", "2", "--json", str(out), "--plot", str(plot)])
    assert status == 0
    document = json.loads(out.read_text())
    assert document["period_s"] == 0.002
    assert document["duration_s"] == 0.5
    assert [row["name"] for row in document["rows"]] == list(ROW_NAMES)
    for row in document["rows"]:
        assert set(row["wake_latency_us"]) == PERCENTILE_KEYS
        if row["available"]:
            assert row["ticks"] > 0
            assert row["deadline_misses"] >= 0
        else:
            assert row["note"].startswith("unavailable")
    python_rows = {r["name"]: r for r in document["rows"]}
    assert python_rows["project-loop"]["ticks"] == 250
    assert python_rows["naive-sleep"]["ticks"] == 250
    assert plot.stat().st_size > 0


def test_missing_cyclictest_row_says_so(tmp_path: Path) -> None:
    out = tmp_path / "jitter.json"
    status = main(["--duration", "0.2", "--cyclictest", "/nonexistent/cyclictest",
                   "--json", str(out), "--no-realtime"])  # fmt: skip
    assert status == 0
    rows = json.loads(out.read_text())["rows"]
    assert rows[0]["name"] == "cyclictest"
    assert rows[0]["available"] is False
    assert "rt-tests" in rows[0]["note"]
    assert all(r["policy"] == "SCHED_OTHER" for r in rows[1:4])


def test_rounds_are_merged_into_one_row() -> None:
    parts = [
        JitterRow(name="naive-sleep", latency_ns=np.array([1, 2], dtype=np.int64),
                  deadline_misses=1, drift_ms=0.5),
        JitterRow(name="naive-sleep", latency_ns=np.array([3], dtype=np.int64),
                  deadline_misses=2, drift_ms=0.25),
    ]  # fmt: skip
    merged = merge_rows(parts)
    assert merged.latency_ns.tolist() == [1, 2, 3]
    assert merged.deadline_misses == 3
    assert merged.drift_ms == 0.75
    gone = JitterRow(name="naive-sleep", available=False, note="unavailable: x")
    assert merge_rows([parts[0], gone]).available is False
