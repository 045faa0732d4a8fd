"""Coverage-guided fuzzing of the JSON Lines skeleton loader (atheris / libFuzzer).

The input is the file's bytes. The contract checked on every input: `read_jsonl` (and the
`JsonlSource` built on it) either returns frames or raises `SourceError`, nothing else; frames
that come out are non-empty, in time order, with finite times and coordinates of known joints,
and they survive a write and a read back unchanged (to the writer's rounding).

Run it through ``fuzz/run_all.py`` or directly with libFuzzer flags, e.g.
``python fuzz/fuzz_jsonl_loader.py -max_total_time=60 fuzz/corpus/jsonl_loader``;
give a crash file instead of a directory to replay it.
"""

from __future__ import annotations

import math
import os
import sys
import tempfile
from pathlib import Path

import atheris

with atheris.instrument_imports(include=["teleop_server"]):
    from teleop_server.errors import SourceError
    from teleop_server.skeleton import JOINT_NAMES
    from teleop_server.sources.recordings.jsonl import JsonlSource, read_jsonl, write_jsonl

# One file rewritten for every input, in memory where the system has a RAM disk.
_TMP_DIR = "/dev/shm" if os.path.isdir("/dev/shm") else None
_FD, _NAME = tempfile.mkstemp(prefix="fuzz-jsonl-", suffix=".jsonl", dir=_TMP_DIR)
os.close(_FD)
INPUT_PATH = Path(_NAME)
ROUNDTRIP_PATH = INPUT_PATH.with_suffix(".out.jsonl")


class HarnessFailure(Exception):
    """The loader broke its contract on this input (a finding, not a SourceError)."""


def _check(condition: bool, message: str) -> None:
    if not condition:
        raise HarnessFailure(message)


def one_input(data: bytes) -> None:
    INPUT_PATH.write_bytes(data)
    try:
        frames = read_jsonl(INPUT_PATH)
    except SourceError:
        return
    _check(len(frames) > 0, "no frames and no SourceError")
    previous = -math.inf
    for frame in frames:
        _check(math.isfinite(frame.t_s) and frame.t_s >= previous, "time not finite or backwards")
        previous = frame.t_s
        for name, point in frame.joints.items():
            _check(name in JOINT_NAMES, f"unknown joint {name!r} let through")
            _check(all(math.isfinite(float(v)) for v in point), "non-finite coordinate")
    source = JsonlSource(INPUT_PATH)
    _check(source.frame_count == len(frames), "the source disagrees with the reader")
    write_jsonl(frames, ROUNDTRIP_PATH, decimals=None)
    again = read_jsonl(ROUNDTRIP_PATH)
    _check(len(again) == len(frames), "a written recording does not read back")
    for a, b in zip(frames, again, strict=True):
        _check(a.t_s == b.t_s and set(a.joints) == set(b.joints), "round trip changed a frame")


def main() -> int:
    atheris.Setup(sys.argv, one_input)
    try:
        atheris.Fuzz()
    finally:  # pragma: no cover - atheris.Fuzz() exits the process
        INPUT_PATH.unlink(missing_ok=True)
        ROUNDTRIP_PATH.unlink(missing_ok=True)
    return 0  # pragma: no cover


if __name__ == "__main__":
    sys.exit(main())
