"""``c5g-jitter``: the deadline jitter of the ways to run a periodic loop, one after the other on
this machine, for the same period and duration, and against cyclictest.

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
import asyncio
import contextlib
import csv
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from c5g_client.realtime import RealtimeSettings, SchedulingReport, realtime_session
from c5g_client.stats import PERCENTILE_KEYS, deadline_misses, percentiles_us
from c5g_client.timer import PeriodicTimer
from measurement.percentiles import cyclictest_command, run_cyclictest
from measurement.processes import find_console_script, free_port, wait_for_listener
from measurement.steal import cpu_times, steal_and_total

__all__ = ["ROW_NAMES", "JitterRow", "main", "merge_rows", "rows_to_json"]

ROW_NAMES = ("cyclictest", "naive-sleep", "naive-asyncio", "project-loop", "project-client")
DEFAULT_PERIOD_MS = 2.0
DEFAULT_DURATION_S = 10.0
DEFAULT_PRIORITY = 80  # as cyclictest -p 80 and the client's default
NS_PER_MS = 1_000_000
CLIENT_PERIODS_MS = (0.4, 2.0, 4.0, 8.0, 16.0)  # what c5g-client (and eORL) accept
SERVER_START_TIMEOUT_S = 15.0
CLIENT_EXTRA_TIMEOUT_S = 60.0  # start-up (pybullet, Ruckig) and writing the report


@dataclass(frozen=True, slots=True, kw_only=True)
class JitterRow:
    """One row of the table: the samples of a run, or why there are none."""

    name: str
    latency_ns: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    deadline_misses: int = 0
    skipped_releases: int = 0
    drift_ms: float | None = None
    policy: str = "SCHED_OTHER"
    note: str | None = None
    """Why the row is unavailable (no samples), or a remark."""
    available: bool = True

    def __post_init__(self) -> None:
        if self.name not in ROW_NAMES:
            raise ValueError(f"unknown row {self.name!r}")

    @property
    def ticks(self) -> int:
        return int(self.latency_ns.shape[0])

    def as_json(self) -> dict[str, Any]:
        if not self.available:
            wake: dict[str, float | None] = dict.fromkeys(PERCENTILE_KEYS, None)
        else:
            wake = dict(percentiles_us(self.latency_ns))
        return {
            "name": self.name,
            "available": self.available,
            "wake_latency_us": wake,
            "deadline_misses": self.deadline_misses if self.available else None,
            "ticks": self.ticks,
            "skipped_releases": self.skipped_releases,
            "drift_ms": self.drift_ms,
            "policy": self.policy,
            "note": self.note,
        }


def unavailable(name: str, reason: str) -> JitterRow:
    return JitterRow(name=name, available=False, note=reason)


# --- the Python rows -----------------------------------------------------------------------


def naive_sleep_row(period_ns: int, ticks: int, policy: str) -> JitterRow:
    wake = np.empty(ticks + 1, dtype=np.int64)
    end = np.empty(ticks + 1, dtype=np.int64)
    now = time.monotonic_ns
    period_s = period_ns / 1e9
    wake[0] = end[0] = now()
    for i in range(1, ticks + 1):
        time.sleep(period_s)
        wake[i] = now()
        end[i] = now()
    return _relative_row("naive-sleep", wake, end, period_ns, policy)


def naive_asyncio_row(period_ns: int, ticks: int, policy: str) -> JitterRow:
    try:
        import uvloop
    except ImportError:
        return unavailable("naive-asyncio", "unavailable: uvloop is not installed")
    wake = np.empty(ticks + 1, dtype=np.int64)
    end = np.empty(ticks + 1, dtype=np.int64)
    now = time.monotonic_ns
    period_s = period_ns / 1e9

    async def run() -> None:
        wake[0] = end[0] = now()
        for i in range(1, ticks + 1):
            await asyncio.sleep(period_s)
            wake[i] = now()
            end[i] = now()

    runner = asyncio.Runner(loop_factory=uvloop.new_event_loop)
    with runner:
        runner.run(run())
    return _relative_row("naive-asyncio", wake, end, period_ns, policy)


def _relative_row(
    name: str, wake: NDArray[np.int64], end: NDArray[np.int64], period_ns: int, policy: str
) -> JitterRow:
    """Latency against the release the code asked for (the previous wake-up + a period)."""
    release = wake[:-1] + period_ns
    latency = wake[1:] - release
    drift_ms = float((wake[-1] - wake[0]) - (wake.shape[0] - 1) * period_ns) / NS_PER_MS
    return JitterRow(
        name=name,
        latency_ns=latency,
        deadline_misses=deadline_misses(release, end[1:], period_ns),
        drift_ms=drift_ms,
        policy=policy,
    )


def project_loop_row(period_ns: int, ticks: int, policy: str) -> JitterRow:
    timer = PeriodicTimer(period_ns)
    release = np.empty(ticks, dtype=np.int64)
    start = np.empty(ticks, dtype=np.int64)
    end = np.empty(ticks, dtype=np.int64)
    now = time.monotonic_ns
    timer.start(now() + period_ns)
    for i in range(ticks):
        release[i] = timer.wait()
        start[i] = now()
        end[i] = now()
    return JitterRow(
        name="project-loop",
        latency_ns=start - release,
        deadline_misses=deadline_misses(release, end, period_ns),
        skipped_releases=timer.skipped_releases,
        policy=policy,
    )


def in_session(
    settings: RealtimeSettings,
    row: Callable[[int, int, str], JitterRow],
    period_ns: int,
    ticks: int,
) -> tuple[JitterRow, SchedulingReport]:
    """Run one Python row inside the real-time session (made and undone around it)."""
    with realtime_session(settings) as report:
        result = row(period_ns, ticks, report.policy)
    return result, report


# --- the full client against a local stream -------------------------------------------------


def _stop(process: subprocess.Popen[bytes]) -> None:
    """SIGTERM to the process group we started, SIGKILL if it does not go."""
    if process.poll() is None:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGTERM)
        try:
            process.wait(timeout=5)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(process.pid, signal.SIGKILL)
            process.wait(timeout=5)


def client_row(*, period_ms: float, duration_s: float, realtime: bool, priority: int,
               cpu: int) -> JitterRow:  # fmt: skip
    """``c5g-client`` for `duration_s` against ``teleop-server --source synthetic``."""
    name = "project-client"
    if not any(abs(period_ms - p) < 1e-9 for p in CLIENT_PERIODS_MS):
        return unavailable(name, f"unavailable: c5g-client runs at {CLIENT_PERIODS_MS} ms only")
    server_exe = find_console_script("teleop-server")
    client_exe = find_console_script("c5g-client")
    if server_exe is None or client_exe is None:
        return unavailable(name, "unavailable: teleop-server or c5g-client is not installed")
    port = free_port()
    with tempfile.TemporaryDirectory(prefix="c5g-jitter-") as tmp:
        report_path, csv_path = Path(tmp) / "report.json", Path(tmp) / "trajectory.csv"
        server = subprocess.Popen(
            [*server_exe, "--source", "synthetic", "--host", "127.0.0.1", "--port", str(port),
             "--log-level", "WARNING"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
        )  # fmt: skip
        try:
            if not wait_for_listener(port, server, SERVER_START_TIMEOUT_S):
                return unavailable(name, "unavailable: teleop-server did not start listening")
            command = [*client_exe, "--host", "127.0.0.1", "--port", str(port),
                       "--period-ms", f"{period_ms:g}", "--duration", f"{duration_s:g}",
                       "--report", str(report_path), "--trajectory", str(csv_path),
                       "--no-status", "--realtime" if realtime else "--no-realtime",
                       "--priority", str(priority), "--cpu", str(cpu)]  # fmt: skip
            try:
                done = subprocess.run(command, capture_output=True, text=True, check=False,
                                      timeout=duration_s * 3 + CLIENT_EXTRA_TIMEOUT_S)  # fmt: skip
            except subprocess.TimeoutExpired:
                return unavailable(name, "unavailable: c5g-client did not finish in time")
            if not report_path.exists():
                why = (done.stderr.strip().splitlines() or [f"exit code {done.returncode}"])[-1]
                return unavailable(name, f"unavailable: c5g-client wrote no report: {why}")
            return _client_result(report_path, csv_path, done.returncode)
        finally:
            _stop(server)


def _client_result(report_path: Path, csv_path: Path, returncode: int) -> JitterRow:
    name = "project-client"
    try:
        report = json.loads(report_path.read_text())
        with csv_path.open(newline="") as stream:
            wake_us = [float(row["wake_us"]) for row in csv.DictReader(stream)]
    except (OSError, ValueError, KeyError) as exc:
        return unavailable(name, f"unavailable: unreadable client output: {exc}")
    note = None if returncode == 0 else f"c5g-client exit code {returncode}"
    return JitterRow(
        name=name,
        latency_ns=np.round(np.asarray(wake_us, dtype=np.float64) * 1000).astype(np.int64),
        deadline_misses=int(report.get("deadline_misses", 0)),
        skipped_releases=int(report.get("skipped_releases", 0)),
        policy=str(report.get("scheduling", {}).get("policy", "?")),
        note=note,
    )


# --- load --------------------------------------------------------------------------------------

_HOG = "import os, sys\nos.sched_setaffinity(0, {int(sys.argv[1])})\nwhile True:\n    pass\n"
_FLOOD = """
import socket, threading
rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); rx.bind(("127.0.0.1", 0))
tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); address = rx.getsockname()
def receive():
    buffer = bytearray(65536)
    while True:
        rx.recv_into(buffer)
threading.Thread(target=receive, daemon=True).start()
payload = bytes(1400)
while True:
    try:
        tx.sendto(payload, address)
    except OSError:
        pass
"""


@contextlib.contextmanager
def background_load(avoid_cpu: int) -> Iterator[list[subprocess.Popen[bytes]]]:
    """A CPU hog on every CPU but `avoid_cpu` (on it if there is no other) and a loopback UDP
    flood; both are processes of their own, stopped on exit."""
    cpus = sorted(os.sched_getaffinity(0))
    others = [c for c in cpus if c != avoid_cpu] or cpus
    processes = [
        subprocess.Popen([sys.executable, "-c", _HOG, str(c)], start_new_session=True)
        for c in others
    ]
    processes.append(subprocess.Popen([sys.executable, "-c", _FLOOD], start_new_session=True))
    try:
        yield processes
    finally:
        for process in processes:
            _stop(process)


# --- the table -------------------------------------------------------------------------------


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


@contextlib.contextmanager
def maybe_load(enabled: bool, rt_cpu: int) -> Iterator[None]:
    if not enabled:
        yield
        return
    with background_load(rt_cpu):
        yield


def cyclictest_row(args: argparse.Namespace, period_ns: int, ticks: int, cpu: int) -> JitterRow:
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


def merge_rows(parts: Sequence[JitterRow]) -> JitterRow:
    """One row from the rounds of a row: samples joined, counts summed; unavailable if any
    round was (with the first reason)."""
    missing = next((p for p in parts if not p.available), None)
    if missing is not None:
        return missing
    drifts = [p.drift_ms for p in parts if p.drift_ms is not None]
    notes = [p.note for p in parts if p.note]
    return JitterRow(
        name=parts[0].name,
        latency_ns=np.concatenate([p.latency_ns for p in parts]),
        deadline_misses=sum(p.deadline_misses for p in parts),
        skipped_releases=sum(p.skipped_releases for p in parts),
        drift_ms=sum(drifts) if drifts else None,
        policy=parts[0].policy,
        note="; ".join(dict.fromkeys(notes)) or None,
    )


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="c5g-jitter", description=__doc__.splitlines()[0])
    p.add_argument("--period-ms", type=float, default=DEFAULT_PERIOD_MS,
                   help=f"loop period (default {DEFAULT_PERIOD_MS:g})")  # fmt: skip
    p.add_argument("--duration", type=float, default=DEFAULT_DURATION_S, metavar="S",
                   help=f"seconds per row (default {DEFAULT_DURATION_S:g})")  # fmt: skip
    p.add_argument("--json", type=Path, metavar="FILE", help="write the rows as JSON")
    p.add_argument("--plot", type=Path, metavar="FILE.png", help="histograms overlaid")
    p.add_argument("--load", action="store_true", help="CPU hog on the other core + UDP flood")
    p.add_argument("--realtime", action=argparse.BooleanOptionalAction, default=True,
                   help="SCHED_FIFO, mlockall, affinity, cpu_dma_latency (default on)")  # fmt: skip
    p.add_argument("--priority", type=int, default=DEFAULT_PRIORITY, help="SCHED_FIFO priority")
    p.add_argument("--cpu", type=int, default=None, help="pin to this CPU (default: the last)")
    p.add_argument("--rounds", type=int, default=1, metavar="N",
                   help="split each row into N parts run in turn (default 1: one after the "
                        "other); on a shared VM, whose load changes over seconds, N > 1 "
                        "lets every row see the same machine")  # fmt: skip
    p.add_argument("--cyclictest", default="cyclictest", help="the cyclictest executable")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.period_ms <= 0 or args.duration <= 0:
        parser.error("--period-ms and --duration must be positive")
    if args.rounds < 1:
        parser.error("--rounds must be at least 1")
    if not 1 <= args.priority <= 99:
        parser.error("--priority must be in 1..99")
    period_ns = round(args.period_ms * NS_PER_MS)
    ticks = max(1, round(args.duration * 1e9 / period_ns))
    cpu = args.cpu if args.cpu is not None else max(os.sched_getaffinity(0))
    settings = RealtimeSettings(realtime=args.realtime, priority=args.priority, cpu=cpu)

    rounds = max(1, min(args.rounds, ticks))
    parts: dict[str, list[JitterRow]] = {name: [] for name in ROW_NAMES}
    scheduling: SchedulingReport | None = None
    steal0, total0 = steal_and_total(cpu_times())
    with maybe_load(args.load, cpu):
        for k in range(rounds):
            # Split the ticks as evenly as possible: round k gets its share, the total is exact.
            n = ticks * (k + 1) // rounds - ticks * k // rounds
            parts["cyclictest"].append(cyclictest_row(args, period_ns, n, cpu))
            for python_row in (naive_sleep_row, naive_asyncio_row, project_loop_row):
                row, scheduling = in_session(settings, python_row, period_ns, n)
                parts[row.name].append(row)
            parts["project-client"].append(
                client_row(period_ms=args.period_ms, duration_s=n * period_ns / 1e9,
                           realtime=args.realtime, priority=args.priority, cpu=cpu)
            )  # fmt: skip
    rows = [merge_rows(parts[name]) for name in ROW_NAMES]
    steal1, total1 = steal_and_total(cpu_times())
    steal = (steal1 - steal0) / (total1 - total0) if total1 > total0 else None

    print(f"# period {args.period_ms:g} ms, {args.duration:g} s per row in {rounds} round(s), "
          f"{'under load' if args.load else 'no load'}, wake-up latency in µs")  # fmt: skip
    if steal is not None:
        print(f"# hypervisor steal time during the run: {100 * steal:.1f} % of the CPUs")
    if scheduling is not None and scheduling.notes:
        print("# real-time set-up, not obtained: " + "; ".join(scheduling.notes))
    print(format_table(rows))
    if args.json is not None:
        document = rows_to_json(rows, period_s=period_ns / 1e9, duration_s=args.duration,
                                load=args.load, scheduling=scheduling)  # fmt: skip
        document["steal_fraction"] = steal
        args.json.write_text(json.dumps(document, indent=2) + "\n")
    if args.plot is not None:
        plot_rows(rows, args.plot, period_ms=args.period_ms, load=args.load)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
