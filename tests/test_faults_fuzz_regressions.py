"""Inputs the loader fuzz harnesses (`fuzz/fuzz_jsonl_loader.py`, `fuzz/fuzz_bvh_loader.py`) are
written to catch: each must give frames or a `SourceError`, never another exception. The bytes are
written out here so that the cases run without atheris."""

from __future__ import annotations

import contextlib
import re
import subprocess
import sys
from pathlib import Path

import pytest

from teleop_server.errors import SourceError
from teleop_server.sources.recordings.bvh import BvhSource
from teleop_server.sources.recordings.bvh_fk import load_bvh_motion
from teleop_server.sources.recordings.jsonl import read_jsonl

SEEDS = Path(__file__).resolve().parent.parent / "fuzz" / "seeds"
# Deeper than Python's default recursion limit (1000), far below any file size limit.
DEEP = 5000

JSONL_CASES = {
    # json.loads: RecursionError, not a JSONDecodeError.
    "nested arrays": "[" * DEEP + "]" * DEEP,
    "nested objects": '{"t": ' + '{"a": ' * DEEP + "0" + "}" * DEEP + ', "joints": {}}',
    # json.loads: ValueError of the int conversion limit, not a JSONDecodeError.
    "integer of 5000 digits": '{"t": ' + "1" * 5000 + ', "joints": {}}',
    # math.isfinite of an int beyond a double: OverflowError.
    "time of 400 digits": '{"t": ' + "9" * 400 + ', "joints": {}}',
    "coordinate of 400 digits": '{"t": 0, "joints": {"neck": [' + "9" * 400 + ", 0, 0]}}",
    "hand point of 400 digits": '{"t": 0, "joints": {}, "hand_points": {"left": [[0, '
    + "9" * 400
    + ", 0]]}}",
}


@pytest.mark.parametrize("text", JSONL_CASES.values(), ids=JSONL_CASES.keys())
def test_a_jsonl_file_gives_frames_or_a_source_error(tmp_path: Path, text: str) -> None:
    path = tmp_path / "case.jsonl"
    path.write_text(text + "\n")
    with pytest.raises(SourceError, match=r"case\.jsonl:1: "):
        read_jsonl(path)


def _bvh_deep(depth: int) -> str:
    joint = "JOINT j\n{\nOFFSET 0 1 0\nCHANNELS 0\n"
    return (
        "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 0\n"
        + joint * depth
        + "}\n" * (depth + 1)
        + "MOTION\nFrames: 1\nFrame Time: 0.1\n\n"
    )


def test_a_bvh_hierarchy_deeper_than_the_recursion_limit_is_a_source_error(
    tmp_path: Path,
) -> None:
    path = tmp_path / "deep.bvh"
    path.write_text(_bvh_deep(1200))
    with pytest.raises(SourceError):
        load_bvh_motion(path)


def test_bvh_offsets_that_overflow_the_forward_kinematics_are_a_source_error(
    tmp_path: Path,
) -> None:
    sample = (SEEDS / "bvh_loader" / "sample_3_frames.bvh").read_text()
    path = tmp_path / "huge.bvh"
    path.write_text(re.sub(r"OFFSET\s+\S+", "OFFSET 1e308", sample, count=3))
    with pytest.raises(SourceError):
        BvhSource(path)


def test_the_bvh_seed_loads() -> None:
    """The harness's seed is a valid file: the fuzzer starts from inputs that get deep."""
    source = BvhSource(SEEDS / "bvh_loader" / "sample_3_frames.bvh")
    assert source.frame_count == 3


def test_the_jsonl_seeds_keep_the_contract() -> None:
    """The valid seeds load; those near the numeric edges are SourceErrors."""
    assert len(read_jsonl(SEEDS / "jsonl_loader" / "two_frames.jsonl")) == 2
    for seed in sorted((SEEDS / "jsonl_loader").glob("*.jsonl")):
        with contextlib.suppress(SourceError):
            assert read_jsonl(seed)


@pytest.mark.parametrize("harness", ["jsonl_loader", "bvh_loader"])
def test_the_loader_harness_runs_clean_for_a_few_hundred_inputs(
    tmp_path: Path, harness: str
) -> None:
    pytest.importorskip("atheris", reason="atheris is the fuzz extra: pip install -e '.[fuzz]'")
    run_all = SEEDS.parent / "run_all.py"
    completed = subprocess.run(
        [sys.executable, str(run_all), "--only", harness, "--runs", "300", "--seconds", "60",
         "--corpus-root", str(tmp_path)],
        capture_output=True, text=True, timeout=180, check=False, cwd=SEEDS.parent.parent,
    )  # fmt: skip
    assert completed.returncode == 0, completed.stdout + completed.stderr
    row = next(line for line in completed.stdout.splitlines() if line.startswith(harness))
    assert row.split()[-1] == "ok"
    assert int(row.split()[2]) >= 300  # executions
