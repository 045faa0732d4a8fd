"""Throughput of the 57-byte codec: encode, decode, the stream reader, bulk numpy decode.

Each figure is the median over repeats of a timed batch, in ns per packet and packets per second,
beside raw ``struct`` on the same bytes as the baseline (what validation and the Packet value cost).
Targets of the protocol: decode with validation within 2x raw ``struct.unpack``; bulk decode at
20 M packets/s or more. Printed only; nothing here asserts a time.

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
    PacketReader,
    decode,
    decode_many,
    encode,
    valid_mask,
)

# A TCP read of a busy stream: the client's per-tick recv buffer is of this order.
RECV_CHUNK_BYTES = 4096
DECODE_TARGET_RATIO = 2.0  # decode with validation vs raw struct.unpack
BULK_TARGET_PACKETS_PER_S = 20e6
DEFAULT_PACKETS = 100_000
DEFAULT_REPEATS = 7
QUICK_PACKETS = 10_000
QUICK_REPEATS = 3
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


def median_ns_per_packet(run: Callable[[], object], packets: int, repeats: int) -> float:
    """Median over `repeats` of the time of `run()` (which handles `packets`), per packet.

    The garbage collector is off while timing: its pauses belong to the application, not the codec.
    """
    run()  # warm-up: caches, allocator, lazily built structures
    samples = []
    gc_was_enabled = gc.isenabled()
    gc.disable()
    try:
        for _ in range(repeats):
            start = time.perf_counter_ns()
            run()
            samples.append((time.perf_counter_ns() - start) / packets)
    finally:
        if gc_was_enabled:
            gc.enable()
    return statistics.median(samples)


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
    pack, unpack = PACKET_STRUCT.pack, PACKET_STRUCT.unpack
    chunks = [stream[i : i + RECV_CHUNK_BYTES] for i in range(0, len(stream), RECV_CHUNK_BYTES)]
    bulk_stream = stream * BULK_SCALE

    def raw_pack() -> None:
        for fields in raw_fields:
            pack(*fields)

    def run_encode() -> None:
        for p in packets:
            encode(p)

    def raw_unpack() -> None:
        for w in wires:
            unpack(w)

    def run_decode() -> None:
        for w in wires:
            decode(w)

    def run_reader(pieces: Sequence[bytes]) -> Callable[[], None]:
        def run() -> None:
            reader = PacketReader()
            for piece in pieces:
                reader.feed(piece)
                while reader.next_packet() is not None:
                    pass

        return run

    def raw_stream_unpack() -> None:
        unpack_from = PACKET_STRUCT.unpack_from
        for offset in range(0, len(stream), PACKET_SIZE):
            unpack_from(stream, offset)

    def run_bulk() -> None:
        decode_many(bulk_stream)

    def run_bulk_validated() -> None:
        valid_mask(decode_many(bulk_stream))

    def timed(run: Callable[[], object], count: int = packet_count) -> float:
        return median_ns_per_packet(run, count, repeats)

    bulk_count = packet_count * BULK_SCALE
    return [
        Figure(name="struct.pack", ns_per_packet=timed(raw_pack)),
        Figure(name="encode", ns_per_packet=timed(run_encode), baseline="struct.pack"),
        Figure(name="struct.unpack", ns_per_packet=timed(raw_unpack)),
        Figure(name="decode", ns_per_packet=timed(run_decode), baseline="struct.unpack"),
        Figure(name="struct.unpack_from", ns_per_packet=timed(raw_stream_unpack)),
        Figure(
            name=f"reader, {RECV_CHUNK_BYTES} B feeds",
            ns_per_packet=timed(run_reader(chunks)),
            baseline="struct.unpack_from",
        ),
        Figure(
            name="reader, one packet per feed",
            ns_per_packet=timed(run_reader(wires)),
            baseline="struct.unpack_from",
        ),
        Figure(name="bulk decode_many", ns_per_packet=timed(run_bulk, bulk_count)),
        Figure(
            name="bulk decode_many + valid_mask",
            ns_per_packet=timed(run_bulk_validated, bulk_count),
        ),
    ]


def print_figures(figures: Sequence[Figure], packet_count: int, repeats: int) -> None:
    by_name = {f.name: f for f in figures}
    print(
        f"protocol codec: {packet_count} packets per batch (bulk: x{BULK_SCALE}), "
        f"median of {repeats} repeats, GC off while timed; "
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
    decode_ratio = by_name["decode"].ns_per_packet / by_name["struct.unpack"].ns_per_packet
    bulk_rate = by_name["bulk decode_many"].packets_per_s
    print(
        f"decode vs struct.unpack: {decode_ratio:.2f}x (target <= {DECODE_TARGET_RATIO:.0f}x: "
        f"{'met' if decode_ratio <= DECODE_TARGET_RATIO else 'NOT met'}); "
        f"bulk: {bulk_rate / 1e6:.1f} M packets/s "
        f"(target >= {BULK_TARGET_PACKETS_PER_S / 1e6:.0f} M: "
        f"{'met' if bulk_rate >= BULK_TARGET_PACKETS_PER_S else 'NOT met'})"
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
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
