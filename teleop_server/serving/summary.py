"""What a finished server run did (`ServerSummary`) and the lines it logs at shutdown: the
summary at INFO, and a warning with the reason when the run produced no packet at all."""

from __future__ import annotations

import logging
from dataclasses import dataclass

from teleop_server.serving.fanout import ClientStats

logger = logging.getLogger("teleop_server.serving.server")


@dataclass(frozen=True, slots=True, kw_only=True)
class ServerSummary:
    """What a run did, for the shutdown line and for tests."""

    packets: int
    frames_without_values: int
    clients_served: int
    connections_refused: int
    clients: tuple[ClientStats, ...]
    paced_frames: int
    mean_late_us: float
    max_late_us: float


def log_summary(
    summary: ServerSummary, *, source: str, wait_clients: int, needs: str, waiting: int | None
) -> None:
    """The shutdown line; `waiting`: the clients connected if the source never started
    (still waiting for ``--wait-clients`` `wait_clients`), else None; `needs`: what a frame must
    hold to give values (`FramePipeline.describe_needs`), for the reason of a run without
    packets."""
    clients = "; ".join(
        f"{c.peer} sent {c.sent} dropped {c.dropped} unsent {c.unsent}" for c in summary.clients
    )
    pacing = (
        f", pacing late mean {summary.mean_late_us:.0f} us max {summary.max_late_us:.0f} us"
        if summary.paced_frames
        else ""
    )
    logger.info(
        "shutdown: %d packets produced (%d frames without values), %d clients served, "
        "%d connections refused%s; clients: %s",
        summary.packets,
        summary.frames_without_values,
        summary.clients_served,
        summary.connections_refused,
        pacing,
        clients or "none",
    )
    if summary.packets == 0:
        logger.warning(
            "0 packets produced: %s",
            _why_no_packets(summary, source, wait_clients, needs, waiting),
        )


def _why_no_packets(
    summary: ServerSummary, source: str, wait_clients: int, needs: str, waiting: int | None
) -> str:
    if waiting is not None:
        return f"stopped while waiting for --wait-clients {wait_clients} ({waiting} connected)"
    if summary.frames_without_values:
        return (
            f"none of the source's {summary.frames_without_values} frames had {needs} "
            "(an invalid frame yields no packet)"
        )
    return f"the source {source} gave no frames"
