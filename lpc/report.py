"""The client's outputs (SPEC section 7): the JSON report, the per-tick trajectory CSV and the
post-mortems. Written after the run, never from inside a tick. The CSV's columns and the readers
of both files are `run_files.trajectory` and `run_files.report`.

The report's keys are a contract (`REPORT_KEYS`, `PACKET_KEYS`, `LINK_KEYS`); extra keys are
added beside them: ``packets.ik_unreachable`` and ``packets.clamped`` (sub-counts, see below),
``exec_parts_us`` (per-part execution time), ``applying_ticks`` (the execution time and its parts
over the ticks that applied a new packet), ``post_mortem``, ``interpolator``, ``profile``,
``robot`` (the kit's name: the tools read a run's robot from it), ``tracking_error_rad``,
``notes``, ``link.connect_failures`` (connect attempts that failed), and a robot kit's own
counts and sections (`lpc.kit.RunExtras`; the Comau's ``packets.ik_brought_back``
and ``ik_brought_back``: poses brought back into the workspace, counted by distance).

Packet accounting as the loop keeps it: ``received = applied + superseded + stale + ignored +
rejected``. An ``i`` packet that has no target (a pose in a relative or additive modality) is
counted in ``rejected`` (the last target is kept) and also in ``ik_unreachable``; a target clamped
to the joint limits, or a pose brought back into the workspace, is ``applied`` and also counted in
``clamped``. A packet that arrives while the modality is LISTEN, or after a timeout fault when no
target is applied any more, is ``ignored``.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from lpc.errors import ConfigError, ReportError
from lpc.stats import PARTS, TickLog, percentiles_us
from run_files.trajectory import CSV_COLUMNS, CSV_HEADER, JOINTS

# SPEC section 7, in its order.
REPORT_KEYS = (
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
)
PERCENTILE_KEYS = ("p50", "p90", "p99", "p999", "max")
PACKET_KEYS = ("received", "applied", "superseded", "stale", "ignored", "rejected", "seq_gaps")
LINK_KEYS = ("connects", "disconnects", "watchdog_holds")
SCHEDULING_KEYS = ("policy", "priority", "mlockall", "cpu_affinity")
# The number of ticks before an event that a post-mortem keeps (issue: "the last 50 ticks").
POST_MORTEM_TICKS = 50
POST_MORTEM_KINDS = frozenset({"fault", "link_loss", "watchdog_hold"})

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True, slots=True, kw_only=True)
class Fault:
    """A fault the loop raised: ``kind`` ("timeout", ...), the tick it was raised at."""

    kind: str
    tick: int
    t_s: float
    detail: str

    def __post_init__(self) -> None:
        if not self.kind:
            raise ReportError("a fault needs a kind")
        if self.tick < 0:
            raise ReportError(f"a fault's tick cannot be negative, got {self.tick}")

    def as_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "tick": self.tick, "t_s": self.t_s, "detail": self.detail}


@dataclass(frozen=True, slots=True, kw_only=True)
class PostMortem:
    """The states of the last ticks up to and including the one an event happened at."""

    kind: str
    """"fault", "link_loss" or "watchdog_hold"."""
    tick: int
    t_s: float
    ticks: TickLog
    t0_ns: int

    def __post_init__(self) -> None:
        if self.kind not in POST_MORTEM_KINDS:
            raise ReportError(f"unknown post-mortem kind {self.kind!r}")
        if len(self.ticks) > POST_MORTEM_TICKS:
            raise ReportError(f"a post-mortem keeps at most {POST_MORTEM_TICKS} ticks")

    def as_dict(self) -> dict[str, Any]:
        tr = self.ticks
        return {
            "kind": self.kind,
            "tick": self.tick,
            "t_s": self.t_s,
            "columns": list(CSV_COLUMNS),
            "rows": [list(row) for row in _rows(tr, self.t0_ns)],
        }


@dataclass(frozen=True, slots=True, kw_only=True)
class RunSummary:
    """Everything a finished run produced, ready to be written."""

    period_s: float
    duration_s: float
    t0_ns: int
    trace: TickLog
    ticks_total: int
    """Ticks run (all of them are in `trace`)."""
    deadline_misses: int
    max_consecutive_misses: int
    skipped_releases: int
    packets: Mapping[str, int]
    link: Mapping[str, int]
    scheduling: Mapping[str, Any]
    modality: str
    faults: Sequence[Fault]
    post_mortems: Sequence[PostMortem]
    interpolator: str
    profile: str
    robot: str = ""
    """The robot kit's name (``comau``, ``nao``: `lpc.kit.RobotDescription.kit`)."""
    notes: Sequence[str] = field(default_factory=tuple)
    sections: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    """More report sections by name (``override``, ``state_stream``)."""

    def __post_init__(self) -> None:
        for key in PACKET_KEYS:
            if key not in self.packets:
                raise ReportError(f"packets misses {key!r}")
        for key in LINK_KEYS:
            if key not in self.link:
                raise ReportError(f"link misses {key!r}")


def build_report(summary: RunSummary) -> dict[str, Any]:
    """The JSON report: SPEC section 7's keys in its order, then the extra keys."""
    tr = summary.trace
    wake_ns = tr.start_ns - tr.release_ns
    exec_ns = tr.end_ns - tr.start_ns
    scheduling = dict(summary.scheduling)
    for key in SCHEDULING_KEYS:
        scheduling.setdefault(key, None)
    packets = {key: int(summary.packets[key]) for key in PACKET_KEYS}
    packets.update({k: int(v) for k, v in summary.packets.items() if k not in PACKET_KEYS})
    link = {key: int(summary.link[key]) for key in LINK_KEYS}
    link.update({k: int(v) for k, v in summary.link.items() if k not in LINK_KEYS})
    tracking = np.abs(tr.meas - tr.cmd).max(axis=0) if len(tr) else np.zeros(JOINTS)
    report: dict[str, Any] = {
        "period_s": summary.period_s,
        "duration_s": round(summary.duration_s, 6),
        "ticks": summary.ticks_total,
        "deadline_misses": summary.deadline_misses,
        "max_consecutive_misses": summary.max_consecutive_misses,
        "skipped_releases": summary.skipped_releases,
        "wake_latency_us": percentiles_us(wake_ns),
        "exec_time_us": percentiles_us(exec_ns),
        "packets": packets,
        "link": link,
        "scheduling": scheduling,
        "modality": summary.modality,
        "faults": [f.as_dict() for f in summary.faults],
        "exec_parts_us": {name: percentiles_us(tr.part_ns[:, i]) for i, name in enumerate(PARTS)},
        "applying_ticks": _applying_ticks(tr, exec_ns),
        "interpolator": summary.interpolator,
        "profile": summary.profile,
        "robot": summary.robot,
        "tracking_error_rad": {"max_abs_cmd_minus_meas": [float(x) for x in tracking]},
        "post_mortem": [pm.as_dict() for pm in summary.post_mortems],
        "recorded_ticks": len(tr),
        # CLOCK_MONOTONIC of release 0: the CSV's t_s is release - t0, so t0_ns + t_s puts a tick
        # on the clock the server's send log uses (end-to-end latency, joined by seq).
        "t0_ns": int(summary.t0_ns),
        "notes": list(summary.notes),
    }
    for name, section in summary.sections.items():
        report[name] = dict(section)
    return report


def _applying_ticks(tr: TickLog, exec_ns: npt.NDArray[np.int64]) -> dict[str, Any]:
    """The ticks that applied a new packet (one in 16 at 2 ms against a 30 Hz server): they
    decode, run the target stage and hand the interpolator a new target, and they set the
    execution time's upper percentiles. Their count, execution time and parts."""
    applying = tr.applying_mask
    return {
        "ticks": int(np.count_nonzero(applying)),
        "exec_time_us": percentiles_us(exec_ns[applying]),
        "parts_us": {name: percentiles_us(tr.part_ns[applying, i]) for i, name in enumerate(PARTS)},
    }


def check_writable(path: Path, what: str) -> None:
    """Raise ConfigError now, before a run starts, if `path` could not be written at its end."""
    parent = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise ConfigError(f"{what} {path} is a directory")
    if not parent.is_dir():
        raise ConfigError(f"{what} {path}: directory {parent} does not exist")
    if path.exists():
        if not os.access(path, os.W_OK):
            raise ConfigError(f"{what} {path} is not writable")
    elif not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(f"{what} {path}: directory {parent} is not writable")


def write_report(path: Path, report: Mapping[str, Any]) -> None:
    """Write the JSON report (atomically: a reader never sees half a file)."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(_finite(report), indent=2) + "\n", encoding="utf-8")
    tmp.replace(path)


def write_trajectory(
    path: Path, summary: RunSummary, *, extra_columns: Mapping[str, FloatArray] | None = None
) -> None:
    """Write the per-tick CSV: header `CSV_HEADER`, one row per recorded tick, radians; then the
    `extra_columns` a robot's client adds (one value per recorded tick each), in their order."""
    tr = summary.trace
    t_s = (tr.release_ns - summary.t0_ns).astype(np.float64) / 1e9
    wake_us = (tr.start_ns - tr.release_ns).astype(np.float64) / 1000.0
    exec_us = (tr.end_ns - tr.start_ns).astype(np.float64) / 1000.0
    extra = dict(extra_columns or {})
    for name, column in extra.items():
        if column.shape != (len(tr),):
            raise ReportError(f"column {name} has shape {column.shape}, not ({len(tr)},)")
    table = np.column_stack(
        [t_s, tr.seq.astype(np.float64), tr.target, tr.cmd, tr.meas, wake_us, exec_us,
         tr.override_pct, *extra.values()]
    )  # fmt: skip
    formats = ["%.6f", "%d"] + ["%.9f"] * (3 * JOINTS) + ["%.3f"] * 3 + ["%.9g"] * len(extra)
    header = ",".join((CSV_HEADER, *extra)) if extra else CSV_HEADER
    with path.open("w", encoding="ascii", newline="") as out:
        np.savetxt(out, table, delimiter=",", fmt=formats, header=header, comments="")


def _rows(tr: TickLog, t0_ns: int) -> list[tuple[float | int, ...]]:
    rows: list[tuple[float | int, ...]] = []
    for k in range(len(tr)):
        rows.append(
            (
                round((int(tr.release_ns[k]) - t0_ns) / 1e9, 6),
                int(tr.seq[k]),
                *(float(x) for x in tr.target[k]),
                *(float(x) for x in tr.cmd[k]),
                *(float(x) for x in tr.meas[k]),
                round((int(tr.start_ns[k]) - int(tr.release_ns[k])) / 1000.0, 3),
                round((int(tr.end_ns[k]) - int(tr.start_ns[k])) / 1000.0, 3),
                round(float(tr.override_pct[k]), 3),
            )
        )
    return rows


def _finite(value: Any) -> Any:
    """JSON has no NaN or infinity: map them to None so the file stays standard JSON."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Mapping):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value
