"""Wake-up latency of the ways to run a 2 ms loop in Python, against cyclictest in the same run.

For each method (plain relative sleep, plain sleep to an absolute deadline, clock_nanosleep with
TIMER_ABSTIME, timerfd, clock_nanosleep + spin with a few margins), without and with the real-time
set-up (SCHED_FIFO 80, mlockall, pinned to the last CPU, GC frozen, /dev/cpu_dma_latency 0), it runs
N ticks of an empty loop and prints p50/p99/p999/max wake-up latency (µs), the CPU use (process
time / wall time), the hypervisor's steal time during the row and the ratios of p99 and max against
cyclictest. Then the GIL experiment: the best method with a second thread in the interpreter
that is CPU-bound, or I/O-bound (blocked in ``recv_into`` on a loopback UDP stream).

Figures, not assertions: ``python benchmarks/bench_timer.py [--quick] [--ticks N]``.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import socket
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from c5g_client.realtime import RealtimeSettings, SchedulingReport, realtime_session
from c5g_client.stats import percentiles_us
from c5g_client.timer import Method, PeriodicTimer
from measurement.percentiles import cyclictest_command, run_cyclictest

PERIOD_NS = 2_000_000
FULL_TICKS = 10_000
QUICK_TICKS = 1_000
SPIN_MARGINS_NS = (50_000, 100_000, 200_000)
UDP_RATE_HZ = 1_000  # the I/O-bound thread's input: about the server's packet rate, doubled


@dataclass(frozen=True, slots=True, kw_only=True)
class Row:
    name: str
    sched: str
    latency_ns: NDArray[np.int64]
    cpu_fraction: float
    skipped: int
    steal_fraction: float = float("nan")


def cpu_jiffies() -> tuple[int, int]:
    """(steal, total) of all CPUs from /proc/stat: the time the hypervisor ran something else."""
    try:
        fields = Path("/proc/stat").read_text().splitlines()[0].split()[1:]
    except OSError:
        return 0, 0
    values = [int(v) for v in fields[:8]]
    return (values[7] if len(values) > 7 else 0), sum(values)


@contextlib.contextmanager
def steal_meter() -> Iterator[list[float]]:
    """Yields a list that holds the steal fraction of the block once it is done."""
    result: list[float] = []
    steal0, total0 = cpu_jiffies()
    yield result
    steal1, total1 = cpu_jiffies()
    result.append((steal1 - steal0) / (total1 - total0) if total1 > total0 else float("nan"))


def run_timer(timer: PeriodicTimer, ticks: int) -> tuple[NDArray[np.int64], float, int]:
    latency = np.empty(ticks, dtype=np.int64)
    now = time.monotonic_ns
    cpu0, wall0 = time.process_time_ns(), now()
    timer.start(now() + timer.period_ns)
    for i in range(ticks):
        release = timer.wait()
        latency[i] = now() - release
    cpu, wall = time.process_time_ns() - cpu0, now() - wall0
    return latency, cpu / wall, timer.skipped_releases


def run_relative_sleep(period_ns: int, ticks: int) -> tuple[NDArray[np.int64], float, int]:
    """``time.sleep(period)`` after each tick: the latency is the overshoot of each sleep (the
    schedule itself drifts by that much every tick, reported separately)."""
    latency = np.empty(ticks, dtype=np.int64)
    now = time.monotonic_ns
    period_s = period_ns / 1e9
    cpu0, wall0 = time.process_time_ns(), now()
    for i in range(ticks):
        before = now()
        time.sleep(period_s)
        latency[i] = now() - before - period_ns
    cpu, wall = time.process_time_ns() - cpu0, now() - wall0
    return latency, cpu / wall, 0


def session(rt: bool) -> contextlib.AbstractContextManager[SchedulingReport]:
    return realtime_session(RealtimeSettings(realtime=rt))


def sched_name(report: SchedulingReport) -> str:
    if report.policy == "SCHED_OTHER":
        return "other"
    extra = "+mlock" if report.mlockall else ""
    extra += "+dma0" if report.cpu_dma_latency_us == 0 else ""
    return f"fifo{report.priority}{extra}"


def measure_methods(ticks: int, rt: bool) -> list[Row]:
    configs: list[tuple[str, Method | None, int]] = [
        ("sleep (relative)", None, 0),
        ("sleep (absolute)", "sleep", 0),
        ("clock_nanosleep", "nanosleep", 0),
        ("timerfd", "timerfd", 0),
    ]
    configs += [(f"nanosleep+spin {m // 1000}us", "nanosleep+spin", m) for m in SPIN_MARGINS_NS]
    rows = []
    for name, method, spin_ns in configs:
        with steal_meter() as steal, session(rt) as report:
            if method is None:
                latency, cpu, skipped = run_relative_sleep(PERIOD_NS, ticks)
            else:
                timer = PeriodicTimer(PERIOD_NS, method=method, spin_ns=spin_ns)
                latency, cpu, skipped = run_timer(timer, ticks)
                close = getattr(timer.clock, "close", None)
                if close is not None:
                    close()
        rows.append(Row(name=name, sched=sched_name(report), latency_ns=latency,
                        cpu_fraction=cpu, skipped=skipped, steal_fraction=steal[0]))  # fmt: skip
    return rows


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
    payload = bytes(57)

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


def measure_threads(ticks: int, method: Method, spin_ns: int) -> list[Row]:
    rows = []
    cases: list[tuple[str, Callable[[], contextlib.AbstractContextManager[None]], float | None]] = [
        ("alone", contextlib.nullcontext, None),
        ("+ CPU-bound thread", cpu_bound_thread, None),
        ("+ CPU-bound thread, switchinterval 0.1 ms", cpu_bound_thread, 1e-4),
        ("+ I/O-bound thread", io_bound_thread, None),
    ]
    for name, background, switch_s in cases:
        previous_switch = sys.getswitchinterval()
        if switch_s is not None:
            sys.setswitchinterval(switch_s)
        try:
            # The second thread starts before the real-time set-up: it stays SCHED_OTHER.
            with steal_meter() as steal, background(), session(True) as report:
                timer = PeriodicTimer(PERIOD_NS, method=method, spin_ns=spin_ns)
                latency, cpu, skipped = run_timer(timer, ticks)
        finally:
            sys.setswitchinterval(previous_switch)
        rows.append(Row(name=name, sched=sched_name(report), latency_ns=latency,
                        cpu_fraction=cpu, skipped=skipped, steal_fraction=steal[0]))  # fmt: skip
    return rows


def format_rows(title: str, rows: Sequence[Row], baseline: dict[str, float] | None) -> str:
    head = (f"{'method':<44} {'sched':<18} {'p50':>7} {'p99':>7} {'p999':>7} {'max':>8} "
            f"{'cpu%':>5} {'skip':>5} {'steal%':>6} {'p99/ct':>6} {'max/ct':>6}")  # fmt: skip
    lines = [f"== {title}", head, "-" * len(head)]
    for row in rows:
        p = percentiles_us(row.latency_ns)
        if baseline:
            ratios = f"{p['p99'] / baseline['p99']:>6.2f} {p['max'] / baseline['max']:>6.2f}"
        else:
            ratios = f"{'-':>6} {'-':>6}"
        lines.append(
            f"{row.name:<44} {row.sched:<18} {p['p50']:>7.1f} {p['p99']:>7.1f} {p['p999']:>7.1f} "
            f"{p['max']:>8.1f} {100 * row.cpu_fraction:>5.1f} {row.skipped:>5} "
            f"{100 * row.steal_fraction:>6.1f} {ratios}"
        )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help=f"{QUICK_TICKS} ticks per row")
    parser.add_argument("--ticks", type=int, default=None, help=f"default {FULL_TICKS}")
    parser.add_argument("--skip-threads", action="store_true", help="no GIL experiment")
    args = parser.parse_args(argv)
    ticks = args.ticks or (QUICK_TICKS if args.quick else FULL_TICKS)
    cpu = max(os.sched_getaffinity(0))
    with session(True) as report:
        obtained = report
    if obtained.notes:
        print("# real-time set-up, not obtained: " + "; ".join(obtained.notes))
    print(f"# {ticks} ticks at {PERIOD_NS / 1e6:g} ms per row, {os.cpu_count()} CPUs, "
          f"latency in µs (wake-up - release), real-time rows pinned to CPU {cpu}")  # fmt: skip

    command = cyclictest_command(interval_us=PERIOD_NS // 1000, loops=ticks, priority=80, cpu=cpu)
    with steal_meter() as steal:
        cyclic = run_cyclictest(command, timeout_s=ticks * PERIOD_NS / 1e9 * 3 + 30)
    baseline: dict[str, float] | None = None
    if isinstance(cyclic, str):
        print(f"# cyclictest: {cyclic}")
    else:
        baseline = cyclic.percentiles_us()
        print(format_rows(f"baseline: {' '.join(command)}",
                          [Row(name="cyclictest", sched="fifo80+mlock+dma0",
                               latency_ns=cyclic.latency_ns, cpu_fraction=float("nan"),
                               skipped=0, steal_fraction=steal[0])], baseline))  # fmt: skip

    for rt in (False, True):
        rows = measure_methods(ticks, rt)
        label = "with the real-time set-up" if rt else "SCHED_OTHER, nothing else"
        print(format_rows(f"methods, {label}", rows, baseline), flush=True)

    if not args.skip_threads:
        rows = measure_threads(ticks, "nanosleep+spin", 100_000)
        print(format_rows("a second thread in the interpreter (nanosleep+spin 100us, real-time)",
                          rows, baseline))  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
