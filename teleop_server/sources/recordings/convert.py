"""BVH -> JSON Lines conversion (`teleop-server convert-bvh IN.bvh OUT.jsonl`).

The BVH file is read like the `--source FILE.bvh` of the server (joint-name mapping auto-detected,
units detected, the default virtual camera), so replaying the JSON Lines file gives the same frames
to within the 1 µm rounding of the writer.
"""

from __future__ import annotations

from pathlib import Path

from teleop_server.sources.recordings.bvh import BvhSource
from teleop_server.sources.recordings.jsonl import write_jsonl
from teleop_server.sources.recordings.virtual_camera import CameraPlacement


def convert_bvh(
    in_path: str | Path,
    out_path: str | Path,
    *,
    mapping: str | None = None,
    scale_m_per_unit: float | None = None,
    camera: CameraPlacement | None = None,
) -> int:
    """Convert a BVH file to a JSON Lines recording; returns the number of frames written.

    Raises `SourceError` (naming the file) if the BVH file cannot be read or the output written;
    nothing is written when the input is bad.
    """
    source = BvhSource(in_path, mapping=mapping, scale_m_per_unit=scale_m_per_unit, camera=camera)
    return write_jsonl(source.frames(), out_path)
