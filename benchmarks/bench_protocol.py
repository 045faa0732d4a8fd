"""Throughput of the 57-byte codec: encode, decode, the packet stream, bulk numpy decode.

Each figure is the median over repeats of a timed batch, in ns per packet and packets per second,
beside raw ``struct`` on the same bytes as the baseline (what validation and the Packet value cost).
Targets of the protocol: decode with validation within 2x raw ``struct.unpack``; bulk decode at
20 M packets/s or more. Printed only; nothing here asserts a time. Batches are short (1000
packets, well under a scheduler slice) and many, so that a preemption on a shared machine spoils
single samples, which the median ignores, rather than whole figures.

    python benchmarks/bench_protocol.py [--quick] [--packets N] [--repeats R]
"""

from __future__ import annotations

import argparse
import gc
import platform
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from protocol import (
    PACKET_SIZE,
    PACKET_STRUCT,
    Mode,
    Packet,
    PacketStream,
    decode,
    decode_many,
    encode,
    pack,
    valid_mask,
)
from protocol.packet import packet_of_fields

# A TCP read of a busy stream: the client's per-tick recv buffer is of this order.
RECV_CHUNK_BYTES = 4096
DECODE_TARGET_RATIO = 2.0  # decode with validation vs raw struct.unpack
BULK_TARGET_PACKETS_PER_S = 20e6
# Short batches, many of them: a preemption spoils one sample, and the median ignores it.
DEFAULT_PACKETS = 1_000
DEFAULT_REPEATS = 201
QUICK_PACKETS = 500
QUICK_REPEATS = 31
ONE_PER_FEED_DIVISOR = 10
# Bulk decode is fast: more packets per batch so the timer's resolution does not dominate.
BULK_SCALE = 10


@dataclass(frozen=True, slots=True, kw_only=True)
class Figure:
    name: str
    ns_per_packet: float
    baseline: str | None = None
    """Name of the raw-struct figure this one is compared with (the "vs raw" column)."""

    @property
    def packets_per_s(self) -> float:
        return 1e9 / self.ns_per_packet


@dataclass(frozen=True, slots=True, kw_only=True)
class Operation:
    name: str
    run: Callable[[], object]
    packets: int
    baseline: str | None = None


def time_interleaved(operations: Sequence[Operation], repeats: int) -> list[Figure]:
    """Median ns per packet of each operation over `repeats` rounds.

    Each round times every operation once, one after the other, so a slow spell of a shared
    machine hits an operation and its baseline alike and the ratios stay meaningful. The garbage
    collector is off while timing: its pauses belong to the application, not to the codec.
    """
    for operation in operations:
        operation.run()  # warm-up: caches, allocator, lazily built structures
    samples: dict[str, list[float]] = {operation.name: [] for operation in operations}
    gc_was_enabled = gc.isenabled()
    gc.disable()
    try:
        for _ in range(repeats):
            for operation in operations:
                start = time.perf_counter_ns()
                operation.run()
                elapsed_ns = time.perf_counter_ns() - start
                samples[operation.name].append(elapsed_ns / operation.packets)
    finally:
        if gc_was_enabled:
            gc.enable()
    return [
        Figure(
            name=operation.name,
            ns_per_packet=statistics.median(samples[operation.name]),
            baseline=operation.baseline,
        )
        for operation in operations
    ]


def make_packets(count: int) -> list[Packet]:
    modes = (Mode.JOINTS, Mode.CARTESIAN)
    return [
        Packet(seq=seq, values=tuple(seq * 1e-3 + k for k in range(6)), mode=modes[seq % 2])
        for seq in range(1, count + 1)
    ]


def measure(packet_count: int, repeats: int) -> list[Figure]:
    packets = make_packets(packet_count)
    wires = [encode(p) for p in packets]
    stream = b"".join(wires)
    raw_fields = [PACKET_STRUCT.unpack(w) for w in wires]
    fields = [(p.seq, p.values, p.mode) for p in packets]
    raw_pack_, unpack = PACKET_STRUCT.pack, PACKET_STRUCT.unpack
    chunks = [stream[i : i + RECV_CHUNK_BYTES] for i in range(0, len(stream), RECV_CHUNK_BYTES)]
    bulk_stream = stream * BULK_SCALE

    def raw_pack() -> None:
        for raw in raw_fields:
            raw_pack_(*raw)

    def run_encode() -> None:
        for p in packets:
            encode(p)

    def run_pack() -> None:
        for seq, values, mode in fields:
            pack(seq, values, mode)

    def raw_unpack() -> None:
        for w in wires:
            unpack(w)

    def run_decode() -> None:
        for w in wires:
            decode(w)

    def run_unchecked() -> None:
        """decode's floor: unpack and build the Packet, without any check."""
        for w in wires:
            packet_of_fields(unpack(w))

    def run_stream(pieces: Sequence[bytes]) -> Callable[[], None]:
        """Feed, take the newest, mark it: what a receiver does per read."""

        def run() -> None:
            stream = PacketStream()
            for piece in pieces:
                stream.feed(piece)
                if stream.take() is not None:
                    stream.mark_applied()

        return run

    def raw_stream_unpack() -> None:
        unpack_from = PACKET_STRUCT.unpack_from
        for offset in range(0, len(stream), PACKET_SIZE):
            unpack_from(stream, offset)

    def run_bulk() -> None:
        decode_many(bulk_stream)

    def run_bulk_validated() -> None:
        valid_mask(decode_many(bulk_stream))

    n, bulk_n = packet_count, packet_count * BULK_SCALE
    operations = [
        Operation(name="struct.pack", run=raw_pack, packets=n),
        Operation(name="encode", run=run_encode, packets=n, baseline="struct.pack"),
        Operation(name="pack (unvalidated)", run=run_pack, packets=n, baseline="struct.pack"),
        Operation(name="struct.unpack", run=raw_unpack, packets=n),
        Operation(name="decode", run=run_decode, packets=n, baseline="struct.unpack"),
        Operation(
            name="unpack + Packet, no checks",
            run=run_unchecked,
            packets=n,
            baseline="struct.unpack",
        ),
        Operation(name="struct.unpack_from", run=raw_stream_unpack, packets=n),
        Operation(
            name=f"stream, {RECV_CHUNK_BYTES} B feeds",
            run=run_stream(chunks),
            packets=n,
            baseline="struct.unpack_from",
        ),
        Operation(
            name="stream, one packet per feed",
            # A take per packet costs ~10x a packet of a big feed: fewer, to keep the batch short.
            run=run_stream(wires[: max(1, n // ONE_PER_FEED_DIVISOR)]),
            packets=max(1, n // ONE_PER_FEED_DIVISOR),
            baseline="struct.unpack_from",
        ),
        Operation(name="bulk decode_many", run=run_bulk, packets=bulk_n),
        Operation(name="bulk decode_many + valid_mask", run=run_bulk_validated, packets=bulk_n),
    ]
    return time_interleaved(operations, repeats)


def print_figures(figures: Sequence[Figure], packet_count: int, repeats: int) -> None:
    by_name = {f.name: f for f in figures}
    print(
        f"protocol codec: {packet_count} packets per batch (bulk: x{BULK_SCALE}), "
        f"median of {repeats} interleaved rounds, GC off while timed; "
        f"Python {platform.python_version()} on {platform.machine()}"
    )
    header = f"{'operation':<32} {'ns/packet':>10} {'packets/s':>14} {'vs raw':>8}"
    print(header)
    print("-" * len(header))
    for figure in figures:
        ratio = ""
        if figure.baseline is not None:
            base = by_name[figure.baseline]
            ratio = f"{figure.ns_per_packet / base.ns_per_packet:.2f}x"
        print(
            f"{figure.name:<32} {figure.ns_per_packet:>10.1f} "
            f"{figure.packets_per_s:>14,.0f} {ratio:>8}"
        )
    decode_ns = by_name["decode"].ns_per_packet
    unpack_ns = by_name["struct.unpack"].ns_per_packet
    decode_ratio = decode_ns / unpack_ns
    bulk_rate = by_name["bulk decode_many"].packets_per_s
    print(
        f"decode {decode_ns:.0f} ns vs struct.unpack {unpack_ns:.0f} ns: {decode_ratio:.2f}x "
        f"(target <= {DECODE_TARGET_RATIO:.0f}x: "
        f"{'met' if decode_ratio <= DECODE_TARGET_RATIO else 'NOT met'}); "
        f"bulk: {bulk_rate / 1e6:.1f} M packets/s "
        f"(target >= {BULK_TARGET_PACKETS_PER_S / 1e6:.0f} M: "
        f"{'met' if bulk_rate >= BULK_TARGET_PACKETS_PER_S else 'NOT met'})"
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer packets and repeats")
    parser.add_argument(
        "--packets", type=int, help=f"packets per batch (default {DEFAULT_PACKETS})"
    )
    parser.add_argument("--repeats", type=int, help=f"timed batches (default {DEFAULT_REPEATS})")
    args = parser.parse_args(argv)
    packet_count = args.packets or (QUICK_PACKETS if args.quick else DEFAULT_PACKETS)
    repeats = args.repeats or (QUICK_REPEATS if args.quick else DEFAULT_REPEATS)
    if packet_count < 1 or repeats < 1:
        parser.error("--packets and --repeats must be positive")
    print_figures(measure(packet_count, repeats), packet_count, repeats)
    return 0


if __name__ == "__main__":
    sys.exit(main())
