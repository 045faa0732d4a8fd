"""Server frame-to-socket latency: 30 Hz, 1 kHz and as fast as possible, 1 and 8 clients,
uvloop and the default asyncio loop side by side. Prints figures, asserts nothing.

For every case a real `teleop-server --once --send-log FILE` runs in its own process and a reader
process (this script with `--reader`) connects the clients as real sockets and reads everything.

- ``send p50/p99/max``: ``sent_ns - frame_ns`` from the send log: the frame entering the pipeline
  to its packet's bytes handed to the transport of every client (retarget, filter, pack, fan-out).
- ``recv p50/p99``: the frame entering the pipeline to the *last* client's ``recv()`` returning it
  in the reader process (same machine, same monotonic clock): what a client really sees.
- ``late p99``: realtime pacing, how late frames entered the pipeline against their absolute
  deadlines ``start + k * period`` (a lower bound: the start is the latest one no frame beats).
- ``lost``: packets a client did not receive (dropped for a slow reader), worst client.

Sources: 30 Hz is the synthetic operator; 1 kHz and "max" replay a JSON Lines recording of it made
once at 1 kHz (the synthetic generator itself costs most of a millisecond per frame, which is not
the server's latency and would not leave a 1 kHz source any headroom).

    python benchmarks/bench_server.py [--quick] [--loops uvloop,asyncio] [--clients 1,8]
                                      [--rt-priority N]   (server and reader under SCHED_FIFO)
"""

from __future__ import annotations

import argparse
import contextlib
import os
import selectors
import socket
import struct
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import cast

import numpy as np
import numpy.typing as npt

from measurement.processes import free_port
from protocol import PACKET_SIZE

_SEQ = struct.Struct("<Q")
CONNECT_TIMEOUT_S = 30.0
RUN_TIMEOUT_S = 300.0


@dataclass(frozen=True, slots=True, kw_only=True)
class Case:
    label: str
    rate_hz: float
    pace: str
    packets: int
    source: str  # "synthetic" or "recording"


@dataclass(frozen=True, slots=True, kw_only=True)
class Result:
    loop: str
    case: Case
    clients: int
    produced: int
    lost: int
    send_us: tuple[float, float, float]
    recv_us: tuple[float, float]
    late_p99_us: float | None
    rate_achieved_hz: float


def _cases(quick: bool) -> list[Case]:
    slow_s, fast_s, burst = (4.0, 2.0, 3000) if quick else (10.0, 5.0, 20000)
    return [
        Case(label="30 Hz", rate_hz=30.0, pace="realtime", packets=int(30 * slow_s),
             source="synthetic"),
        Case(label="1 kHz", rate_hz=1000.0, pace="realtime", packets=int(1000 * fast_s),
             source="recording"),
        Case(label="max", rate_hz=1000.0, pace="none", packets=burst, source="recording"),
    ]  # fmt: skip


def _make_recording(path: Path, frames: int) -> None:
    from teleop_server.sources import open_source, write_jsonl

    source = open_source("synthetic", rate_hz=1000.0, duration_s=frames / 1000.0)
    write_jsonl(source.frames(), path)


# --- the reader process ----------------------------------------------------------------------


def _reader(port: int, clients: int, expected: int, out: Path, rt_priority: int) -> int:
    """Connect `clients` sockets, read until every one is closed, save per-seq receive times."""
    if rt_priority:
        with contextlib.suppress(AttributeError, OSError):
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(rt_priority))
    deadline = time.monotonic() + CONNECT_TIMEOUT_S
    socks: list[socket.socket] = []
    while len(socks) < clients:
        sock = socket.socket()
        try:
            sock.connect(("127.0.0.1", port))
        except OSError:
            sock.close()
            if time.monotonic() > deadline:
                print(f"reader: cannot connect to port {port}", file=sys.stderr)
                return 1
            time.sleep(0.02)
            continue
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        socks.append(sock)
    recv_ns = np.zeros((clients, expected + 1), dtype=np.int64)
    selector = selectors.DefaultSelector()
    pending = {}
    for index, sock in enumerate(socks):
        sock.setblocking(False)
        selector.register(sock, selectors.EVENT_READ, index)
        pending[index] = bytearray()
    open_count = clients
    clock = time.monotonic_ns
    while open_count:
        for key, _ in selector.select(timeout=RUN_TIMEOUT_S):
            index = key.data
            sock = cast(socket.socket, key.fileobj)
            data = sock.recv(1 << 16)
            now = clock()
            if not data:
                selector.unregister(sock)
                sock.close()
                open_count -= 1
                continue
            buffer = pending[index]
            buffer += data
            whole = len(buffer) - len(buffer) % PACKET_SIZE
            row = recv_ns[index]
            for offset in range(0, whole, PACKET_SIZE):
                (seq,) = _SEQ.unpack_from(buffer, offset)
                if seq <= expected:
                    row[seq] = now
            del buffer[:whole]
    np.save(out, recv_ns)
    return 0


# --- one case --------------------------------------------------------------------------------


def _percentiles(values: npt.NDArray[np.float64], qs: Sequence[float]) -> tuple[float, ...]:
    if values.size == 0:
        return tuple(float("nan") for _ in qs)
    return tuple(float(v) for v in np.percentile(values, qs))


def _run_case(
    loop: str, case: Case, clients: int, recording: Path, work: Path, rt_priority: int
) -> Result:
    port = free_port()
    send_log = work / f"send-{loop}-{case.pace}-{case.rate_hz:g}-{clients}.log"
    recv_file = work / f"recv-{loop}-{case.pace}-{case.rate_hz:g}-{clients}.npy"
    source = [
        "--source", "synthetic" if case.source == "synthetic" else str(recording),
        "--rate", f"{case.rate_hz:g}", "--duration", f"{case.packets / case.rate_hz:g}",
    ]  # fmt: skip
    server_cmd = [
        sys.executable, "-m", "teleop_server", *source, "--pace", case.pace, "--once",
        "--wait-clients", str(clients), "--send-log", str(send_log), "--loop", loop,
        "--port", str(port), "--log-level", "WARNING", "--rt-priority", str(rt_priority),
    ]  # fmt: skip
    reader_cmd = [
        sys.executable, __file__, "--reader", "--port", str(port), "--clients", str(clients),
        "--expected", str(case.packets), "--out", str(recv_file),
        "--rt-priority", str(rt_priority),
    ]  # fmt: skip
    server = subprocess.Popen(server_cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    reader = subprocess.Popen(reader_cmd)
    try:
        reader.wait(timeout=RUN_TIMEOUT_S)
        _, err = server.communicate(timeout=RUN_TIMEOUT_S)
    finally:
        for process in (reader, server):
            if process.poll() is None:
                process.kill()
                process.wait()
    if server.returncode != 0 or reader.returncode != 0:
        raise RuntimeError(f"case {loop} {case.label} x{clients} failed: {err.decode()[-500:]}")
    rows = np.loadtxt(send_log, dtype=np.int64, ndmin=2)
    seq, frame_ns, sent_ns = rows[:, 0], rows[:, 1], rows[:, 2]
    send_us = (sent_ns - frame_ns) / 1e3
    recv_ns = np.load(recv_file)[:, : case.packets + 1]
    valid = seq <= case.packets
    got = recv_ns[:, seq[valid]]
    received_by_all = np.all(got > 0, axis=0)
    last_recv = got.max(axis=0)[received_by_all]
    recv_us = (last_recv - frame_ns[valid][received_by_all]) / 1e3
    lost = int(len(seq) - np.count_nonzero(got > 0, axis=1).min())
    late: float | None = None
    if case.pace == "realtime" and len(frame_ns) > 1:
        period_ns = 1e9 / case.rate_hz
        # The deadlines are start + k * period; the start is not logged, so take the latest
        # start consistent with every frame (no frame early): a lower bound on the lateness.
        schedule = np.arange(len(frame_ns)) * period_ns
        start = np.min(frame_ns - schedule)
        late = float(np.percentile((frame_ns - start - schedule) / 1e3, 99))
    span_s = (sent_ns[-1] - frame_ns[0]) / 1e9 if len(seq) > 1 else float("nan")
    p50, p99, pmax = _percentiles(send_us, (50, 99, 100))
    r50, r99 = _percentiles(recv_us, (50, 99))
    return Result(
        loop=loop,
        case=case,
        clients=clients,
        produced=len(seq),
        lost=lost,
        send_us=(p50, p99, pmax),
        recv_us=(r50, r99),
        late_p99_us=late,
        rate_achieved_hz=(len(seq) - 1) / span_s if span_s > 0 else float("nan"),
    )


def _print_table(results: Sequence[Result]) -> None:
    header = (
        f"{'loop':<8} {'rate':>6} {'clients':>7} {'packets':>7} {'lost':>6} "
        f"{'send p50':>9} {'p99':>8} {'max':>8} {'recv p50':>9} {'p99':>8} "
        f"{'late p99':>9} {'achieved':>9}"
    )
    print(header)
    print("-" * len(header))
    for r in results:
        late = f"{r.late_p99_us:9.0f}" if r.late_p99_us is not None else f"{'-':>9}"
        print(
            f"{r.loop:<8} {r.case.label:>6} {r.clients:>7} {r.produced:>7} {r.lost:>6} "
            f"{r.send_us[0]:9.1f} {r.send_us[1]:8.1f} {r.send_us[2]:8.0f} "
            f"{r.recv_us[0]:9.1f} {r.recv_us[1]:8.1f} {late} {r.rate_achieved_hz:8.0f}/s"
        )
    print("latencies in µs; send = frame in pipeline -> bytes handed to every client's transport;")
    print("recv = frame in pipeline -> last client's recv() returned it (other process)")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0] if __doc__ else None)
    parser.add_argument("--quick", action="store_true", help="shorter runs (about a minute)")
    parser.add_argument("--loops", default="uvloop,asyncio", help="event loops to compare")
    parser.add_argument("--clients", default="1,8", help="client counts to run")
    parser.add_argument(
        "--rt-priority", type=int, default=0, help="run the servers under SCHED_FIFO at N"
    )
    parser.add_argument("--reader", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--port", type=int, help=argparse.SUPPRESS)
    parser.add_argument("--expected", type=int, help=argparse.SUPPRESS)
    parser.add_argument("--out", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.reader:
        return _reader(args.port, int(args.clients), args.expected, args.out, args.rt_priority)
    loops = [name.strip() for name in args.loops.split(",") if name.strip()]
    client_counts = [int(n) for n in args.clients.split(",")]
    cases = _cases(args.quick)
    load = os.getloadavg()
    print(
        f"bench_server: {os.cpu_count()} CPUs, load average {load[0]:.2f} {load[1]:.2f}; "
        f"{'quick' if args.quick else 'full'} run"
        + (f"; servers under SCHED_FIFO {args.rt_priority}" if args.rt_priority else "")
    )
    results: list[Result] = []
    with tempfile.TemporaryDirectory(prefix="bench-server-") as tmp:
        work = Path(tmp)
        recording = work / "synthetic-1khz.jsonl"
        _make_recording(recording, max(c.packets for c in cases if c.source == "recording"))
        for case in cases:
            for clients in client_counts:
                for loop in loops:
                    results.append(
                        _run_case(loop, case, clients, recording, work, args.rt_priority)
                    )
                    print(f"  done: {loop} {case.label} x{clients}", file=sys.stderr)
    _print_table(results)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
