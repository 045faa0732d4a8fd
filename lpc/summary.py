"""What a finished run of the control loop produced (`summarize`), after the run and never in
a tick: the record, the deadline accounting, the packet and link counters, the faults and a
post-mortem of the ticks up to each event (a link loss, a watchdog hold, a fault).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from lpc.loop import ControlLoop
from lpc.report import PACKET_KEYS, POST_MORTEM_TICKS, PostMortem, RunSummary
from lpc.stats import TickLog

__all__ = ["MAX_POST_MORTEMS", "summarize"]

# Post-mortems stored in full per run; later events are counted in a note only (each copies
# POST_MORTEM_TICKS rows, and a flapping link must not grow the report without bound).
MAX_POST_MORTEMS = 16
# Sub-counts of the link's that the report gives beside SPEC's packet keys, when the link has them.
_LINK_DETAIL_KEYS = (
    "rejected_non_finite",
    "rejected_bad_mode",
    "partial_bytes_dropped",
    "overflow_bytes_dropped",
)


def summarize(
    loop: ControlLoop,
    *,
    scheduling: Mapping[str, object] | None = None,
    interpolator: str = "",
    profile: str = "",
    robot: str = "",
    notes: Sequence[str] = (),
    more_packets: Mapping[str, int] | None = None,
    more_sections: Mapping[str, Mapping[str, Any]] | None = None,
) -> RunSummary:
    """The `RunSummary` of `loop` (call after its `run`); `more_packets` and `more_sections`:
    a robot kit's counts and report sections (`lpc.kit.RunExtras`), after the runtime's."""
    log = loop.recorder.log()
    deadlines = loop.deadlines
    t0_ns = deadlines.t0_ns
    n = len(log)
    duration_ns = int(log.end_ns[-1]) - t0_ns if n else 0
    post_mortems = [
        PostMortem(
            kind=kind,
            tick=tick,
            t_s=(release_ns - t0_ns) / 1e9,
            ticks=_rows_up_to(log, tick),
            t0_ns=t0_ns,
        )
        for kind, tick, release_ns in loop.events[:MAX_POST_MORTEMS]
    ]
    all_notes = list(notes)
    if len(loop.events) > MAX_POST_MORTEMS:
        all_notes.append(
            f"{len(loop.events) - MAX_POST_MORTEMS} later post-mortem events not stored"
        )
    counters = loop.link.counters.as_dict()
    packets = {key: counters[key] for key in PACKET_KEYS}
    packets["ik_unreachable"] = loop.stage.ik_unreachable
    packets["clamped"] = loop.stage.clamped
    packets.update({key: counters[key] for key in _LINK_DETAIL_KEYS if key in counters})
    packets.update(more_packets or {})
    return RunSummary(
        period_s=deadlines.period_ns / 1e9,
        duration_s=max(0, duration_ns) / 1e9,
        t0_ns=t0_ns,
        trace=log,
        ticks_total=loop.ticks,
        deadline_misses=deadlines.deadline_misses,
        max_consecutive_misses=deadlines.max_consecutive_misses,
        skipped_releases=deadlines.skipped_releases,
        packets=packets,
        link={
            "connects": counters["connects"],
            "disconnects": counters["disconnects"],
            "watchdog_holds": loop.watchdog_holds,
            # Connect attempts that failed (refused, timed out, TLS): with connects 0, why the
            # run never had a link.
            "connect_failures": counters.get("connect_failures", 0),
        },
        scheduling=dict(scheduling or {}),
        modality=loop.stage.modality_name,
        faults=tuple(loop.faults),
        post_mortems=tuple(post_mortems),
        interpolator=interpolator,
        profile=profile,
        robot=robot,
        notes=tuple(all_notes),
        sections={**_sections(loop, t0_ns + duration_ns), **(more_sections or {})},
    )


def _sections(loop: ControlLoop, end_ns: int) -> dict[str, Mapping[str, Any]]:
    """The report's ``override`` section, and ``state_stream`` when it was on."""
    sections: dict[str, Mapping[str, Any]] = {"override": loop.override.summary(end_ns).as_dict()}
    if loop.state is not None:
        sections["state_stream"] = loop.state.summary().as_dict()
    return sections


def _rows_up_to(log: TickLog, tick: int) -> TickLog:
    """The POST_MORTEM_TICKS rows of `log` up to and including `tick`."""
    rows = slice(max(0, tick + 1 - POST_MORTEM_TICKS), tick + 1)
    return TickLog(
        period_ns=log.period_ns,
        release_ns=log.release_ns[rows],
        start_ns=log.start_ns[rows],
        end_ns=log.end_ns[rows],
        part_ns=log.part_ns[rows],
        seq=log.seq[rows],
        target=log.target[rows],
        cmd=log.cmd[rows],
        meas=log.meas[rows],
        override_pct=log.override_pct[rows],
    )
