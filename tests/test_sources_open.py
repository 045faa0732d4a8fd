"""`open_source`: which source a spec opens, and one-line errors for the others."""

from __future__ import annotations

from pathlib import Path

import pytest

from teleop_server.errors import SourceError
from teleop_server.sources import (
    DEFAULT_BVH_PATH,
    BvhSource,
    JsonlSource,
    Source,
    SyntheticSource,
    open_source,
    write_jsonl,
)


def test_default_bvh_path_is_the_bundled_file() -> None:
    assert DEFAULT_BVH_PATH.is_file()
    assert DEFAULT_BVH_PATH.name == "mocapbank_sample.bvh"


def test_specs_open_their_sources(tmp_path: Path) -> None:
    synthetic = open_source("synthetic", duration_s=0.1)
    assert isinstance(synthetic, SyntheticSource)
    bvh = open_source(str(DEFAULT_BVH_PATH))
    assert isinstance(bvh, BvhSource)
    path = tmp_path / "rec.jsonl"
    write_jsonl(list(bvh.frames())[:3], path)
    jsonl = open_source(str(path))
    assert isinstance(jsonl, JsonlSource)
    for source in (synthetic, bvh, jsonl):
        assert isinstance(source, Source)
        assert source.name


def test_upper_case_extension_is_accepted() -> None:
    """`.BVH` goes to the BVH reader (which names the missing file), not "unknown source"."""
    with pytest.raises(SourceError, match="no such file"):
        open_source("/nonexistent/TAKE.BVH")


@pytest.mark.parametrize("spec", ["synthetc", "recording.csv", ""])
def test_unknown_spec_is_one_line(tmp_path: Path, spec: str) -> None:
    with pytest.raises(SourceError) as caught:
        open_source(spec)
    assert "\n" not in str(caught.value)


def test_existing_file_of_unknown_type(tmp_path: Path) -> None:
    path = tmp_path / "take.csv"
    path.write_text("t,x\n")
    with pytest.raises(SourceError, match="unknown source file type"):
        open_source(str(path))


def test_missing_files_name_the_path(tmp_path: Path) -> None:
    for name in ("absent.jsonl", "absent.bvh"):
        with pytest.raises(SourceError, match="no such file") as caught:
            open_source(str(tmp_path / name))
        assert str(tmp_path / name) in str(caught.value)


def test_bvh_duration_keeps_the_first_second() -> None:
    frames = list(open_source(str(DEFAULT_BVH_PATH), duration_s=1.0).frames())
    assert len(frames) == 31
    assert frames[-1].t_s < 1.0
