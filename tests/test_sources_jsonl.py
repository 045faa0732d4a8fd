"""JSON Lines recordings: writer round trip; every kind of bad line is named FILE:LINE."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from teleop_server.errors import SourceError
from teleop_server.skeleton import JOINT_NAMES, SkeletonFrame
from teleop_server.sources import open_source
from teleop_server.sources.recordings.jsonl import JsonlSource, read_jsonl, write_jsonl


def _frames() -> list[SkeletonFrame]:
    rng = np.random.default_rng(7)
    frames = []
    for k in range(5):
        joints = {name: rng.normal(size=3) + np.array([0.0, 0.0, 2.5]) for name in JOINT_NAMES}
        clouds = {"left": rng.normal(size=(4, 3))} if k % 2 else {}
        frames.append(SkeletonFrame(t_s=k / 30.0, joints=joints, hand_points=clouds))
    # a frame where the tracker saw only part of the body
    frames.append(SkeletonFrame(t_s=5 / 30.0, joints={"neck": np.array([0.0, -0.35, 2.5])}))
    return frames


def _assert_same(a: SkeletonFrame, b: SkeletonFrame, atol: float) -> None:
    assert a.t_s == pytest.approx(b.t_s, abs=1e-9)
    assert set(a.joints) == set(b.joints)
    for name in a.joints:
        np.testing.assert_allclose(a.joints[name], b.joints[name], rtol=0, atol=atol)
    assert set(a.hand_points) == set(b.hand_points)
    for side in a.hand_points:
        np.testing.assert_allclose(a.hand_points[side], b.hand_points[side], rtol=0, atol=atol)


def test_round_trip_exact(tmp_path: Path) -> None:
    path = tmp_path / "rec.jsonl"
    frames = _frames()
    assert write_jsonl(frames, path, decimals=None) == len(frames)
    back = read_jsonl(path)
    assert len(back) == len(frames)
    for a, b in zip(frames, back, strict=True):
        _assert_same(a, b, atol=0.0)


def test_round_trip_rounded_to_a_micrometre(tmp_path: Path) -> None:
    path = tmp_path / "rec.jsonl"
    frames = _frames()
    write_jsonl(frames, path)
    for a, b in zip(frames, read_jsonl(path), strict=True):
        _assert_same(a, b, atol=0.5e-6 + 1e-12)


def test_source_restarts_and_is_named(tmp_path: Path) -> None:
    path = tmp_path / "rec.jsonl"
    write_jsonl(_frames(), path)
    source = open_source(str(path))
    assert isinstance(source, JsonlSource)
    assert "rec.jsonl" in source.name
    first = [f.t_s for f in source.frames()]
    assert first == [f.t_s for f in source.frames()]
    assert len(first) == 6


def test_spec_example_line_and_blank_lines(tmp_path: Path) -> None:
    path = tmp_path / "rec.jsonl"
    path.write_text(
        '{"t": 0.033, "joints": {"neck": [0.0, -0.35, 2.5], "left_hand": [0.1, 0.06, 2.3]}}\n'
        "\n"
        '{"t": 0.066, "joints": {}, "hand_points": {"left": [[0.1, 0.0, 2.3]]}}\n'
    )
    frames = read_jsonl(path)
    assert [f.t_s for f in frames] == [0.033, 0.066]
    np.testing.assert_array_equal(frames[0].joints["left_hand"], [0.1, 0.06, 2.3])
    assert frames[1].hand_points["left"].shape == (1, 3)


def test_equal_times_are_accepted(tmp_path: Path) -> None:
    path = tmp_path / "rec.jsonl"
    path.write_text('{"t": 0.5, "joints": {}}\n{"t": 0.5, "joints": {}}\n')
    assert len(read_jsonl(path)) == 2


GOOD = '{"t": 0.0, "joints": {"neck": [0.0, -0.35, 2.5]}}'


@pytest.mark.parametrize(
    ("bad_line", "message"),
    [
        ('{"t": 0.1, "joints": {"neck": [0.0, -0.35, 2.5]}', "malformed JSON"),
        ("[1, 2, 3]", "must be a JSON object"),
        ('{"joints": {}}', "missing field 't'"),
        ('{"t": 0.1}', "missing field 'joints'"),
        ('{"t": "0.1", "joints": {}}', "'t' must be a finite number"),
        ('{"t": true, "joints": {}}', "'t' must be a finite number"),
        ('{"t": NaN, "joints": {}}', "'t' must be a finite number"),
        ('{"t": 0.1, "joints": {"neck": [0.0, NaN, 2.5]}}', "non-finite"),
        ('{"t": 0.1, "joints": {"neck": [0.0, Infinity, 2.5]}}', "non-finite"),
        ('{"t": 0.1, "joints": {"neck": [0.0, 1e999, 2.5]}}', "non-finite"),
        ('{"t": 0.1, "joints": {"neck": [0.0, 2.5]}}', "list of 3 numbers"),
        ('{"t": 0.1, "joints": {"neck": [0.0, 0.1, 2.5, 1.0]}}', "list of 3 numbers"),
        ('{"t": 0.1, "joints": {"neck": [0.0, "a", 2.5]}}', "list of 3 numbers"),
        ('{"t": 0.1, "joints": {"neck": 2.5}}', "list of 3 numbers"),
        ('{"t": 0.1, "joints": {"left_pinky": [0.0, 0.1, 2.5]}}', "unknown joint name"),
        ('{"t": 0.1, "joints": [1, 2]}', "'joints' must be an object"),
        ('{"t": -0.1, "joints": {}}', "'t' goes backwards"),
        ('{"t": 0.1, "joints": {}, "hand_points": {"middle": [[0, 0, 1]]}}', "side"),
        ('{"t": 0.1, "joints": {}, "hand_points": {"left": [[0, 0]]}}', "list of 3 numbers"),
        ('{"t": 0.1, "joints": {}, "hand_points": {"left": []}}', "non-empty list"),
        ('{"t": 0.1, "joints": {}, "hand_point": {}}', "unknown field"),
    ],
)
def test_bad_line_is_named_by_file_and_line(tmp_path: Path, bad_line: str, message: str) -> None:
    path = tmp_path / "bad.jsonl"
    # line 1 good, line 2 blank (still counted), line 3 bad, line 4 good
    path.write_text(f"{GOOD}\n\n{bad_line}\n{GOOD.replace('0.0,', '9.0,', 1)}\n")
    with pytest.raises(SourceError) as caught:
        open_source(str(path))
    text = str(caught.value)
    assert text.startswith(f"{path}:3: "), text
    assert message in text
    assert "\n" not in text


def test_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "nothing.jsonl"
    with pytest.raises(SourceError, match="no such file") as caught:
        open_source(str(path))
    assert str(path) in str(caught.value)


def test_empty_file(tmp_path: Path) -> None:
    path = tmp_path / "empty.jsonl"
    path.write_text("\n\n")
    with pytest.raises(SourceError, match="no frames"):
        open_source(str(path))


def test_writer_output_is_one_compact_object_per_line(tmp_path: Path) -> None:
    path = tmp_path / "rec.jsonl"
    write_jsonl(_frames()[:2], path)
    lines = path.read_text().splitlines()
    assert len(lines) == 2
    record = json.loads(lines[0])
    assert set(record) == {"t", "joints"}
    assert set(json.loads(lines[1])) == {"t", "joints", "hand_points"}


def test_duration_limits_a_recording(tmp_path: Path) -> None:
    path = tmp_path / "rec.jsonl"
    write_jsonl(_frames(), path)
    assert [round(f.t_s * 30) for f in open_source(str(path), duration_s=0.1).frames()] == [0, 1, 2]
    assert list(open_source(str(path), duration_s=0.0).frames()) == []
