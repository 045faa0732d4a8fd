"""The real pair for ``bench_client_tick.py --pair``: ``c5g-client`` against ``teleop-server
--source synthetic`` as two real processes (the server on the other CPUs, the client with its
real-time set-up on its own), the figures read back from the client's own report.

What a run prints, per period and source tree, in µs: execution p50/p99/max over all ticks; the
decode and target-stage parts as p50 over all ticks and p99 over the ticks that applied a new packet
(the report's ``applying_ticks``, which set the execution time's tail); the misses, as a count and a
share of the releases (ticks + skipped), and how many of them started more than half a period late
(from the per-tick CSV); each run's load average and steal time.

``--pair-against DIR`` runs the client of another source tree too (``python -m c5g_client`` with
``DIR`` first on ``PYTHONPATH``, the same interpreter and server), one run of each in turn: a tree
before a change measured beside this one in the same minutes. A tree whose report has no
``applying_ticks`` gets its packet ticks' execution time from the CSV and no parts.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from measurement.analysis.steal import cpu_times, steal_percent
from measurement.processes import console_script, free_port, wait_for_listener

SERVER_START_TIMEOUT_S = 20.0
CLIENT_SLACK_S = 60.0
"""How long past its duration a client may take (start-up, connect, report) before it is killed."""
EXEC_P99_TARGET_US = 100.0
EXEC_MAX_TARGET_US = 500.0
MISS_SHARE_TARGET_PCT = 0.1


@dataclass(frozen=True, slots=True, kw_only=True)
class PairRun:
    """One run of the pair: the client's report and CSV, and the machine around it."""

    tree: str
    period_ms: float
    report: dict[str, Any]
    exec_us: np.ndarray
    wake_us: np.ndarray
    seq: np.ndarray
    load: float
    steal_pct: float


def start_server(cpu: int, mode: str = "joints") -> tuple[subprocess.Popen[bytes], int]:
    """`teleop-server --source synthetic --mode MODE` on a free port, off the client's `cpu`,
    once it listens (the port with it)."""
    port = free_port()
    others = set(os.sched_getaffinity(0)) - {cpu}

    def off_the_client_cpu() -> None:
        # The ROS-PC and the LPC are two machines on the real cell.
        if others:
            os.sched_setaffinity(0, others)

    server = subprocess.Popen(
        [*console_script("teleop-server"), "--source", "synthetic", "--mode", mode,
         "--port", str(port), "--log-level", "WARNING"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
        preexec_fn=off_the_client_cpu,
    )  # fmt: skip
    if not wait_for_listener(port, server, SERVER_START_TIMEOUT_S):
        server.kill()
        server.wait()
        raise RuntimeError(f"teleop-server did not listen on port {port}")
    return server, port


def _client_command(tree: Path | None) -> tuple[list[str], dict[str, str], str | None]:
    """The client's command, environment and working directory: this tree's console script, or
    another tree's package run from that tree (``-m`` puts the working directory first)."""
    env = dict(os.environ)
    if tree is None:
        return console_script("c5g-client"), env, None
    env["PYTHONPATH"] = os.pathsep.join([str(tree), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return [sys.executable, "-m", "c5g_client"], env, str(tree)


def run_pair(
    *, period_ms: float, duration_s: float, cpu: int, tree: Path | None, name: str
) -> PairRun:
    """One run: a fresh server, the client of `tree` (None: this one) for `duration_s`."""
    server, port = start_server(cpu)
    try:
        with tempfile.TemporaryDirectory(prefix="bench-pair-") as tmp:
            report_path, csv_path = Path(tmp) / "report.json", Path(tmp) / "ticks.csv"
            command, env, cwd = _client_command(tree)
            before = cpu_times()
            subprocess.run(
                [*command, "--port", str(port), "--duration", f"{duration_s:g}",
                 "--period-ms", f"{period_ms:g}", "--cpu", str(cpu), "--no-status",
                 "--report", str(report_path), "--trajectory", str(csv_path)],
                env=env, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, check=True,
                timeout=duration_s + CLIENT_SLACK_S,
            )  # fmt: skip
            steal = steal_percent(before, cpu_times()).get(f"cpu{cpu}", 0.0)
            report = json.loads(report_path.read_text())
            columns = _csv_columns(csv_path, ("exec_us", "wake_us", "seq"))
    finally:
        server.terminate()
        try:
            server.wait(timeout=10)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()
    return PairRun(
        tree=name, period_ms=period_ms, report=report, exec_us=columns["exec_us"],
        wake_us=columns["wake_us"], seq=columns["seq"], load=os.getloadavg()[0], steal_pct=steal,
    )  # fmt: skip


def _csv_columns(path: Path, names: Sequence[str]) -> dict[str, np.ndarray]:
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    return {name: np.array([float(row[name]) for row in rows]) for name in names}


def _p(values: np.ndarray, q: float) -> float:
    return float(np.percentile(values, q)) if values.size else float("nan")


def figures(run: PairRun) -> dict[str, float]:
    """The issue's figures of one run (µs; misses as a count and a share)."""
    report = run.report
    exec_us = report["exec_time_us"]
    parts = report.get("exec_parts_us", {})
    applying = report.get("applying_ticks")
    if applying is not None:
        packet_exec_p99 = applying["exec_time_us"]["p99"]
        decode_p99 = applying["parts_us"]["decode"]["p99"]
        target_p99 = applying["parts_us"]["ik"]["p99"]
    else:  # an older tree: its packet ticks from the CSV (the applied seq changed)
        new = np.r_[run.seq[:1] != 0, np.diff(run.seq) != 0]
        packet_exec_p99 = _p(run.exec_us[new], 99)
        decode_p99 = target_p99 = float("nan")
    releases = report["ticks"] + report["skipped_releases"]
    period_us = run.period_ms * 1000.0
    missed = run.wake_us + run.exec_us > period_us
    return {
        "ticks": float(report["ticks"]),
        "exec_p50": exec_us["p50"],
        "exec_p99": exec_us["p99"],
        "exec_max": exec_us["max"],
        "packet_exec_p99": packet_exec_p99,
        "decode_p50": parts.get("decode", {}).get("p50", float("nan")),
        "decode_p99_packet": decode_p99,
        "target_p50": parts.get("ik", {}).get("p50", float("nan")),
        "target_p99_packet": target_p99,
        "sim_p50": parts.get("sim", {}).get("p50", float("nan")),
        "misses": float(report["deadline_misses"]),
        "miss_pct": 100.0 * report["deadline_misses"] / max(1, releases),
        "late_misses": float(np.count_nonzero(missed & (run.wake_us > period_us / 2))),
        "skipped": float(report["skipped_releases"]),
    }


def print_runs(runs: Sequence[PairRun]) -> None:
    """One row a run, then per period and tree the pooled verdict against the targets."""
    print("real pair: c5g-client against teleop-server --source synthetic, two processes, the")
    print("client's own report; us. decode/target p50: all ticks; p99: the ticks that applied a")
    print("packet (report's applying_ticks); sim p50: pybullet, a gauge of the machine's speed")
    head = ("period", "tree", "ticks", "exec p50", "exec p99", "exec max", "pkt p99",
            "dec p50", "dec p99", "tgt p50", "tgt p99", "sim p50", "misses", "late",
            "load", "steal")  # fmt: skip
    print("".join(f"{h:>9s}" for h in head))
    for run in runs:
        f = figures(run)
        cells = [f"{run.period_ms:g} ms", run.tree[:8], f"{f['ticks']:.0f}"]
        cells += [f"{f[k]:.1f}" for k in ("exec_p50", "exec_p99", "exec_max", "packet_exec_p99",
                                           "decode_p50", "decode_p99_packet", "target_p50",
                                           "target_p99_packet", "sim_p50")]  # fmt: skip
        cells += [f"{f['misses']:.0f}", f"{f['late_misses']:.0f}", f"{run.load:.2f}",
                  f"{run.steal_pct:.1f}%"]  # fmt: skip
        print("".join(f"{c:>9s}" for c in cells))
    for key in sorted({(r.period_ms, r.tree) for r in runs}):
        mine = [figures(r) for r in runs if (r.period_ms, r.tree) == key]
        worst_p99 = max(f["exec_p99"] for f in mine)
        worst_max = max(f["exec_max"] for f in mine)
        misses = sum(f["misses"] for f in mine)
        releases = sum(f["ticks"] + f["skipped"] for f in mine)
        share = 100.0 * misses / max(1.0, releases)
        met = worst_p99 <= EXEC_P99_TARGET_US and worst_max <= EXEC_MAX_TARGET_US
        miss_met = share <= MISS_SHARE_TARGET_PCT
        print(
            f"  {key[0]:g} ms, {key[1]}: exec p99 <= {EXEC_P99_TARGET_US:g} and max <= "
            f"{EXEC_MAX_TARGET_US:g} us in every run: {'met' if met else 'NOT met'} (worst "
            f"{worst_p99:.1f} / {worst_max:.1f}); misses {misses:.0f} of {releases:.0f} releases "
            f"({share:.3f} %, target <= {MISS_SHARE_TARGET_PCT:g} %: "
            f"{'met' if miss_met else 'NOT met'})"
        )


def default_ticks(period_ms: float, quick: bool) -> int:
    """The issue's run lengths: 10^4 ticks at 2 ms (20 s), 10^5 at 0.4 ms; a quarter, or 10^4
    at 0.4 ms, with ``--quick``."""
    if period_ms < 1.0:
        return 10_000 if quick else 100_000
    return 2_500 if quick else 10_000


def run_pairs(
    *,
    periods_ms: Sequence[float],
    ticks: int | None,
    rounds: int,
    cpu: int,
    against: Path | None,
    quick: bool,
) -> list[PairRun]:
    """Every period, `rounds` times, this tree and `against` (when given) in turn, each round
    starting with the other one."""
    trees: list[tuple[str, Path | None]] = [("this", None)]
    if against is not None:
        trees.append((against.name or str(against), against))
    runs = []
    for period_ms in periods_ms:
        n = ticks if ticks is not None else default_ticks(period_ms, quick)
        duration_s = n * period_ms / 1000.0
        for r in range(rounds):
            for name, tree in trees[r % len(trees) :] + trees[: r % len(trees)]:
                run = run_pair(
                    period_ms=period_ms, duration_s=duration_s, cpu=cpu, tree=tree, name=name
                )
                f = figures(run)
                print(
                    f"# {period_ms:g} ms, {name}, round {r + 1}: exec p99 {f['exec_p99']:.1f} "
                    f"max {f['exec_max']:.1f} us, misses {f['misses']:.0f}; load {run.load:.2f}, "
                    f"steal {run.steal_pct:.1f} %",
                    flush=True,
                )
                runs.append(run)
    return runs


def main(args: argparse.Namespace) -> int:
    """``bench_client_tick.py --pair``, its ``--pair-*``, ``--rounds``, ``--cpu``, ``--quick``."""
    cpu = args.cpu if args.cpu is not None else max(os.sched_getaffinity(0))
    print(f"# bench_client_tick --pair: client CPU {cpu}, {os.cpu_count()} CPUs, load average "
          f"{os.getloadavg()[0]:.2f}")  # fmt: skip
    runs = run_pairs(
        periods_ms=args.pair_periods_ms, ticks=args.pair_ticks, rounds=args.rounds or 1, cpu=cpu,
        against=args.pair_against, quick=args.quick,
    )  # fmt: skip
    print_runs(runs)
    return 0
