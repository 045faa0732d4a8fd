"""Bulk decoding of many packets to a numpy structured array, for logs and benchmarks."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from protocol.errors import PacketSizeError
from protocol.packet import PACKET_SIZE

# Field for field the packet layout, with no padding.
PACKET_DTYPE = np.dtype([("seq", "<u8"), ("values", "<f8", (6,)), ("mode", "S1")])
if PACKET_DTYPE.itemsize != PACKET_SIZE:  # pragma: no cover - a broken edit of the dtype
    raise ImportError("PACKET_DTYPE does not match the 57-byte packet")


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


def valid_mask(packets: npt.NDArray[np.void]) -> npt.NDArray[np.bool_]:
    """True where a packet of ``decode_many``'s output has a good mode and finite values."""
    good_mode = (packets["mode"] == b"j") | (packets["mode"] == b"i")
    finite = np.isfinite(packets["values"]).all(axis=1)
    return np.asarray(good_mode & finite)
