"""End-to-end latency: a skeleton frame entering the server → its target applied in a client tick.

Two logs, joined by ``seq`` (both processes read CLOCK_MONOTONIC of one machine, so their
nanoseconds compare directly):

- the server's send log (``teleop-server --send-log FILE``): one line ``seq frame_ns sent_ns``
  per packet, where ``frame_ns`` is when the frame entered the pipeline and ``sent_ns`` when its
  bytes had been handed to every client's transport;
- the client's per-tick record: the start time of each tick (monotonic ns) and the ``seq`` of
  the newest applied packet at that tick (0 before any). A packet is applied at the first tick
  whose applied ``seq`` is its own; a packet that never appears there was superseded (a newer
  one arrived in the same tick), rejected, or still in flight when the client stopped.

Everything here is a pure function on arrays; reading the files is kept to `read_send_log` and
`tick_start_ns` (from the trajectory CSV columns).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from lpc.stats import percentiles_us
from measurement.errors import LogError
from run_files import send_log
from run_files.errors import RunFileError
from run_files.send_log import SendRecords

__all__ = [
    "EndToEnd",
    "SendRecords",
    "estimate_t0_ns",
    "first_applied",
    "join_end_to_end",
    "read_send_log",
    "tick_start_ns",
]

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]
NS_PER_S = 1_000_000_000
NS_PER_US = 1_000


@dataclass(frozen=True, slots=True, kw_only=True)
class EndToEnd:
    """The joined packets: every sent packet that some tick applied, and the counts."""

    seq: IntArray
    frame_ns: IntArray
    sent_ns: IntArray
    applied_ns: IntArray
    """Start of the first tick whose applied seq is this packet's."""
    sent_packets: int
    never_applied: int
    """Sent but applied by no tick: superseded, rejected, or in flight at the end."""
    unknown_applied: int
    """Applied seqs that are not in the send log (should be 0)."""

    @property
    def latency_ns(self) -> IntArray:
        """Frame entered the server → target applied (the end-to-end latency)."""
        return self.applied_ns - self.frame_ns

    @property
    def server_ns(self) -> IntArray:
        """Frame entered the server → bytes handed to the transport."""
        return self.sent_ns - self.frame_ns

    @property
    def transport_ns(self) -> IntArray:
        """Bytes handed to the transport → applied in a tick (the wire plus waiting for a tick)."""
        return self.applied_ns - self.sent_ns

    def summary(self) -> dict[str, Any]:
        """Counts and percentiles (µs) of the three intervals, for the JSON summary."""
        return {
            "sent_packets": self.sent_packets,
            "applied_packets": int(self.seq.shape[0]),
            "never_applied": self.never_applied,
            "unknown_applied": self.unknown_applied,
            "frame_to_applied_us": percentiles_us(self.latency_ns),
            "frame_to_sent_us": percentiles_us(self.server_ns),
            "sent_to_applied_us": percentiles_us(self.transport_ns),
        }


def read_send_log(path: str | Path) -> SendRecords:
    """The send log (`run_files.send_log`); LogError naming the file if missing or malformed."""
    try:
        return send_log.read_send_log(path)
    except RunFileError as exc:
        raise LogError(str(exc)) from exc


def tick_start_ns(t_s: FloatArray, wake_us: FloatArray, t0_ns: int) -> IntArray:
    """Tick start times (monotonic ns) from the trajectory CSV: release ``t0 + t_s``, plus the
    wake-up latency. The CSV's 1 µs (t_s) and 1 ns (wake_us) resolutions bound the error."""
    release = np.rint(np.asarray(t_s, dtype=np.float64) * NS_PER_S).astype(np.int64)
    wake = np.rint(np.asarray(wake_us, dtype=np.float64) * NS_PER_US).astype(np.int64)
    return int(t0_ns) + release + wake


def first_applied(tick_seq: npt.ArrayLike, tick_ns: npt.ArrayLike) -> tuple[IntArray, IntArray]:
    """Each applied seq and the time of the first tick that shows it (0 = nothing applied yet).

    `tick_seq` is the newest applied seq per tick, in tick order; a seq is applied at the tick
    where the column changes to it.
    """
    seq = np.asarray(tick_seq, dtype=np.int64).ravel()
    ticks = np.asarray(tick_ns, dtype=np.int64).ravel()
    if seq.shape != ticks.shape:
        raise LogError("tick seq and tick times must have one length")
    if seq.size == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    changed = np.empty(seq.shape, dtype=np.bool_)
    changed[0] = seq[0] != 0
    changed[1:] = seq[1:] != seq[:-1]
    changed &= seq != 0
    return seq[changed], ticks[changed]


def join_end_to_end(send: SendRecords, applied_seq: IntArray, applied_ns: IntArray) -> EndToEnd:
    """Join the send log with the applied seqs (from `first_applied`)."""
    applied_seq = np.asarray(applied_seq, dtype=np.int64)
    applied_ns = np.asarray(applied_ns, dtype=np.int64)
    # A seq can show up twice only if the column went back to it, which the loop never does
    # (stale seqs are dropped); keep the first occurrence anyway.
    unique_seq, first_index = np.unique(applied_seq, return_index=True)
    unique_ns = applied_ns[first_index]
    in_log = np.isin(unique_seq, send.seq)
    matched_seq = unique_seq[in_log]
    rows = np.searchsorted(send.seq, matched_seq)
    return EndToEnd(
        seq=matched_seq,
        frame_ns=send.frame_ns[rows],
        sent_ns=send.sent_ns[rows],
        applied_ns=unique_ns[in_log],
        sent_packets=len(send),
        never_applied=len(send) - int(matched_seq.shape[0]),
        unknown_applied=int(np.count_nonzero(~in_log)),
    )


def estimate_t0_ns(
    send: SendRecords, applied_seq: IntArray, applied_rel_ns: IntArray
) -> int | None:
    """An estimate of the client's t0 when its report does not give it.

    `applied_rel_ns` are the application times relative to t0. A frame cannot be applied before
    it entered the server, so t0 > frame_ns - rel for every applied packet; the estimate is the
    smallest such t0, i.e. it makes the fastest packet's frame → applied latency zero. It is
    never too late (the bound holds for every packet, whatever the scheduling), so the latencies
    computed with it are low by exactly that fastest latency, never high. (``sent_ns`` would be
    a tighter bound in theory, but it is taken after the write: a server preempted in between
    logs it after the client applied the packet.) None when no applied packet is in the log.
    """
    seq = np.asarray(applied_seq, dtype=np.int64)
    rel = np.asarray(applied_rel_ns, dtype=np.int64)
    in_log = np.isin(seq, send.seq)
    if not np.any(in_log):
        return None
    rows = np.searchsorted(send.seq, seq[in_log])
    return int(np.max(send.frame_ns[rows] - rel[in_log]))
