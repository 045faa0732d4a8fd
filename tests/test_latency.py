"""The end-to-end join on made-up logs: first applied tick, superseded seqs, the t0 estimate."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from measurement.analysis.latency import (
    SendRecords,
    estimate_t0_ns,
    first_applied,
    join_end_to_end,
    read_send_log,
    tick_start_ns,
)
from measurement.errors import LogError

PERIOD_NS = 2_000_000


def _send(rows: list[tuple[int, int, int]]) -> SendRecords:
    data = np.asarray(rows, dtype=np.int64).reshape(-1, 3)
    return SendRecords(seq=data[:, 0], frame_ns=data[:, 1], sent_ns=data[:, 2])


def test_first_applied_is_where_the_column_changes() -> None:
    ticks = np.arange(8) * PERIOD_NS + 1000
    seq = np.array([0, 0, 1, 1, 3, 3, 3, 4])
    applied_seq, applied_ns = first_applied(seq, ticks)
    assert applied_seq.tolist() == [1, 3, 4]
    assert applied_ns.tolist() == [ticks[2], ticks[4], ticks[7]]


def test_a_seq_applied_at_the_very_first_tick_counts() -> None:
    applied_seq, applied_ns = first_applied(np.array([5, 5, 6]), np.array([10, 20, 30]))
    assert applied_seq.tolist() == [5, 6]
    assert applied_ns.tolist() == [10, 30]


def test_nothing_applied_gives_empty_arrays() -> None:
    applied_seq, _ = first_applied(np.zeros(4, dtype=np.int64), np.arange(4))
    assert applied_seq.size == 0


def test_join_measures_frame_to_applied_and_counts_the_superseded() -> None:
    # Seq 2 was superseded by 3 in the same tick; seq 5 was still in flight at the end.
    send = _send([(1, 100, 150), (2, 200, 260), (3, 300, 330), (4, 400, 420), (5, 500, 510)])
    joined = join_end_to_end(send, np.array([1, 3, 4]), np.array([1100, 2300, 3400]))
    assert joined.seq.tolist() == [1, 3, 4]
    assert joined.latency_ns.tolist() == [1000, 2000, 3000]
    assert joined.server_ns.tolist() == [50, 30, 20]
    assert joined.transport_ns.tolist() == [950, 1970, 2980]
    assert joined.never_applied == 2
    assert joined.unknown_applied == 0
    summary = joined.summary()
    assert summary["applied_packets"] == 3
    assert summary["frame_to_applied_us"]["max"] == pytest.approx(3.0)
    assert summary["frame_to_applied_us"]["p50"] == pytest.approx(2.0)


def test_an_applied_seq_missing_from_the_send_log_is_counted_not_joined() -> None:
    send = _send([(1, 100, 150)])
    joined = join_end_to_end(send, np.array([1, 9]), np.array([1000, 2000]))
    assert joined.seq.tolist() == [1]
    assert joined.unknown_applied == 1


def test_tick_start_is_t0_plus_release_plus_wake() -> None:
    starts = tick_start_ns(np.array([0.0, 0.002, 0.004]), np.array([3.5, 10.0, 0.25]), 10**12)
    assert starts.tolist() == [10**12 + 3500, 10**12 + 2_010_000, 10**12 + 4_000_250]


def test_the_t0_estimate_makes_the_fastest_frame_to_applied_zero() -> None:
    t0 = 5_000_000_000
    # True frame -> applied: 1 300, 700 000, 150 000 ns; seq 2's sent_ns is logged late (the
    # server was preempted after the write), after the client had applied it.
    send = _send(
        [
            (1, t0 - 1_000, t0 + 100),
            (2, t0 + 1_900_000, t0 + 3_000_000),
            (3, t0 + 4_050_000, t0 + 4_100_000),
        ]
    )
    rel = np.array([300, 2_600_000, 4_200_000])
    estimate = estimate_t0_ns(send, np.array([1, 2, 3]), rel)
    assert estimate == t0 - 1_300  # low by the fastest latency, never high
    joined = join_end_to_end(send, np.array([1, 2, 3]), rel + estimate)
    assert int(joined.latency_ns.min()) == 0
    assert joined.latency_ns.tolist() == [0, 698_700, 148_700]
    assert estimate_t0_ns(send, np.array([7]), np.array([1])) is None


def test_read_send_log(tmp_path: Path) -> None:
    path = tmp_path / "send.log"
    path.write_text("1 100 150\n2 200 260\n", encoding="ascii")
    send = read_send_log(path)
    assert send.seq.tolist() == [1, 2]
    assert send.sent_ns.tolist() == [150, 260]
    empty = tmp_path / "empty.log"
    empty.write_text("", encoding="ascii")
    assert len(read_send_log(empty)) == 0


@pytest.mark.parametrize(
    "text", ["1 100\n", "1 100 150\nx 1 2\n", "2 100 150\n1 200 260\n"], ids=str.strip
)
def test_a_malformed_send_log_names_the_file(tmp_path: Path, text: str) -> None:
    path = tmp_path / "bad.log"
    path.write_text(text, encoding="ascii")
    with pytest.raises(LogError):
        read_send_log(path)


def test_a_missing_send_log_is_a_log_error(tmp_path: Path) -> None:
    with pytest.raises(LogError, match=r"missing\.log"):
        read_send_log(tmp_path / "missing.log")
