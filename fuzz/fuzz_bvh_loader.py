"""Coverage-guided fuzzing of the BVH motion-capture loader (atheris / libFuzzer).

The input is the file's bytes. The contract checked on every input: `load_bvh_motion` (the parse
and the forward kinematics, `teleop_server.sources.recordings.bvh_fk`) and `BvhSource` (joint
mapping, unit detection, virtual camera, `teleop_server.sources.recordings.bvh`) either give frames
or raise `SourceError`, nothing else; a loaded motion has as many frames as its header says, and the
frames that come out have finite times and coordinates.

Run it through ``fuzz/run_all.py`` or directly with libFuzzer flags, e.g.
``python fuzz/fuzz_bvh_loader.py -max_total_time=60 fuzz/corpus/bvh_loader``;
give a crash file instead of a directory to replay it.
"""

from __future__ import annotations

import logging
import math
import os
import sys
import tempfile
from pathlib import Path

import atheris

with atheris.instrument_imports(include=["teleop_server", "bvh"]):
    import numpy as np

    from teleop_server.errors import SourceError
    from teleop_server.sources.recordings.bvh import BvhSource
    from teleop_server.sources.recordings.bvh_fk import load_bvh_motion

_TMP_DIR = "/dev/shm" if os.path.isdir("/dev/shm") else None
_FD, _NAME = tempfile.mkstemp(prefix="fuzz-bvh-", suffix=".bvh", dir=_TMP_DIR)
os.close(_FD)
INPUT_PATH = Path(_NAME)


class HarnessFailure(Exception):
    """The loader broke its contract on this input (a finding, not a SourceError)."""


def _check(condition: bool, message: str) -> None:
    if not condition:
        raise HarnessFailure(message)


def one_input(data: bytes) -> None:
    INPUT_PATH.write_bytes(data)
    try:
        motion = load_bvh_motion(INPUT_PATH)
    except SourceError:
        return
    _check(motion.channels.shape[0] == motion.frame_count, "frame count disagrees with channels")
    _check(bool(np.all(np.isfinite(motion.channels))), "non-finite channel value let through")
    try:
        source = BvhSource(INPUT_PATH)
    except SourceError:
        return
    _check(source.frame_count == motion.frame_count, "the source lost or added frames")
    for frame in source.frames():
        _check(math.isfinite(frame.t_s), "non-finite frame time")
        for point in frame.joints.values():
            _check(bool(np.all(np.isfinite(point))), "non-finite joint position")


def main() -> int:
    logging.disable(logging.CRITICAL)  # BvhSource logs one line per file opened
    atheris.Setup(sys.argv, one_input)
    try:
        atheris.Fuzz()
    finally:  # pragma: no cover - atheris.Fuzz() exits the process
        INPUT_PATH.unlink(missing_ok=True)
    return 0  # pragma: no cover


if __name__ == "__main__":
    sys.exit(main())
