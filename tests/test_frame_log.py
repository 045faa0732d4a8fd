"""The server's frame log: the skeleton frame of every packet, joined to the send log by seq."""

from __future__ import annotations

from pathlib import Path

import pytest

from run_files.errors import FileFormatError, LogWriteError
from run_files.frame_log import FrameLog, read_frame_log
from teleop_server.cli import EXIT_OK, main
from teleop_server.sources.recordings.jsonl import read_jsonl
from tests.test_server import write_recording


def test_once_writes_one_frame_per_packet_with_the_send_logs_seq(tmp_path: Path, port: int) -> None:
    recording = write_recording(tmp_path / "rec.jsonl", 25, invalid=(3,))
    send_log, frame_log = tmp_path / "send.log", tmp_path / "frames.jsonl"
    argv = ["--source", str(recording), "--pace", "none", "--once", "--port", str(port),
            "--send-log", str(send_log), "--frame-log", str(frame_log),
            "--loop", "asyncio"]  # fmt: skip
    assert main(argv) == EXIT_OK
    send_rows = [[int(x) for x in line.split()] for line in send_log.read_text().splitlines()]
    assert all(len(row) == 3 for row in send_rows)  # the send log's columns are unchanged
    records = read_frame_log(frame_log)
    assert [r["seq"] for r in records] == [row[0] for row in send_rows]
    # Each packet's frame is the source frame it came from (frame 3 is invalid: no packet).
    source = [f for i, f in enumerate(read_jsonl(recording)) if i != 3]
    for record, frame in zip(records, source, strict=True):
        assert record["t"] == pytest.approx(frame.t_s, abs=1e-6)
        assert record["joints"].keys() == frame.joints.keys()
        for name, point in frame.joints.items():
            assert record["joints"][name] == pytest.approx(list(point), abs=1e-5)


def test_a_bad_line_names_the_file_and_line(tmp_path: Path) -> None:
    path = tmp_path / "frames.jsonl"
    path.write_text('{"seq": 1, "t": 0, "joints": {}}\n{"seq": "x"}\n')
    with pytest.raises(FileFormatError, match=r"frames.jsonl:2") as info:
        read_frame_log(path)
    assert isinstance(info.value, ValueError)  # as the readers of other formats raise


def test_an_unwritable_frame_log_is_a_one_line_error(tmp_path: Path) -> None:
    with pytest.raises(LogWriteError, match="cannot write the frame log"):
        FrameLog(tmp_path / "missing" / "frames.jsonl")
