"""Wake-up latency of the ways to run a 2 ms loop in Python, against cyclictest in the same run.

Rows: cyclictest (``-p 80 -i 2000 -m -q -h``, pinned to the real-time CPU, and at SCHED_OTHER);
then each method (plain relative sleep, plain sleep to an absolute deadline, clock_nanosleep with
TIMER_ABSTIME, timerfd, clock_nanosleep + spin with a few margins), without and with the real-time
set-up (SCHED_FIFO 80, mlockall, pinned to the last CPU, GC frozen, /dev/cpu_dma_latency 0); then
the GIL experiment: nanosleep+spin with a second thread in the interpreter that is CPU-bound (with
the default and a 0.1 ms switch interval) or I/O-bound (blocked in ``recv_into`` on a loopback
UDP stream).

The rows run interleaved in blocks (default 500 ticks, 1 s): on a shared VM the hypervisor's
steal time comes and goes over seconds and dominates the tail, so running the rows one after the
other compares the machine's moods, not the methods. Per row: p50/p99/p999/max wake-up latency
(µs), CPU use (process time / wall time; cyclictest's from its rusage), releases skipped, the
steal time during its blocks, and the ratios of p99 and max against ``cyclictest -p 80``.

Figures, not assertions: ``python benchmarks/bench_timer.py [--quick] [--ticks N] [--block N]``.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import resource
import socket
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from lpc.realtime import RealtimeSettings, SchedulingReport, realtime_session
from lpc.stats import percentiles_us
from lpc.timer import Method, PeriodicTimer
from measurement.analysis.percentiles import cyclictest_command, run_cyclictest
from measurement.analysis.steal import cpu_times, steal_and_total
from protocol import PACKET_SIZE

PERIOD_NS = 2_000_000
FULL_TICKS = 10_000
QUICK_TICKS = 1_000
BLOCK_TICKS = 500  # 1 s per block: rows alternate every second, so drifts in load hit all alike
SPIN_MARGINS_NS = (50_000, 100_000, 200_000)
UDP_RATE_HZ = 1_000  # the I/O-bound thread's input: about the server's packet rate, doubled


@dataclass(slots=True, kw_only=True)
class Row:
    """One configuration's figures, accumulated over its interleaved blocks."""

    name: str
    group: str
    sched: str = "?"
    blocks: list[NDArray[np.int64]] = field(default_factory=list)
    cpu_ns: int = 0
    wall_ns: int = 0
    skipped: int = 0
    steal_jiffies: int = 0
    total_jiffies: int = 0

    @property
    def latency_ns(self) -> NDArray[np.int64]:
        return np.concatenate(self.blocks) if self.blocks else np.zeros(0, dtype=np.int64)

    @property
    def cpu_fraction(self) -> float:
        return self.cpu_ns / self.wall_ns if self.wall_ns else float("nan")

    @property
    def steal_fraction(self) -> float:
        return self.steal_jiffies / self.total_jiffies if self.total_jiffies else float("nan")


BlockResult = tuple[NDArray[np.int64], int, int, int]  # latency, cpu ns, wall ns, skipped


def run_timer(timer: PeriodicTimer, ticks: int) -> BlockResult:
    latency = np.empty(ticks, dtype=np.int64)
    now = time.monotonic_ns
    cpu0, wall0 = time.process_time_ns(), now()
    timer.start(now() + timer.period_ns)
    for i in range(ticks):
        release = timer.wait()
        latency[i] = now() - release
    return latency, time.process_time_ns() - cpu0, now() - wall0, timer.skipped_releases


def run_relative_sleep(ticks: int) -> BlockResult:
    """``time.sleep(period)`` after each tick: the latency is the overshoot of each sleep (the
    schedule itself drifts by that much every tick)."""
    latency = np.empty(ticks, dtype=np.int64)
    now = time.monotonic_ns
    period_s = PERIOD_NS / 1e9
    cpu0, wall0 = time.process_time_ns(), now()
    for i in range(ticks):
        before = now()
        time.sleep(period_s)
        latency[i] = now() - before - PERIOD_NS
    return latency, time.process_time_ns() - cpu0, now() - wall0, 0


def children_cpu_ns() -> int:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return round((usage.ru_utime + usage.ru_stime) * 1e9)


def run_cyclictest_block(ticks: int, priority: int | None, cpu: int | None) -> BlockResult:
    command = cyclictest_command(interval_us=PERIOD_NS // 1000, loops=ticks, priority=priority,
                                 cpu=cpu)  # fmt: skip
    cpu0, wall0 = children_cpu_ns(), time.monotonic_ns()
    result = run_cyclictest(command, timeout_s=ticks * PERIOD_NS / 1e9 * 3 + 30)
    if isinstance(result, str):
        raise CyclictestMissing(result)
    return result.latency_ns, children_cpu_ns() - cpu0, time.monotonic_ns() - wall0, 0


class CyclictestMissing(Exception):
    """cyclictest could not be run; the message says why."""


def session(rt: bool) -> contextlib.AbstractContextManager[SchedulingReport]:
    return realtime_session(RealtimeSettings(realtime=rt))


def sched_name(report: SchedulingReport) -> str:
    if report.policy == "SCHED_OTHER":
        return "other"
    extra = "+mlock" if report.mlockall else ""
    extra += "+dma0" if report.cpu_dma_latency_us == 0 else ""
    return f"fifo{report.priority}{extra}"


@contextlib.contextmanager
def cpu_bound_thread() -> Iterator[None]:
    stop = threading.Event()

    def burn() -> None:
        x = 0
        while not stop.is_set():
            for _ in range(1000):
                x += 1

    thread = threading.Thread(target=burn, daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()


@contextlib.contextmanager
def io_bound_thread() -> Iterator[None]:
    """A receiver thread blocked in recv_into on a UDP stream at UDP_RATE_HZ from a sender
    thread that sleeps between datagrams (both mostly off the GIL)."""
    stop = threading.Event()
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind(("127.0.0.1", 0))
    rx.settimeout(0.1)
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    address = rx.getsockname()
    payload = bytes(PACKET_SIZE)

    def receive() -> None:
        buffer = bytearray(2048)
        while not stop.is_set():
            with contextlib.suppress(TimeoutError):
                rx.recv_into(buffer)

    def send() -> None:
        while not stop.is_set():
            tx.sendto(payload, address)
            time.sleep(1 / UDP_RATE_HZ)

    threads = [threading.Thread(target=f, daemon=True) for f in (receive, send)]
    for thread in threads:
        thread.start()
    try:
        yield
    finally:
        stop.set()
        for thread in threads:
            thread.join()
        rx.close()
        tx.close()


@dataclass(frozen=True, slots=True, kw_only=True)
class Config:
    row: Row
    run: Callable[[int], BlockResult]
    rt: bool | None = None
    """Real-time session around each block: True/False; None = none (cyclictest has its own)."""
    background: Callable[[], contextlib.AbstractContextManager[None]] = contextlib.nullcontext
    switch_interval_s: float | None = None


def timer_runner(
    method: Method, spin_ns: int
) -> tuple[Callable[[int], BlockResult], Callable[[], None]]:
    timer = PeriodicTimer(PERIOD_NS, method=method, spin_ns=spin_ns)

    def run(ticks: int) -> BlockResult:
        return run_timer(timer, ticks)

    return run, getattr(timer.clock, "close", lambda: None)


def build_configs(cpu: int, threads: bool) -> tuple[list[Config], list[Callable[[], None]]]:
    configs = [
        Config(row=Row(name="cyclictest -p 80", group="baseline", sched="fifo80+mlock+dma0"),
               run=lambda n: run_cyclictest_block(n, 80, cpu)),
        Config(row=Row(name="cyclictest (SCHED_OTHER)", group="baseline", sched="other+mlock+dma0"),
               run=lambda n: run_cyclictest_block(n, None, None)),
    ]  # fmt: skip
    closers: list[Callable[[], None]] = []
    methods: list[tuple[str, Method | None, int]] = [
        ("sleep (relative)", None, 0),
        ("sleep (absolute)", "sleep", 0),
        ("clock_nanosleep", "nanosleep", 0),
        ("timerfd", "timerfd", 0),
    ]
    methods += [(f"nanosleep+spin {m // 1000}us", "nanosleep+spin", m) for m in SPIN_MARGINS_NS]
    for rt in (False, True):
        group = "methods, with the real-time set-up" if rt else "methods, SCHED_OTHER"
        for name, method, spin_ns in methods:
            if method is None:
                run: Callable[[int], BlockResult] = run_relative_sleep
            else:
                run, close = timer_runner(method, spin_ns)
                closers.append(close)
            configs.append(Config(row=Row(name=name, group=group), run=run, rt=rt))
    if threads:
        group = "a second thread in the interpreter (nanosleep+spin 100us, real-time)"
        cases: list[tuple[str, Callable[[], contextlib.AbstractContextManager[None]], float | None]]
        cases = [
            ("alone", contextlib.nullcontext, None),
            ("+ CPU-bound thread", cpu_bound_thread, None),
            ("+ CPU-bound thread, switchinterval 0.1 ms", cpu_bound_thread, 1e-4),
            ("+ I/O-bound thread", io_bound_thread, None),
        ]
        for name, background, switch_s in cases:
            run, close = timer_runner("nanosleep+spin", 100_000)
            closers.append(close)
            configs.append(Config(row=Row(name=name, group=group), run=run, rt=True,
                                  background=background, switch_interval_s=switch_s))  # fmt: skip
    return configs, closers


def run_block(config: Config, ticks: int) -> None:
    row = config.row
    previous_switch = sys.getswitchinterval()
    steal0, total0 = steal_and_total(cpu_times())
    try:
        if config.switch_interval_s is not None:
            sys.setswitchinterval(config.switch_interval_s)
        # A second thread starts before the real-time set-up: it stays SCHED_OTHER, any CPU.
        with config.background():
            if config.rt is None:
                latency, cpu_ns, wall_ns, skipped = config.run(ticks)
            else:
                with session(config.rt) as report:
                    latency, cpu_ns, wall_ns, skipped = config.run(ticks)
                row.sched = sched_name(report)
    finally:
        sys.setswitchinterval(previous_switch)
    steal1, total1 = steal_and_total(cpu_times())
    row.blocks.append(latency)
    row.cpu_ns += cpu_ns
    row.wall_ns += wall_ns
    row.skipped += skipped
    row.steal_jiffies += steal1 - steal0
    row.total_jiffies += total1 - total0


def format_rows(title: str, rows: Sequence[Row], baseline: dict[str, float] | None) -> str:
    head = (f"{'method':<44} {'sched':<18} {'p50':>7} {'p90':>7} {'p99':>7} {'p999':>7} "
            f"{'max':>8} "
            f"{'cpu%':>5} {'skip':>5} {'steal%':>6} {'p99/ct':>6} {'max/ct':>6}")  # fmt: skip
    lines = [f"== {title}", head, "-" * len(head)]
    for row in rows:
        p = percentiles_us(row.latency_ns)
        if baseline:
            ratios = f"{p['p99'] / baseline['p99']:>6.2f} {p['max'] / baseline['max']:>6.2f}"
        else:
            ratios = f"{'-':>6} {'-':>6}"
        lines.append(
            f"{row.name:<44} {row.sched:<18} {p['p50']:>7.1f} {p['p90']:>7.1f} {p['p99']:>7.1f} "
            f"{p['p999']:>7.1f} {p['max']:>8.1f} {100 * row.cpu_fraction:>5.1f} {row.skipped:>5} "
            f"{100 * row.steal_fraction:>6.1f} {ratios}"
        )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help=f"{QUICK_TICKS} ticks per row")
    parser.add_argument("--ticks", type=int, default=None, help=f"default {FULL_TICKS}")
    parser.add_argument("--block", type=int, default=BLOCK_TICKS,
                        help=f"ticks per interleaved block (default {BLOCK_TICKS})")  # fmt: skip
    parser.add_argument("--skip-threads", action="store_true", help="no GIL experiment")
    args = parser.parse_args(argv)
    ticks = args.ticks or (QUICK_TICKS if args.quick else FULL_TICKS)
    block = max(1, min(args.block, ticks))
    cpu = max(os.sched_getaffinity(0))
    with session(True) as report:
        if report.notes:
            print("# real-time set-up, not obtained: " + "; ".join(report.notes))
    print(f"# {ticks} ticks at {PERIOD_NS / 1e6:g} ms per row, in blocks of {block} interleaved "
          f"across the rows (each row sees the same machine), {os.cpu_count()} CPUs; latency in "
          f"µs (wake-up - release); real-time rows: SCHED_FIFO 80, mlockall, CPU {cpu}, GC "
          f"frozen, cpu_dma_latency 0; steal% = hypervisor steal time during the row")  # fmt: skip
    configs, closers = build_configs(cpu, threads=not args.skip_threads)
    done = 0
    try:
        while done < ticks:
            n = min(block, ticks - done)
            for config in list(configs):
                try:
                    run_block(config, n)
                except CyclictestMissing as exc:
                    print(f"# {config.row.name}: {exc}")
                    configs.remove(config)
            done += n
    finally:
        for close in closers:
            close()
    rows = [config.row for config in configs]
    reference = next((r for r in rows if r.name == "cyclictest -p 80"), None)
    baseline = percentiles_us(reference.latency_ns) if reference is not None else None
    for group in dict.fromkeys(row.group for row in rows):
        print(format_rows(group, [r for r in rows if r.group == group], baseline))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
