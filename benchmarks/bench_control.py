"""Per-call cost of the control parts of the tick: interpolators, modality, limits, the link.

Measured in this process, one call at a time with ``perf_counter_ns``, the garbage collector
disabled (as inside the loop), SCHED_OTHER, no CPU pinning:

- each interpolator's ``set_target`` + ``step`` (one period of 2 ms), in three regimes: a new target
  every tick (a sinusoid: Ruckig recalculates every tick, the worst case), a new target every 16
  ticks (a ~30 Hz operator stream; also with the calls 2 ms apart, sleeping between them as the
  loop does, which leaves the caches cold), and a target already reached;
- ``ModalityMachine.target`` and ``clamp_to_limits``;
- ``Link.poll`` against a loopback server: an idle tick (nothing to read), one packet, and a tick
  at the read bound of a burst (16, 32 and 64 KiB = 287, 574, 1149 packets; the burst is in the
  kernel buffers before the polls, which sleep 0.5 ms apart as ticks would); and the packet
  stream alone (``protocol.PacketStream``: feed, take, mark), one by one vs vectorised, from 1 to
  1149 packets.

    python benchmarks/bench_control.py [--quick] [--ticks N]

Figures are printed (p50/p99/max in µs), never asserted. Target of the whole tick: p99 <= 100 µs.
"""

from __future__ import annotations

import argparse
import gc
import math
import socket
import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

REPO_ROOT = Path(__file__).resolve().parent.parent
if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))

from c5g_client.interpolators import INTERPOLATOR_NAMES, make_interpolator  # noqa: E402
from c5g_client.limits import clamp_to_limits  # noqa: E402
from c5g_client.modality import Modality, ModalityMachine  # noqa: E402
from c5g_client.profile import load_profile  # noqa: E402
from lpc.link import DEFAULT_MAX_BYTES_PER_TICK, Link  # noqa: E402
from lpc.stats import percentiles_us  # noqa: E402
from protocol import COMAU_MODES, PACKET_SIZE, Mode, PacketStream, pack  # noqa: E402

PERIOD_S = 0.002
FULL_TICKS = 20_000
QUICK_TICKS = 2_000
# A ~30 Hz operator stream at a 2 ms period.
SPARSE_EVERY_TICKS = 16
# Calls spaced like ticks (sleeping the rest of a 2 ms period): the cost the loop actually sees.
COLD_GAP_S = 0.0018
COLD_TICKS = 2_000


def _row(name: str, samples: list[int]) -> None:
    p = percentiles_us(samples)
    print(
        f"  {name:<44} p50 {p['p50']:7.2f}  p99 {p['p99']:7.2f}  max {p['max']:8.2f} µs"
        f"  (n={len(samples)})"
    )


def _time_calls(call: Callable[[int], object], n: int, gap_s: float = 0.0) -> list[int]:
    """Time ``n`` calls; with ``gap_s``, sleep that long before each (caches go cold, as in a
    loop that sleeps most of its period)."""
    samples = [0] * n
    clock = time.perf_counter_ns
    for k in range(n):
        if gap_s:
            time.sleep(gap_s)
        t0 = clock()
        call(k)
        samples[k] = clock() - t0
    return samples


def bench_interpolators(ticks: int) -> None:
    profile = load_profile()
    home = profile.home_rad
    amplitude = np.array([0.6, 0.4, 0.4, 0.8, -0.5, 1.0])
    # Precomputed targets: the benchmark measures the interpolator, not the target's arithmetic.
    phase = 2.0 * math.pi * 0.5 * PERIOD_S * np.arange(ticks)
    targets = home + np.sin(phase)[:, None] * amplitude
    print(f"interpolators: set_target + step, {ticks} ticks of {PERIOD_S * 1e3:g} ms")
    for name in INTERPOLATOR_NAMES:
        regimes = (
            ("new target every tick", 1),
            ("every 16 ticks", SPARSE_EVERY_TICKS),
            ("reached", 0),
        )
        for regime, every in regimes:
            interp = make_interpolator(name, profile, PERIOD_S)
            interp.reset(home)
            if every == 0:
                interp.set_target(targets[ticks // 4])
                for _ in range(3000):
                    interp.step()

            def call(k: int, interp: object = interp, every: int = every) -> None:
                if every == 0:
                    interp.set_target(targets[ticks // 4])  # type: ignore[attr-defined]
                elif k % every == 0:
                    interp.set_target(targets[k])  # type: ignore[attr-defined]
                interp.step()  # type: ignore[attr-defined]

            _row(f"{name}: {regime}", _time_calls(call, ticks))
            if regime == "every 16 ticks":
                cold = _time_calls(call, min(ticks, COLD_TICKS), gap_s=COLD_GAP_S)
                _row(f"{name}: {regime}, 2 ms apart", cold)


def bench_target_stage(ticks: int) -> None:
    profile = load_profile()
    machine = ModalityMachine()
    machine.enter(Modality.CRCOPEN_POS_ADDITIVE, profile.home_rad)
    values = (1e-4,) * 6
    target = profile.home_rad.copy()
    out = np.zeros(6)
    print("target stage")
    _row(
        "ModalityMachine.target (additive)",
        _time_calls(lambda k: machine.target(values, target, out), ticks),
    )
    outside = profile.position_max_rad + 0.1
    _row(
        "clamp_to_limits (all six clamped)",
        _time_calls(lambda k: clamp_to_limits(outside, profile, out), ticks),
    )


def _packets(first: int, count: int) -> bytes:
    return b"".join(pack(seq, (0.001,) * 6, Mode.JOINTS) for seq in range(first, first + count))


def _stream_batch(stream: PacketStream, data: bytes) -> None:
    """One batch through the stream: a new sequence, feed, take, mark the newest applied."""
    stream.reset()
    stream.feed(data)
    if stream.take() is not None:
        stream.mark_applied()


def bench_scan(ticks: int) -> None:
    print("packet stream alone (no socket): reset, feed, take, mark")
    for count in (1, 8, 24, 25, 287, 1149):
        data = _packets(1, count)
        paths = (False, True) if count <= 287 else (True,)
        for vectorised in paths:
            stream = PacketStream(vectorise_above=0 if vectorised else 10**9)
            samples = _time_calls(
                lambda k, s=stream, d=data: _stream_batch(s, d),
                max(ticks // (10 if count > 100 else 1), 200),
            )
            _row(f"{count} packets, {'vectorised' if vectorised else 'one by one'}", samples)


def _connected_pair(max_bytes_per_tick: int) -> tuple[Link, socket.socket, socket.socket]:
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen(1)
    link = Link(
        "127.0.0.1",
        listener.getsockname()[1],
        modes=COMAU_MODES,
        max_bytes_per_tick=max_bytes_per_tick,
    )
    now = 0
    while not link.connected:
        link.poll(now)
        now += 2_000_000
        time.sleep(0.001)
    conn, _ = listener.accept()
    return link, conn, listener


def bench_link(ticks: int) -> None:
    print("Link.poll on loopback")
    link, conn, listener = _connected_pair(DEFAULT_MAX_BYTES_PER_TICK)
    _row("idle tick (nothing to read)", _time_calls(lambda k: link.poll(0), ticks))
    idle_cold = _time_calls(lambda k: link.poll(0), min(ticks, COLD_TICKS), gap_s=COLD_GAP_S)
    _row("idle tick, 2 ms apart", idle_cold)
    one: list[int] = []
    seq = 1
    for _ in range(min(ticks, 2000)):
        conn.sendall(_packets(seq, 1))
        seq += 1
        while link.counters.bytes_received < (seq - 1) * PACKET_SIZE:
            t0 = time.perf_counter_ns()
            packet = link.poll(0)
            elapsed = time.perf_counter_ns() - t0
            if packet is not None:
                link.mark_applied()
                one.append(elapsed)
    _row("one packet", one)
    link.close()
    conn.close()
    listener.close()
    for bound in (16 * 1024, 32 * 1024, 64 * 1024):
        _bench_bound(bound, max(ticks // 100, 20))


def _bench_bound(bound: int, rounds: int) -> None:
    link, conn, listener = _connected_pair(bound)
    per_tick = bound // PACKET_SIZE
    full: list[int] = []
    seq = 1
    for _ in range(rounds):
        burst = _packets(seq, 4 * per_tick)
        seq += 4 * per_tick
        sender = threading.Thread(target=conn.sendall, args=(burst,))
        sender.start()
        # Let the whole burst reach the kernel buffers first: the polls then compete with nothing.
        sender.join(timeout=0.5)
        target_bytes = link.counters.bytes_received + len(burst)
        while link.counters.bytes_received < target_bytes:
            before = link.counters.bytes_received
            t0 = time.perf_counter_ns()
            packet = link.poll(0)
            elapsed = time.perf_counter_ns() - t0
            if packet is not None:
                link.mark_applied()
            if link.counters.bytes_received - before >= bound:
                full.append(elapsed)
            time.sleep(0.0005)
        sender.join()
    _row(f"tick at the read bound {bound} B = {per_tick} packets", full)
    c = link.counters
    print(f"    received {c.received}, applied {c.applied}, superseded {c.superseded}, "
          f"outstanding {c.outstanding}")  # fmt: skip
    link.close()
    conn.close()
    listener.close()


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--quick", action="store_true", help=f"{QUICK_TICKS} ticks per figure")
    parser.add_argument(
        "--ticks", type=int, default=None, help=f"ticks per figure (default {FULL_TICKS})"
    )
    args = parser.parse_args(argv)
    ticks = args.ticks or (QUICK_TICKS if args.quick else FULL_TICKS)
    gc.collect()
    gc.disable()
    try:
        bench_interpolators(ticks)
        bench_target_stage(ticks)
        bench_scan(ticks)
        bench_link(ticks)
    finally:
        gc.enable()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
