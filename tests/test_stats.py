"""Percentiles on known data, the tick recorder and the statistics of its log."""

from __future__ import annotations

import numpy as np
import pytest

from lpc.errors import ConfigError
from lpc.stats import (
    PARTS,
    PERCENTILE_KEYS,
    TickRecorder,
    deadline_miss_mask,
    deadline_misses,
    max_consecutive_misses,
    percentiles_us,
)

PERIOD_NS = 2_000_000
ZERO6 = np.zeros(6)


def test_percentiles_of_1_to_1000_us() -> None:
    samples_ns = np.arange(1, 1001) * 1000  # 1..1000 µs
    result = percentiles_us(samples_ns)
    assert list(result) == list(PERCENTILE_KEYS)
    # numpy "linear": position (n - 1) * q between sorted samples.
    assert result["p50"] == pytest.approx(500.5)
    assert result["p90"] == pytest.approx(900.1)
    assert result["p99"] == pytest.approx(990.01)
    assert result["p999"] == pytest.approx(999.001)
    assert result["max"] == 1000.0


def test_percentiles_of_empty_input_are_zero() -> None:
    assert percentiles_us([]) == dict.fromkeys(PERCENTILE_KEYS, 0.0)


def test_percentiles_of_one_sample() -> None:
    assert percentiles_us([2500]) == dict.fromkeys(PERCENTILE_KEYS, 2.5)


def test_deadline_misses_on_made_up_ticks() -> None:
    release = np.arange(10, dtype=np.int64) * PERIOD_NS
    end = release + 500_000
    end[[2, 3, 4, 7]] = release[[2, 3, 4, 7]] + PERIOD_NS + 1  # ends after its next release
    end[8] = release[8] + PERIOD_NS  # exactly at the next release: not a miss
    mask = deadline_miss_mask(release, end, PERIOD_NS)
    assert mask.tolist() == [False, False, True, True, True, False, False, True, False, False]
    assert deadline_misses(release, end, PERIOD_NS) == 4
    assert max_consecutive_misses(mask) == 3


@pytest.mark.parametrize(
    ("mask", "expected"),
    [([], 0), ([False] * 5, 0), ([True], 1), ([True] * 6, 6), ([1, 1, 0, 1, 1, 1, 0, 1], 3)],
)
def test_max_consecutive_misses(mask: list[bool], expected: int) -> None:
    assert max_consecutive_misses(mask) == expected


def fill(recorder: TickRecorder, ticks: int, late: set[int] = frozenset()) -> None:  # type: ignore[assignment]
    for k in range(ticks):
        release = k * PERIOD_NS
        start = release + 10_000 + k
        end = start + (PERIOD_NS + 1 if k in late else 200_000)
        recorder.record(
            release, start, end, k, 1_000, 2_000, 3_000, 4_000, ZERO6 + k, ZERO6 - k, ZERO6
        )


def test_recorder_stores_rows_and_accounts_deadlines() -> None:
    recorder = TickRecorder(100, period_ns=PERIOD_NS)
    fill(recorder, 20, late={5, 6, 12})
    log = recorder.log()
    assert len(log) == 20
    assert log.wake_latency_ns.tolist() == [10_000 + k for k in range(20)]
    assert log.deadline_misses == 3
    assert log.max_consecutive_misses == 2
    assert log.part("sim").tolist() == [4_000] * 20
    assert log.part_ns.shape == (20, len(PARTS))
    assert log.seq.dtype == np.uint64
    assert log.target[7].tolist() == [7.0] * 6
    assert log.cmd[7].tolist() == [-7.0] * 6
    summary = log.summary()
    assert summary["ticks"] == 20
    assert summary["deadline_misses"] == 3
    assert set(summary["parts_us"]) == set(PARTS)


def test_recorder_grows_by_whole_chunks() -> None:
    recorder = TickRecorder(8, period_ns=PERIOD_NS, chunk_ticks=5)
    fill(recorder, 20)
    assert recorder.chunks == 4  # 8 + 5 + 5 + 5 rows
    log = recorder.log()
    assert log.seq.tolist() == list(range(20))
    assert recorder.ticks == 20


def test_empty_recorder() -> None:
    log = TickRecorder(4, period_ns=PERIOD_NS).log()
    assert len(log) == 0
    assert log.deadline_misses == 0
    assert log.summary()["wake_latency_us"]["max"] == 0.0


@pytest.mark.parametrize("kwargs", [{"capacity_ticks": 0}, {"period_ns": 0}, {"chunk_ticks": 0}])
def test_recorder_refuses_bad_sizes(kwargs: dict[str, int]) -> None:
    args = {"capacity_ticks": 4, "period_ns": PERIOD_NS} | kwargs
    with pytest.raises(ConfigError):
        TickRecorder(args.pop("capacity_ticks"), **args)
