"""The server's send log (`run_files.send_log`): what the writer writes, the reader reads back."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from run_files.errors import FileFormatError, LogWriteError, RunFileError
from run_files.send_log import SendLog, SendRecords, read_send_log


def test_what_the_send_log_writes_is_read_back_in_order(tmp_path: Path) -> None:
    path = tmp_path / "send.log"
    with SendLog(path) as log:
        for seq in range(1, 1201):  # more than a batch
            log.record(seq, 10 * seq, 10 * seq + 3)
    assert log.lines == 1200
    records = read_send_log(path)
    assert len(records) == 1200
    assert records.seq.tolist() == list(range(1, 1201))
    assert (records.sent_ns - records.frame_ns).tolist() == [3] * 1200


@pytest.mark.parametrize("text", ["1 2\n", "1 2 x\n", "2 0 0\n1 0 0\n"])
def test_a_malformed_send_log_is_a_format_error_naming_the_file(tmp_path: Path, text: str) -> None:
    path = tmp_path / "bad.log"
    path.write_text(text)
    with pytest.raises(FileFormatError) as info:
        read_send_log(path)
    assert isinstance(info.value, ValueError) and isinstance(info.value, RunFileError)


def test_a_missing_send_log_is_a_format_error_naming_it(tmp_path: Path) -> None:
    with pytest.raises(FileFormatError, match=r"missing\.log"):
        read_send_log(tmp_path / "missing.log")


def test_columns_of_different_lengths_are_rejected() -> None:
    with pytest.raises(FileFormatError, match="one length"):
        SendRecords(seq=np.arange(3), frame_ns=np.arange(2), sent_ns=np.arange(3))


def test_an_unwritable_send_log_is_a_one_line_error(tmp_path: Path) -> None:
    with pytest.raises(LogWriteError, match="cannot write the send log"):
        SendLog(tmp_path / "missing" / "send.log")
