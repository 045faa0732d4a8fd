"""Many packets at once with numpy: bulk decoding for logs, and the vectorised path of the stream.

``decode_many``/``valid_mask`` turn a whole log into a structured array. ``scan_vectorised`` is the
large-batch path of ``protocol.stream.PacketStream``: the same accounting as its one-by-one path,
over a numpy view of the receive buffer; ``tests/test_protocol_stream_paths.py`` checks they agree.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
import numpy.typing as npt

from protocol.counters import Outcome, StreamCounters
from protocol.errors import PacketSizeError
from protocol.packet import MODE_OFFSET, PACKET_SIZE, VALUE_COUNT, Mode

# Field for field the packet layout, with no padding.
PACKET_DTYPE = np.dtype([("seq", "<u8"), ("values", "<f8", (VALUE_COUNT,)), ("mode", "S1")])
if PACKET_DTYPE.itemsize != PACKET_SIZE:  # pragma: no cover - a broken edit of the dtype
    raise ImportError("PACKET_DTYPE does not match the 57-byte packet")


def mode_table(modes: Iterable[Mode]) -> npt.NDArray[np.bool_]:
    """A 256-entry lookup: True at the byte value of each mode in `modes`."""
    table = np.zeros(256, dtype=np.bool_)
    for mode in modes:
        table[mode.byte[0]] = True
    return table


_ANY_MODE = mode_table(Mode)


def decode_many(data: bytes | bytearray | memoryview) -> npt.NDArray[np.void]:
    """All packets of `data` (a whole number of packets) as a structured array, unvalidated.

    Fields: ``seq`` (uint64), ``values`` (6 float64), ``mode`` (1 byte). Nothing is checked beyond
    the length; use ``valid_mask`` to find packets that ``decode`` would reject.
    """
    if len(data) % PACKET_SIZE:
        raise PacketSizeError(
            f"{len(data)} bytes is not a whole number of {PACKET_SIZE}-byte packets"
        )
    return np.frombuffer(data, dtype=PACKET_DTYPE).copy()


def valid_mask(
    packets: npt.NDArray[np.void], modes: Iterable[Mode] | None = None
) -> npt.NDArray[np.bool_]:
    """True where a packet of ``decode_many``'s output has finite values and a mode of `modes`.

    By default every ``Mode`` is good, as for ``decode``; pass a robot's set (``COMAU_MODES``) to
    ask what its stream would accept.
    """
    table = _ANY_MODE if modes is None else mode_table(modes)
    good_mode = table[packets["mode"].view(np.uint8)]
    finite = np.isfinite(packets["values"]).all(axis=1)
    return np.asarray(good_mode & finite)


def scan_vectorised(
    data: bytearray,
    count: int,
    last_seq: int | None,
    counters: StreamCounters,
    good_modes: npt.NDArray[np.bool_],
    outcomes: list[Outcome] | None,
) -> tuple[int, int | None, int]:
    """The vectorised twin of ``PacketStream``'s one-by-one scan; same arguments, same result."""
    packets = np.frombuffer(data, dtype=PACKET_DTYPE, count=count)
    modes = np.frombuffer(data, dtype=np.uint8, count=count * PACKET_SIZE)[MODE_OFFSET::PACKET_SIZE]
    seqs_all = packets["seq"]
    mode_ok = good_modes[modes]
    # Fast path, the usual burst: every mode good, every value finite (x·0 is 0 for finite x and
    # NaN for NaN/inf, so one sum tells), seqs strictly increasing from the last accepted.
    if (
        outcomes is None
        and bool(mode_ok.all())
        and not math.isnan(float(np.multiply(packets["values"], 0.0).sum()))
        and (last_seq is None or int(seqs_all[0]) > last_seq)
        and bool((seqs_all[1:] > seqs_all[:-1]).all())
    ):
        counters.received += count
        counters.superseded += count - 1
        steps = seqs_all[1:] - seqs_all[:-1]
        gaps = int(np.count_nonzero(steps > 1))
        if last_seq is not None and int(seqs_all[0]) - last_seq > 1:
            gaps += 1
        counters.seq_gaps += gaps
        return count - 1, int(seqs_all[count - 1]), -1
    bad_mode = int(np.argmin(mode_ok)) if not mode_ok.all() else -1
    framed = bad_mode if bad_mode >= 0 else count
    counters.received += framed + (1 if bad_mode >= 0 else 0)
    if bad_mode >= 0:
        counters.rejected += 1
        counters.rejected_bad_mode += 1
    finite = np.isfinite(packets["values"][:framed]).all(axis=1)
    valid_index = np.flatnonzero(finite)
    non_finite = framed - int(valid_index.size)
    counters.rejected += non_finite
    counters.rejected_non_finite += non_finite
    newest, newest_seq, fresh = _fresh(packets["seq"][valid_index], last_seq, counters)
    if outcomes is not None:
        _outcomes(outcomes, framed, bad_mode, valid_index, fresh, newest)
    if newest < 0:
        return -1, last_seq, bad_mode
    return int(valid_index[newest]), newest_seq, bad_mode


def _fresh(
    seqs: npt.NDArray[np.uint64], last_seq: int | None, counters: StreamCounters
) -> tuple[int, int | None, npt.NDArray[np.bool_]]:
    """Stale, gap and superseded counts of the valid packets' `seqs`; (newest, its seq, fresh)."""
    if seqs.size == 0:
        return -1, None, np.zeros(0, dtype=np.bool_)
    running = np.maximum.accumulate(seqs)
    # prior[i]: the last accepted seq before packet i (the running maximum of everything before).
    prior = np.empty_like(seqs)
    if last_seq is None:
        # The first valid packet of a connection starts its sequence: fresh, and no gap.
        prior[0] = 0
        prior[1:] = running[:-1]
        fresh = seqs > prior
        fresh[0] = True
        gap_candidates = fresh.copy()
        gap_candidates[0] = False
    else:
        base = np.uint64(last_seq)
        prior[0] = base
        prior[1:] = np.maximum(running[:-1], base)
        fresh = seqs > prior
        gap_candidates = fresh
    accepted = int(np.count_nonzero(fresh))
    counters.stale += int(seqs.size) - accepted
    # seqs > prior where fresh, so the difference cannot wrap around.
    counters.seq_gaps += int(np.count_nonzero((seqs - prior)[gap_candidates] > 1))
    if accepted == 0:
        return -1, None, fresh
    counters.superseded += accepted - 1
    newest = int(np.flatnonzero(fresh)[-1])
    return newest, int(seqs[newest]), fresh


def _outcomes(
    outcomes: list[Outcome],
    framed: int,
    bad_mode: int,
    valid_index: npt.NDArray[np.intp],
    fresh: npt.NDArray[np.bool_],
    newest: int,
) -> None:
    """Append the outcome of each packet of the batch, in stream order."""
    batch = [Outcome.NON_FINITE] * framed
    for position, index in enumerate(valid_index.tolist()):
        batch[index] = Outcome.SUPERSEDED if fresh[position] else Outcome.STALE
    if newest >= 0:
        batch[int(valid_index[newest])] = Outcome.NEWEST
    if bad_mode >= 0:
        batch.append(Outcome.BAD_MODE)
    outcomes.extend(batch)
