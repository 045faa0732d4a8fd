"""The state stream's cost in the client's tick: the loop with and without observers.

A ``teleop-server --source synthetic`` runs as a process; the loop is built in this process by the
composition root (`lpc.assemble`: the real link, Ruckig and pybullet; the state stream of
``--state-port``), once per variant, on the same connected link and robot, for the same number of
ticks at 2 ms:

- ``off``: no state stream (no ``--state-port``);
- ``0 observers``: the state stream on, nobody connected;
- ``1 observer``: one observer process reading every state and sending an override (100 %) at
  50 Hz, as ``c5g-collision`` does;
- ``4 observers``: four of them.

Observers are separate processes (``--observer HOST:PORT`` runs one), so that their Python never
holds this process's GIL during a tick. Printed per variant: the tick's execution time (p50, p99)
and the state stream's own part (``exec_parts_us.state``: all ticks, and the publish ticks alone,
one in five at 100 Hz), with the p99 added against ``off`` of the same run.

    python benchmarks/bench_state_stream.py [--quick] [--rounds N] [--block-s S] [--rate-hz 100]

Blocks of the four variants are interleaved (each round starts one later), the loop under the
real-time set-up (SCHED_FIFO on the last CPU where allowed), the server and the observers off
its CPU.

Target (issue): at most 10 us p99 added at 100 Hz with one observer. Figures are printed, never
asserted.
"""

from __future__ import annotations

import argparse
import os
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

REPO_ROOT = Path(__file__).resolve().parent.parent
if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))

from c5g_client.config import ClientConfig  # noqa: E402
from c5g_client.kit import ComauKit  # noqa: E402
from lpc.assembly import Assembled, assemble  # noqa: E402
from lpc.link import Link  # noqa: E402
from lpc.realtime import RealtimeSettings, realtime_session  # noqa: E402
from lpc.stats import PARTS  # noqa: E402
from measurement.processes import free_port, wait_for_listener  # noqa: E402
from protocol.state import OverrideMessage, encode_override, state_reader  # noqa: E402

PERIOD_MS = 2.0
OBSERVER_OVERRIDE_HZ = 50.0
CONNECT_TIMEOUT_S = 20.0
VARIANTS = (("off", None), ("0 observers", 0), ("1 observer", 1), ("4 observers", 4))
TARGET_ADDED_P99_US = 10.0


def observe(address: str) -> int:
    """One observer: read every state, send an override (100 %) at 50 Hz, until the end."""
    host, _, port = address.rpartition(":")
    sock = socket.create_connection((host, int(port)), timeout=10)
    sock.settimeout(1.0 / OBSERVER_OVERRIDE_HZ)
    reader = state_reader()
    seq = 0
    next_send = time.monotonic()
    while True:
        try:
            data = sock.recv(65536)
        except TimeoutError:
            data = None
        except OSError:
            return 0
        if data == b"":
            return 0
        if data:
            reader.feed(data)
            while reader.next_message() is not None:
                pass
        if time.monotonic() >= next_send:
            seq += 1
            try:
                sock.sendall(encode_override(OverrideMessage(seq=seq, override_pct=100.0)))
            except OSError:
                return 0
            next_send += 1.0 / OBSERVER_OVERRIDE_HZ


def _pct(values: np.ndarray, q: float) -> float:
    return float(np.percentile(values, q)) / 1000.0 if values.size else 0.0


def _off_cpu(cpu: int) -> Callable[[], None]:
    others = set(os.sched_getaffinity(0)) - {cpu}

    def pin() -> None:
        if others:
            os.sched_setaffinity(0, others)

    return pin


def run_variant(
    shared: Assembled[Any, Any],
    count: int | None,
    rate_hz: float,
    cpu: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, int]:
    """One block on the shared link and robot, its loop (and with `count` observers, its state
    stream) built by the root: (exec ns, state part ns, state part ns of the publish ticks, sent,
    dropped)."""
    config = shared.config
    if count is not None:
        config = config.model_validate(
            {**config.model_dump(), "state_port": free_port(), "state_rate_hz": rate_hz}
        )
    assembled = assemble(
        config, shared.robot, link=shared.parts.link, sim=shared.parts.sim
    )  # closes only its state stream: the link and the robot are the shared ones
    observers: list[subprocess.Popen[bytes]] = []
    with assembled:
        state, loop = assembled.parts.state, assembled.loop
        if state is not None:
            observers = [
                subprocess.Popen(
                    [sys.executable, __file__, "--observer", f"127.0.0.1:{state.port}"],
                    start_new_session=True,
                    preexec_fn=_off_cpu(cpu),
                )
                for _ in range(count or 0)
            ]
            wait_until = time.monotonic() + CONNECT_TIMEOUT_S
            while state.observers < len(observers) and time.monotonic() < wait_until:
                state.poll(1, 0, time.monotonic_ns(), 0, "CRCOPEN_LISTEN", 0, 0)
                time.sleep(0.01)
        try:
            loop.run()
        finally:
            assembled.close()
            for process in observers:
                try:
                    process.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    process.kill()
    log = loop.recorder.log()
    exec_ns = (log.end_ns - log.start_ns).astype(np.int64)
    state_ns = log.part_ns[:, PARTS.index("state")].astype(np.int64)
    every = state.publish_every_ticks if state is not None else 1
    publish = state_ns[np.arange(len(log)) % every == 0] if state is not None else state_ns[:0]
    sent = state.messages_sent if state is not None else 0
    dropped = state.dropped_slow if state is not None else 0
    return exec_ns, state_ns, publish, sent, dropped


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="2 rounds of 2 s per variant")
    parser.add_argument("--rounds", type=int, default=None, help="rounds (4)")
    parser.add_argument("--block-s", type=float, default=None, help="seconds per block (5)")
    parser.add_argument("--rate-hz", type=float, default=100.0, help="--state-rate-hz (100)")
    parser.add_argument("--cpu", type=int, default=None, help="the loop's CPU (the last)")
    parser.add_argument("--no-realtime", dest="realtime", action="store_false",
                        help="no SCHED_FIFO for the loop")  # fmt: skip
    parser.add_argument("--observer", default=None, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.observer:
        return observe(args.observer)
    rounds = args.rounds or (2 if args.quick else 4)
    block_s = args.block_s or (2.0 if args.quick else 5.0)
    cpu = args.cpu if args.cpu is not None else max(os.sched_getaffinity(0))
    port = free_port()
    server = subprocess.Popen(
        [sys.executable, "-m", "teleop_server", "--source", "synthetic", "--port", str(port),
         "--log-level", "WARNING"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
        preexec_fn=_off_cpu(cpu),
    )  # fmt: skip
    results: dict[str, list[tuple[np.ndarray, np.ndarray, np.ndarray, int, int]]] = {
        name: [] for name, _ in VARIANTS
    }
    try:
        if not wait_for_listener(port, server, CONNECT_TIMEOUT_S):
            print(f"teleop-server did not listen on port {port}", file=sys.stderr)
            return 1
        config = ClientConfig(port=port, period_ms=PERIOD_MS, duration_s=block_s)
        shared = assemble(config, ComauKit.from_config(config))  # the link and robot of all
        link = shared.parts.link
        assert isinstance(link, Link)
        deadline = time.monotonic() + CONNECT_TIMEOUT_S
        while not link.connected and time.monotonic() < deadline:
            link.poll(time.monotonic_ns())
            time.sleep(0.001)

        print(f"# bench_state_stream: {rounds} rounds of {block_s:g} s per variant at "
              f"{PERIOD_MS:g} ms, state stream {args.rate_hz:g} Hz, loop CPU {cpu}, "
              f"load average {os.getloadavg()[0]:.2f}")  # fmt: skip
        with realtime_session(RealtimeSettings(realtime=args.realtime, cpu=cpu)) as sched:
            print(f"# scheduling {sched.policy} {sched.priority}; "
                  f"{'; '.join(sched.notes) or 'complete'}")  # fmt: skip
            for r in range(rounds):
                for i in range(len(VARIANTS)):  # each round starts one variant later
                    name, count = VARIANTS[(i + r) % len(VARIANTS)]
                    results[name].append(run_variant(shared, count, args.rate_hz, cpu))
        shared.close()
    finally:
        server.terminate()
        server.wait(timeout=10)
    print(f"{'variant':<13} {'exec p50':>9} {'exec p99':>9} {'state p50':>10} {'state p99':>10} "
          f"{'publish p50':>12} {'publish p99':>12}  sent/dropped  (us)")  # fmt: skip
    merged = {}
    for name, blocks in results.items():
        exec_ns = np.concatenate([b[0] for b in blocks])
        state_ns = np.concatenate([b[1] for b in blocks])
        publish = np.concatenate([b[2] for b in blocks])
        sent, dropped = sum(b[3] for b in blocks), sum(b[4] for b in blocks)
        merged[name] = (exec_ns, state_ns)
        print(f"{name:<13} {_pct(exec_ns, 50):9.1f} {_pct(exec_ns, 99):9.1f} "
              f"{_pct(state_ns, 50):10.2f} {_pct(state_ns, 99):10.2f} {_pct(publish, 50):12.2f} "
              f"{_pct(publish, 99):12.2f}  {sent}/{dropped}")  # fmt: skip
    off_exec, off_state = merged["off"]
    one_exec, one_state = merged["1 observer"]
    added = _pct(one_state, 99) - _pct(off_state, 99)
    ratio = _pct(one_exec, 99) / max(_pct(off_exec, 99), 1e-9)
    print(f"one observer at {args.rate_hz:g} Hz: the state part's p99 {added:+.2f} us against "
          f"off (target <= {TARGET_ADDED_P99_US:g} us); whole tick p99 {_pct(one_exec, 99):.1f} "
          f"us against {_pct(off_exec, 99):.1f} us off, ratio {ratio:.2f} (machine noise "
          "included)")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
