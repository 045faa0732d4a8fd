"""The packets the ROS-PC sends for fixed inputs, as the server numbers and packs them: the
reference `tests/test_golden_packets.py` compares a tree's output with.

`python -m tests.golden_packets` writes `tests/golden/packets.npz` from the tree it runs in:
run it only when the output is meant to change (a mapping or filter change), never to make a
restructuring pass. Each case is a `teleop-server` configuration (the fields of `ServerConfig`)
over a bundled or synthetic input.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from protocol import MODE_OFFSET, PACKET_SIZE, decode, pack
from teleop_server.assembly import build_pipeline, open_frames
from teleop_server.config import ServerConfig
from teleop_server.sources import DEFAULT_BVH_PATH

GOLDEN = Path(__file__).resolve().parent / "golden" / "packets.npz"
MOCAP = str(DEFAULT_BVH_PATH)
NAO_COMMANDS = str(
    Path(__file__).resolve().parent.parent / "teleop_server/data/nao_demo_commands.txt"
)

CASES: dict[str, dict[str, Any]] = {
    "comau_synthetic_defaults": {"source": "synthetic", "duration_s": 20.0},
    "comau_synthetic_noise": {"source": "synthetic", "duration_s": 20.0, "noise_mm": 10.0},
    "comau_synthetic_mirror_right": {
        "source": "synthetic", "duration_s": 10.0, "mirror": True, "arm": "right",
    },
    "comau_synthetic_thesis": {
        "source": "synthetic", "duration_s": 10.0, "wrist": {"kind": "thesis"},
        "filter": {"kind": "moving-average"},
    },
    "comau_synthetic_ik": {"source": "synthetic", "duration_s": 10.0, "mode": "ik"},
    "comau_mocap_defaults": {"source": MOCAP},
    "comau_mocap_unfiltered": {"source": MOCAP, "filter": {"kind": "none"}},
    "nao_synthetic": {"source": "synthetic", "duration_s": 10.0, "robot": "nao",
                      "commands": NAO_COMMANDS},
    "nao_mocap_mirror": {"source": MOCAP, "robot": "nao", "mirror": True},
}  # fmt: skip


def packet_bytes(case: dict[str, Any]) -> bytes:
    """Every packet of the case, numbered from 1 and packed as the server sends them."""
    config = ServerConfig.model_validate(case)
    pipeline = build_pipeline(config)
    out = bytearray()
    seq = 0
    for frame in open_frames(config).frames():
        for mode, values in pipeline.packets(frame):
            seq += 1
            out += pack(seq, values, mode)
    return bytes(out)


def packet_rows(data: bytes) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64], bytes]:
    """The values, the seqs and the mode bytes of packed packets."""
    packets = [decode(data[i : i + PACKET_SIZE]) for i in range(0, len(data), PACKET_SIZE)]
    values = np.array([p.values for p in packets], dtype=np.float64).reshape(-1, 6)
    seqs = np.array([p.seq for p in packets], dtype=np.int64)
    modes = bytes(data[i + MODE_OFFSET] for i in range(0, len(data), PACKET_SIZE))
    return values, seqs, modes


def main() -> int:
    arrays: dict[str, Any] = {}
    for name, case in CASES.items():
        data = packet_bytes(case)
        values, seqs, modes = packet_rows(data)
        arrays[f"{name}.values"] = values
        arrays[f"{name}.seqs"] = seqs
        arrays[f"{name}.modes"] = np.frombuffer(modes, dtype=np.uint8)
        print(f"{name}: {len(seqs)} packets", file=sys.stderr)
    GOLDEN.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(GOLDEN, **arrays)
    print(f"wrote {GOLDEN}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
