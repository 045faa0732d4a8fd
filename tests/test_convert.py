"""BVH -> JSON Lines conversion: the output replays as the same frames; bad input writes nothing."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from teleop_server.errors import SourceError
from teleop_server.skeleton import JOINT_NAMES
from teleop_server.sources import DEFAULT_BVH_PATH, open_source
from teleop_server.sources.recordings.convert import convert_bvh


def test_bundled_file_converts_and_replays_the_same_frames(tmp_path: Path) -> None:
    out = tmp_path / "sample.jsonl"
    assert convert_bvh(DEFAULT_BVH_PATH, out) == 455
    lines = out.read_text().splitlines()
    assert len(lines) == 455
    assert set(json.loads(lines[0])["joints"]) == set(JOINT_NAMES)
    direct = list(open_source(str(DEFAULT_BVH_PATH)).frames())
    replayed = list(open_source(str(out)).frames())
    assert len(replayed) == len(direct)
    for a, b in zip(direct, replayed, strict=True):
        assert b.t_s == pytest.approx(a.t_s, abs=1e-9)
        for name in JOINT_NAMES:
            np.testing.assert_allclose(b.joints[name], a.joints[name], rtol=0, atol=0.5e-6 + 1e-12)


def test_bad_input_raises_and_writes_nothing(tmp_path: Path) -> None:
    bad = tmp_path / "bad.bvh"
    bad.write_text(DEFAULT_BVH_PATH.read_text()[:5000])  # cut inside the first motion rows
    out = tmp_path / "out.jsonl"
    with pytest.raises(SourceError) as caught:
        convert_bvh(bad, out)
    assert str(bad) in str(caught.value)
    assert not out.exists()


def test_missing_input(tmp_path: Path) -> None:
    with pytest.raises(SourceError, match="no such file"):
        convert_bvh(tmp_path / "absent.bvh", tmp_path / "out.jsonl")


def test_unwritable_output(tmp_path: Path) -> None:
    with pytest.raises(SourceError, match="cannot write"):
        convert_bvh(DEFAULT_BVH_PATH, tmp_path / "no-such-dir" / "out.jsonl")
