"""The numbers of one demo run: read the client's report, its trajectory CSV and the server's send
log, join them, and lay the result out as ``summary.json`` and a printed table."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from c5g_client.limits import JointLimits
from lpc.report import PACKET_KEYS
from measurement.analysis.arm_error import arm_figures
from measurement.analysis.arm_follow import robot_following
from measurement.analysis.latency import (
    estimate_t0_ns,
    first_applied,
    join_end_to_end,
    read_send_log,
    tick_start_ns,
)
from measurement.analysis.tracking import LAG_START_S, MAX_LAG_S, operator_lag, tracking_error
from measurement.demo.config import DemoConfig
from measurement.demo.operator_reference import OperatorRows, newest_rows, operator_at_ticks
from measurement.errors import LogError

FloatArray = npt.NDArray[np.float64]
# The report keys copied into the summary as they are.
CLIENT_KEYS = (
    "period_s", "duration_s", "ticks", "deadline_misses", "max_consecutive_misses",
    "skipped_releases", "wake_latency_us", "exec_time_us", "exec_parts_us", "packets", "link",
    "scheduling", "modality", "faults", "interpolator", "ik_brought_back",
)  # fmt: skip
ACCOUNTED = ("applied", "superseded", "stale", "ignored", "rejected")


def _read_run_files(
    report_path: Path, trajectory_path: Path
) -> tuple[dict[str, Any], dict[str, Any]]:
    """The client's report and its trajectory arrays (`run_files` reads both, as the renderer
    and the exporter do); LogError (one line) when either cannot be read."""
    from run_files.errors import RunFileError
    from run_files.report import read_report
    from run_files.trajectory import read_trajectory_arrays

    try:
        return read_report(report_path), read_trajectory_arrays(trajectory_path)
    except RunFileError as exc:
        raise LogError(str(exc)) from exc


def analyse(
    report_path: Path,
    trajectory_path: Path,
    send_log_path: Path,
    *,
    operator: FloatArray | None = None,
    limits: JointLimits | None = None,
    arm: OperatorRows | None = None,
    mirror: bool = False,
    ik_targets: FloatArray | None = None,
    geometry: Any = None,
    band_deg: float = 10.0,
) -> dict[str, Any]:
    """Everything the summary needs: the report, the trajectory arrays, the end-to-end join, and
    with `operator` (the operator's joints by ``seq``, `operator_reference.operator_joints`) and
    `limits` the operator-to-robot lag of the measured joints; with `arm` (the operator's reach
    and hand by ``seq``) the arm error of the targets and the robot (`arm_figures_of_run`); in ik
    mode with `ik_targets` (the
    operator's unfiltered x, y, z by ``seq``) and the robot's `geometry` the flange's
    (`measurement.demo.ik_run`)."""
    report, traj = _read_run_files(report_path, trajectory_path)
    send = read_send_log(send_log_path)
    # Tick start times relative to the client's t0 (the release of tick 0).
    rel_ns = tick_start_ns(traj["t_s"], traj["wake_us"], 0)
    seqs, applied_rel = first_applied(traj["seq"], rel_ns)
    t0 = report.get("t0_ns")
    if isinstance(t0, int):
        t0_source = "report"
    else:
        t0 = estimate_t0_ns(send, seqs, applied_rel)
        t0_source = "estimated" if t0 is not None else "none"
        t0 = t0 or 0
    joined = join_end_to_end(send, seqs, applied_rel + t0)
    last_tick_ns = int(rel_ns[-1]) + t0 if rel_ns.size else t0
    sent_in_run = int(np.count_nonzero(send.sent_ns <= last_tick_ns)) if t0_source != "none" else 0
    # Tracking from the first applied target on (before it, target = command = the start pose).
    changed = np.flatnonzero(traj["seq"] != 0)
    first = int(changed[0]) if changed.size else traj["seq"].shape[0]
    lag = None
    period_s = float(report.get("period_s") or 0.002)
    caught_up = min(first + round(LAG_START_S / period_s), traj["seq"].shape[0] // 2)
    if operator is not None and limits is not None and t0_source != "none" and len(send):
        reference = operator_at_ticks(send, operator, rel_ns + t0, limits)
        ticks = traj["meas"].shape[0] - caught_up
        lag = operator_lag(
            traj["meas"][caught_up:], reference[caught_up:], period_s,
            min(round(MAX_LAG_S / period_s), ticks // 2),
        )  # fmt: skip
    joined_ok = t0_source != "none" and len(send) > 0
    arm_error = None
    if arm is not None and joined_ok:
        arm_error = arm_figures_of_run(
            traj, send, arm, rel_ns + t0, caught_up, band_deg=band_deg, mirror=mirror,
            period_s=period_s,
        )  # fmt: skip
    flange = None
    if ik_targets is not None and geometry is not None and joined_ok:
        from measurement.demo.ik_run import flange_following

        flange = flange_following(
            t_s=traj["t_s"], seq=traj["seq"], target_rad=traj["target"], meas_rad=traj["meas"],
            tick_ns=rel_ns + t0, send=send, targets_mm=ik_targets, geometry=geometry,
            period_s=period_s, from_tick=caught_up, max_lag_ticks=round(MAX_LAG_S / period_s),
        ).as_dict()  # fmt: skip
    return {
        "operator_lag": lag,
        "operator_lag_from_tick": caught_up,
        "arm_error": arm_error,
        "flange": flange,
        "report": report,
        "trajectory": traj,
        "end_to_end": joined,
        "t0_source": t0_source,
        "t0_ns": t0,
        "sent_in_run": sent_in_run,
        "cmd_vs_target": tracking_error(traj["cmd"][first:], traj["target"][first:]),
        "meas_vs_cmd": tracking_error(traj["meas"][first:], traj["cmd"][first:]),
        "tracked_ticks": int(traj["seq"].shape[0] - first),
    }


def arm_figures_of_run(
    traj: Mapping[str, Any],
    send: Any,
    arm: OperatorRows,
    tick_ns: npt.NDArray[np.int64],
    from_tick: int,
    *,
    band_deg: float,
    mirror: bool,
    period_s: float,
) -> dict[str, Any]:
    """The arm error of a joints-mode run: of the targets applied (one row per applied packet,
    against its frame's reach and hand: the mapping and the filter), with their wrist jumps; and
    of the measured robot at each tick from `from_tick` against the reach and hand of the newest
    frame by then, at the delay that best aligns them (`measurement.analysis.arm_follow`)."""
    seq = traj["seq"]
    changed = np.flatnonzero(np.diff(seq) != 0) + 1
    changed = changed[seq[changed] > 0]
    count = arm.reach.shape[0]
    if changed.size == 0 or np.any(seq[changed] > count):
        return {"targets": None, "robot": None}
    t = traj["t_s"][changed]
    period = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    rows = seq[changed] - 1
    targets = arm_figures(
        traj["target"][changed], arm.reach[rows], arm.hand[rows],
        duration_s=float(t[-1] - t[0]) + period, band_deg=band_deg, mirror=mirror,
    )  # fmt: skip
    newest = np.minimum(newest_rows(send, tick_ns), count - 1)[from_tick:]
    robot = None
    if newest.size > 2:
        robot = robot_following(
            traj["meas"][from_tick:], arm.reach[newest], arm.hand[newest],
            period_s=period_s, max_delay_s=MAX_LAG_S, mirror=mirror,
        ).as_dict()  # fmt: skip
    return {"targets": targets.as_dict(), "robot": robot}


def summary_json(
    args: DemoConfig,
    analysis: Mapping[str, Any],
    exit_codes: Mapping[str, int],
    *,
    files: Sequence[str],
    steal_pct: Mapping[str, float] | None = None,
) -> dict[str, Any]:
    """The content of ``summary.json``."""
    report = analysis["report"]
    packets = report.get("packets", {})
    accounted = sum(int(packets.get(k, 0)) for k in ACCOUNTED)
    e2e = analysis["end_to_end"].summary()
    e2e["t0"] = analysis["t0_source"]
    return {
        "source": args.source,
        "mode": args.mode,
        "mirror": args.mirror,
        "requested_duration_s": args.duration_s,
        "exit_codes": dict(exit_codes),
        "client": {key: report.get(key) for key in CLIENT_KEYS},
        "packet_accounting": {
            "server_sent_during_run": analysis["sent_in_run"],
            "server_sent_total": analysis["end_to_end"].sent_packets,
            "client_received": int(packets.get("received", 0)),
            "received_equals_sum": int(packets.get("received", 0)) == accounted,
        },
        "end_to_end": e2e,
        "operator_lag": None
        if analysis.get("operator_lag") is None
        else {
            **analysis["operator_lag"].as_dict(),
            "from_s": analysis["operator_lag_from_tick"] * float(report.get("period_s") or 0),
        },
        "arm_error": analysis.get("arm_error"),
        "flange": analysis.get("flange"),
        "tracking_error_deg": {
            "ticks": analysis["tracked_ticks"],
            "cmd_vs_target": analysis["cmd_vs_target"].as_dict(),
            "meas_vs_cmd": analysis["meas_vs_cmd"].as_dict(),
        },
        "machine": {"cpu_steal_pct_during_run": dict(steal_pct or {})},
        "files": list(files),
    }


def _pct(values: Mapping[str, float] | None, keys: Sequence[str] = ("p50", "p99", "max")) -> str:
    if not values:
        return "n/a"
    return "  ".join(f"{k} {float(values.get(k, 0.0)):9.1f}" for k in keys)


def _joints(values: Sequence[float], fmt: str = "{:7.3f}") -> str:
    return " ".join(fmt.format(v) for v in values)


def format_table(summary: Mapping[str, Any]) -> str:
    """The summary as a plain-text table (µs unless said otherwise)."""
    c = summary["client"]
    p = c.get("packets") or {}
    acc = summary["packet_accounting"]
    e2e = summary["end_to_end"]
    te = summary["tracking_error_deg"]
    sched = c.get("scheduling") or {}
    steal = (summary.get("machine") or {}).get("cpu_steal_pct_during_run") or {}
    keys4 = ("p50", "p99", "p999", "max")
    lines = [
        f"teleop-demo: {summary['source']} ({summary['mode']}, "
        f"{'mirror' if summary.get('mirror') else 'same heading'}), "
        f"{c.get('interpolator')} interpolator, period {float(c.get('period_s') or 0) * 1e3:g} ms",
        f"  exit codes           server {summary['exit_codes'].get('teleop-server')}, "
        "client "
        + ", ".join(f"{v}" for k, v in summary["exit_codes"].items() if k != "teleop-server"),
        f"  scheduling           {sched.get('policy')} prio {sched.get('priority')}, "
        f"mlockall {sched.get('mlockall')}, cpu {sched.get('cpu_affinity')}",
        "  cpu steal (hypervisor) "
        + (", ".join(f"{k} {v:g} %" for k, v in steal.items()) if steal else "n/a")
        + " of the run",
        f"  ticks                {c.get('ticks')} in {c.get('duration_s')} s, "
        f"skipped releases {c.get('skipped_releases')}",
        f"  deadline misses      {c.get('deadline_misses')} "
        f"(max consecutive {c.get('max_consecutive_misses')})",
        f"  wake-up latency us   {_pct(c.get('wake_latency_us'), keys4)}",
        f"  execution us         {_pct(c.get('exec_time_us'), keys4)}",
    ]
    for part, values in (c.get("exec_parts_us") or {}).items():
        lines.append(f"    {part:<18} {_pct(values, keys4)}")
    lines += [
        f"  packets              server sent {acc['server_sent_during_run']} during the run, "
        f"client received {p.get('received')}",
        "    "
        + ", ".join(f"{k} {p.get(k)}" for k in PACKET_KEYS if k != "received")
        + f"; received = sum: {'yes' if acc['received_equals_sum'] else 'NO'}",
        f"    of which ik_unreachable {p.get('ik_unreachable', 'n/a')} (in rejected), "
        f"clamped {p.get('clamped', 'n/a')} (in applied"
        + (
            f"; {p['ik_brought_back']} ik poses brought back into the workspace, "
            f"by up to {float((c.get('ik_brought_back') or {}).get('max_mm', 0.0)):.0f} mm)"
            if p.get("ik_brought_back")
            else ")"
        ),
        f"  end-to-end us        {_pct(e2e['frame_to_applied_us'])}  "
        f"({e2e['applied_packets']} packets"
        + (", t0 estimated: low by the fastest one" if e2e["t0"] != "report" else "")
        + ")",
        f"    frame -> sent      {_pct(e2e['frame_to_sent_us'])}",
        f"    sent -> applied    {_pct(e2e['sent_to_applied_us'])}",
        f"  tracking deg (joints 1-6, {te['ticks']} ticks from the first applied target, "
        "its approach from the start pose included)",
        f"    cmd-target RMS     {_joints(te['cmd_vs_target']['rms_deg'])}",
        f"    cmd-target max     {_joints(te['cmd_vs_target']['max_deg'])}",
        f"    meas-cmd RMS       {_joints(te['meas_vs_cmd']['rms_deg'], '{:7.1e}')}",
        f"    meas-cmd max       {_joints(te['meas_vs_cmd']['max_deg'], '{:7.1e}')}",
        "    (cmd-target: the interpolator against the target in force, which it trails, or with",
        "    feed-forward leads along the target's velocity; meas-cmd: pybullet against the",
        "    command. Neither is the robot against the operator: that is the lag above.)",
    ]
    lag = summary.get("operator_lag")
    position = next(i for i, line in enumerate(lines) if line.startswith("  tracking deg"))
    if summary["mode"] == "ik":
        from measurement.demo.ik_run import format_flange

        lines[position:position] = format_flange(summary.get("flange"))
    else:
        lines[position:position] = _operator_lines(lag) + _arm_lines(summary.get("arm_error"))
    faults = c.get("faults") or []
    if faults:
        lines.append(f"  faults               {faults}")
    return "\n".join(lines)


def _ms(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.0f}"


def _arm_lines(arm: Mapping[str, Any] | None) -> list[str]:
    """The arm error block of the table (joints mode)."""
    if not arm or arm.get("targets") is None:
        return []
    t = arm["targets"]
    robot = arm.get("robot") or {}

    def figures(errors: Mapping[str, Any] | None) -> str:
        if not errors:
            return "n/a"
        return "  ".join(f"{k} {float(errors[k]):6.2f}" for k in ("p50", "p95", "max", "rms"))

    return [
        "  arm error deg        the robot's forearm against the operator's reach, its flange "
        "against the hand" + (" (mirrored)" if t.get("mirror") else ""),
        f"    targets reach      {figures(t.get('reach_error_deg'))}",
        f"    targets hand       {figures(t.get('hand_error_deg'))}",
        f"    robot reach        {figures(robot.get('reach_error_deg'))}  (measured, at its delay)",
        f"    robot hand         {figures(robot.get('hand_error_deg'))}",
        f"    robot delay        reach {_ms(robot.get('reach_delay_ms'))} ms, hand "
        f"{_ms(robot.get('hand_delay_ms'))} ms (the delays that best align the measured arm "
        "with the operator's)",
        f"    wrist jumps        {t['jumps']} in the targets applied ({t['jumps_per_min']:.1f}/min:"
        f" joint 4 or 5 by > 45° in a packet, the hand > {2 * t['band_deg']:g}° from the forearm)",
    ]


def _operator_lines(lag: Mapping[str, Any] | None) -> list[str]:
    """The operator-to-robot lag block of the table."""
    if lag is None:
        return ["  operator -> robot    n/a (ik mode, or no send log to join)"]
    joints = ", ".join(str(j) for j in lag["lag_joints"]) or "none"
    per_joint = " ".join(f"{_ms(v):>7}" for v in lag["joint_lag_ms"])
    return [
        f"  operator -> robot    lag {_ms(lag['operator_lag_ms'])} ms over joints {joints}: "
        "the delay that best aligns the measured joints",
        "    with the operator's unfiltered joints (cross-correlation; filter, link, tick and "
        "interpolator together),",
        f"    from {float(lag.get('from_s') or 0.0):.2f} s on (after the approach from the start "
        "pose and the operator's start at rest)",
        f"    RMS err deg        {lag['rms_err_deg']:.2f} at zero delay, "
        f"{lag['rms_err_at_lag_deg']:.2f} at the lag",
        f"    per joint lag ms   {per_joint}",
        f"    per joint RMS deg  {_joints(lag['joint_rms_err_deg'])}",
    ]
