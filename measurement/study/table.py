"""The printed table of `c5g-compare-interpolators`: one markdown row per source and combination
(the operator-to-robot lag and error, the command's roughness and limits, the arm error of the
values sent and of the command, joints 4 and 5)."""

from __future__ import annotations

from collections.abc import Sequence

from measurement.study.rows import InterpolatorResult

__all__ = ["markdown_table"]


def _fmt(value: float | None, spec: str) -> str:
    return "n/a" if value is None else format(value, spec)


def markdown_table(results: Sequence[InterpolatorResult]) -> str:
    """The rows as a markdown table (errors in degrees, against the operator)."""
    header = (
        "| source | filter | interpolator | feed-forward | operator lag (ms) | RMS err (deg) "
        "| RMS at lag (deg) | RMS jerk (deg/s³) | peak v/vmax | peak a/amax | peak j/jmax "
        "| violations (p/v/a/j) | lag behind target (ms) | stops "
        "| wrist jumps/min | sent reach/hand err p95 (deg) | robot reach/hand RMS (deg) "
        "| robot reach/hand delay (ms) | lag j4/j5 (ms) | RMS j4/j5 (deg) |"
    )
    separator = "|" + "---|" * (header.count("|") - 1)
    lines = [header, separator]
    for r in results:
        v = r.violations
        lag = r.operator.lag_ms
        target_lag = None if r.lag_s is None else r.lag_s * 1e3
        lines.append(
            f"| {r.source} | {r.filter} | {r.interpolator} | {r.feedforward} "
            f"| {_fmt(lag, '.0f')} | {r.operator.rms_err_deg:.2f} "
            f"| {r.operator.rms_err_at_lag_deg:.2f} | {r.rms_jerk_deg_s3:.0f} "
            f"| {r.peak_velocity_ratio:.2f} | {r.peak_acceleration_ratio:.2f} "
            f"| {_fmt(r.peak_jerk_ratio, '.2f')} "
            f"| {v['position']}/{v['velocity']}/{v['acceleration']}/{v['jerk']} "
            f"| {_fmt(target_lag, '.0f')} | {r.stops} | {_wrist_cells(r)} |"
        )
    return "\n".join(lines)


def _wrist_cells(r: InterpolatorResult) -> str:
    sent, cmd = r.arm_sent, r.arm_cmd
    lag4, lag5 = r.wrist_lag_ms
    rms4, rms5 = r.wrist_rms_deg
    jumps, error = "n/a", "n/a"
    if sent is not None:
        jumps = f"{sent.jumps_per_min:.1f}"
        reach = None if sent.reach is None else sent.reach.p95_deg
        hand = None if sent.hand is None else sent.hand.p95_deg
        error = f"{_fmt(reach, '.2f')}/{_fmt(hand, '.2f')}"
    robot, delay = "n/a", "n/a"
    if cmd is not None:
        reach = None if cmd.reach is None else cmd.reach.rms_deg
        hand = None if cmd.hand is None else cmd.hand.rms_deg
        robot = f"{_fmt(reach, '.1f')}/{_fmt(hand, '.1f')}"
        delay = f"{cmd.reach_delay_ms:.0f}/{cmd.hand_delay_ms:.0f}"
    return (
        f"{jumps} | {error} | {robot} | {delay} | {_fmt(lag4, '.0f')}/{_fmt(lag5, '.0f')} "
        f"| {rms4:.1f}/{rms5:.1f}"
    )
