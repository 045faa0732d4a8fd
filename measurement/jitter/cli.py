"""``c5g-jitter``: the deadline jitter of the ways to run a periodic loop, one after the other on
this machine, for the same period and duration, and against cyclictest.

    c5g-jitter [--config FILE.toml] [flags that override it] [--print-config]

The flags are `JitterConfig`'s fields (`measurement.jitter.config`).

Rows (the names are a contract other tools read):

- ``cyclictest``: ``cyclictest -p PRIO -i PERIOD -m -l N -q -h ... -a CPU`` (Debian ``rt-tests``);
- ``naive-sleep``: ``time.sleep(period)`` after each tick;
- ``naive-asyncio``: ``await asyncio.sleep(period)`` on uvloop;
- ``project-loop``: the project's `PeriodicTimer` alone (absolute releases, sleep then spin);
- ``project-client``: the real ``c5g-client`` against a real ``teleop-server --source synthetic``
  on a free loopback port; its report gives the figures, its trajectory CSV the samples.

Wake-up latency is start - release. For the naive rows the release is what the code asked for:
the previous wake-up + one period; their schedule drifts by the latency every tick (reported as
``drift_ms``). A deadline miss is a tick that ends after its next release. The Python rows run
inside the same real-time session as the client (SCHED_FIFO, mlockall, the last CPU, GC frozen,
cpu_dma_latency 0) where it can be had; cyclictest gets the same priority and CPU.

``--rounds N`` splits each row into N parts run in turn (the ticks add up exactly): on a shared
VM, whose hypervisor steal time comes and goes over seconds, rows run one after the other compare
the machine's moods as much as the loops.

``--load`` runs every row while a CPU hog spins on the other core(s) and a UDP flood runs over
loopback; both are separate processes, stopped at the end.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from lpc.realtime import RealtimeSettings, SchedulingReport
from lpc.stats import percentiles_us
from measurement.analysis.percentiles import cyclictest_command, run_cyclictest
from measurement.analysis.steal import cpu_times, steal_and_total
from measurement.command_line import command_main
from measurement.jitter.client import client_row
from measurement.jitter.config import JitterConfig
from measurement.jitter.load import maybe_load
from measurement.jitter.rows import (
    NS_PER_MS,
    ROW_NAMES,
    JitterRow,
    in_session,
    merge_rows,
    naive_asyncio_row,
    naive_sleep_row,
    project_loop_row,
    unavailable,
)
from teleop_cli.model_cli import ModelCommandLine
from teleop_cli.output import write_stdout
from teleop_cli.signals import interrupt_on_signals, interrupted_status, signal_name

__all__ = ["ROW_NAMES", "JitterRow", "main", "merge_rows", "rows_to_json"]

DESCRIPTION = (
    "Measure the deadline jitter of the ways to run a periodic loop on this machine, one after "
    "the other for the same period and duration, against cyclictest."
)


def rows_to_json(rows: Sequence[JitterRow], *, period_s: float, duration_s: float,
                 load: bool, scheduling: SchedulingReport | None) -> dict[str, Any]:  # fmt: skip
    return {
        "period_s": period_s,
        "duration_s": duration_s,
        "load": load,
        "scheduling": scheduling.as_dict() if scheduling is not None else None,
        "rows": [row.as_json() for row in rows],
    }


def format_table(rows: Sequence[JitterRow]) -> str:
    base = next((r for r in rows if r.name == "cyclictest" and r.available and r.ticks), None)
    ref = percentiles_us(base.latency_ns) if base is not None else None
    head = (f"{'row':<15} {'policy':<11} {'ticks':>6} {'p50':>8} {'p99':>8} {'p999':>8} "
            f"{'max':>8} {'misses':>6} {'skip':>5} {'p99/ct':>6} {'max/ct':>6}")  # fmt: skip
    lines = [head, "-" * len(head)]
    for row in rows:
        if not row.available:
            lines.append(f"{row.name:<15} {row.note}")
            continue
        p = percentiles_us(row.latency_ns)
        if ref is not None and ref["p99"] > 0 and ref["max"] > 0:
            ratios = f"{p['p99'] / ref['p99']:>6.2f} {p['max'] / ref['max']:>6.2f}"
        else:
            ratios = f"{'-':>6} {'-':>6}"
        lines.append(
            f"{row.name:<15} {row.policy:<11} {row.ticks:>6} {p['p50']:>8.1f} {p['p99']:>8.1f} "
            f"{p['p999']:>8.1f} {p['max']:>8.1f} {row.deadline_misses:>6} "
            f"{row.skipped_releases:>5} {ratios}"
        )
        if row.drift_ms is not None:
            lines[-1] += f"  drift {row.drift_ms:.1f} ms"
    return "\n".join(lines)


def plot_rows(rows: Sequence[JitterRow], path: Path, *, period_ms: float, load: bool) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    present = [r for r in rows if r.available and r.ticks]
    fig, ax = plt.subplots(figsize=(9, 5))
    if present:
        low = max(0.1, min(float(max(r.latency_ns.min(), 100)) for r in present) / 1000)
        high = max(float(r.latency_ns.max()) for r in present) / 1000 * 1.1
        bins = np.geomspace(low, max(high, low * 10), 120)
        for row in present:
            values_us = np.clip(row.latency_ns / 1000, low, None)
            ax.hist(values_us, bins=list(bins), histtype="step", linewidth=1.4, label=row.name)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wake-up latency (µs; early or sub-0.1 µs wake-ups in the first bin)")
    ax.set_ylabel("ticks")
    title = f"Wake-up latency, period {period_ms:g} ms" + (", under load" if load else "")
    ax.set_title(title)
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def cyclictest_row(args: JitterConfig, period_ns: int, ticks: int, cpu: int) -> JitterRow:
    command = cyclictest_command(
        interval_us=max(1, period_ns // 1000),
        loops=ticks,
        priority=args.priority if args.realtime else None,
        cpu=cpu if args.realtime else None,
        executable=args.cyclictest,
    )
    result = run_cyclictest(command, timeout_s=ticks * period_ns / 1e9 * 3 + 30)
    if isinstance(result, str):
        return unavailable("cyclictest", result)
    # cyclictest does no work: a miss is a wake-up later than the next release.
    late = int(np.count_nonzero(result.latency_ns > period_ns))
    policy = "SCHED_FIFO" if args.realtime else "SCHED_OTHER"
    return JitterRow(name="cyclictest", latency_ns=result.latency_ns, deadline_misses=late,
                     policy=policy)  # fmt: skip


PROG = "c5g-jitter"
COMMAND_LINE = ModelCommandLine(
    JitterConfig,
    prog=PROG,
    description=DESCRIPTION + " Every flag is a key of the --config file.",
)


def build_parser() -> argparse.ArgumentParser:
    """The command's argument parser (its flags are `JitterConfig`'s fields)."""
    return COMMAND_LINE.build_parser()


def main(argv: Sequence[str] | None = None) -> int:
    """Run `c5g-jitter`; returns the exit code."""
    return command_main(COMMAND_LINE, _run, argv)


def _run(args: JitterConfig) -> int:
    """One comparison with `args`; returns the exit code."""
    period_ns = round(args.period_ms * NS_PER_MS)
    ticks = max(1, round(args.duration_s * 1e9 / period_ns))
    cpu = args.cpu if args.cpu is not None else max(os.sched_getaffinity(0))
    settings = RealtimeSettings(realtime=args.realtime, priority=args.priority, cpu=cpu)

    rounds = max(1, min(args.rounds, ticks))
    parts: dict[str, list[JitterRow]] = {name: [] for name in ROW_NAMES}
    scheduling: SchedulingReport | None = None
    steal0, total0 = steal_and_total(cpu_times())
    done_ticks = 0
    interrupted: KeyboardInterrupt | None = None
    # SIGINT or SIGTERM: the running row's process is killed (subprocess.run does it), the
    # load stopped, and the rounds complete so far are shown.
    with interrupt_on_signals():
        try:
            with maybe_load(args.load, cpu):
                for k in range(rounds):
                    # Split the ticks as evenly as possible: round k gets its share.
                    n = ticks * (k + 1) // rounds - ticks * k // rounds
                    round_parts = [cyclictest_row(args, period_ns, n, cpu)]
                    for python_row in (naive_sleep_row, naive_asyncio_row, project_loop_row):
                        row, scheduling = in_session(settings, python_row, period_ns, n)
                        round_parts.append(row)
                    round_parts.append(
                        client_row(period_ms=args.period_ms, duration_s=n * period_ns / 1e9,
                                   realtime=args.realtime, priority=args.priority, cpu=cpu)
                    )  # fmt: skip
                    for row in round_parts:
                        parts[row.name].append(row)
                    done_ticks += n
        except KeyboardInterrupt as exc:
            interrupted = exc
    done_rounds = len(parts["cyclictest"])
    if interrupted is not None and done_rounds == 0:
        print(f"c5g-jitter: stopped by {signal_name(interrupted)} in round 1 of {rounds}: "
              "no round complete, nothing to show", file=sys.stderr)  # fmt: skip
        return interrupted_status(interrupted)
    rows = [merge_rows(parts[name]) for name in ROW_NAMES]
    steal1, total1 = steal_and_total(cpu_times())
    steal = (steal1 - steal0) / (total1 - total0) if total1 > total0 else None
    duration_s = done_ticks * period_ns / 1e9

    load = "under load" if args.load else "no load"
    lines = [f"# period {args.period_ms:g} ms, {duration_s:g} s per row in {done_rounds} "
             f"round(s), {load}, wake-up latency in µs"]  # fmt: skip
    if steal is not None:
        lines.append(f"# hypervisor steal time during the run: {100 * steal:.1f} % of the CPUs")
    if scheduling is not None and scheduling.notes:
        lines.append("# real-time set-up, not obtained: " + "; ".join(scheduling.notes))
    lines.append(format_table(rows))
    write_stdout("\n".join(lines) + "\n")
    if args.json_path is not None:
        document = rows_to_json(rows, period_s=period_ns / 1e9, duration_s=duration_s,
                                load=args.load, scheduling=scheduling)  # fmt: skip
        document["steal_fraction"] = steal
        args.json_path.write_text(json.dumps(document, indent=2) + "\n")
    if args.plot_path is not None:
        plot_rows(rows, args.plot_path, period_ms=args.period_ms, load=args.load)
    if interrupted is not None:
        print(f"c5g-jitter: stopped by {signal_name(interrupted)} after {done_rounds} of "
              f"{rounds} rounds: the table is of those", file=sys.stderr)  # fmt: skip
        return interrupted_status(interrupted)
    return 0
