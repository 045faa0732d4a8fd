"""`teleop-server --source VIDEO | FOLDER | camera[:N]` as a real process: packets out, the frame
log's capture-to-send times, the preview image, and every bad input as one line and its exit.

A camera cannot be opened on this machine (no /dev/video*): what can be tested is that asking for
one is a one-line error at start, exit 2. Its path after opening is the video's (the reader, the
estimator, the frame log) plus the newest-image grabber (`tests.test_camera_source`).
"""

from __future__ import annotations

import socket
from pathlib import Path

import numpy as np
import pytest

from protocol import PACKET_SIZE, decode
from run_files.frame_log import read_frame_log
from tests import camera_media as media
from tests.conftest import ProcessGroup
from tests.test_two_processes import wait_for_listener

START_TIMEOUT_S = 60.0
EXIT_USAGE = 2


@pytest.fixture(scope="module")
def video(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return media.person_video(tmp_path_factory.mktemp("cli") / "person.avi")


def _read_packets(port: int) -> bytes:
    with socket.create_connection(("127.0.0.1", port), timeout=60) as sock:
        chunks = []
        while chunk := sock.recv(1 << 16):
            chunks.append(chunk)
    return b"".join(chunks)


@pytest.mark.slow
def test_a_video_drives_packets_and_the_frame_log_times_each_one(
    processes: ProcessGroup, port: int, tmp_path: Path, video: Path
) -> None:
    frame_log, send_log, preview = (
        tmp_path / "frames.jsonl",
        tmp_path / "send.txt",
        tmp_path / "preview.jpg",
    )
    server = processes.start(
        "teleop-server", "--source", str(video), "--arm", "right", "--pace", "none", "--once",
        "--wait-clients", "1", "--port", str(port), "--frame-log", str(frame_log),
        "--send-log", str(send_log), "--preview", str(preview),
    )  # fmt: skip
    wait_for_listener(port, START_TIMEOUT_S)  # this probe is not the client it waits for
    data = _read_packets(port)
    _, err = server.communicate(timeout=60)
    assert server.returncode == 0, err.decode()
    assert b"Traceback" not in err and b"W0000" not in err  # MediaPipe's lines: debug log only
    packets = [decode(data[i : i + PACKET_SIZE]) for i in range(0, len(data), PACKET_SIZE)]
    records = read_frame_log(frame_log)
    assert len(packets) == len(records) == len(send_log.read_text().splitlines()) > 0
    assert [p.seq for p in packets] == [r["seq"] for r in records]
    for record in records:
        assert record["capture_ns"] < record["estimated_ns"] <= record["sent_ns"]
        assert {"neck", "left_shoulder", "right_shoulder", "right_hand"} <= record["joints"].keys()
    # The first packets come from the sideways walk: the operator's neck moves right.
    xs = [r["joints"]["neck"][0] for r in records if r["t"] < media.SHIFT_FRAMES / media.FPS]
    assert xs[-1] - xs[0] > 0.3
    assert b"a person in all" in err
    import cv2

    image = cv2.imread(str(preview))
    assert image is not None and image.shape == (media.CANVAS_H, media.CANVAS_W, 3)
    assert not list(tmp_path.glob(".*partial"))


@pytest.mark.slow
def test_a_folder_of_images_drives_packets(processes: ProcessGroup, tmp_path: Path) -> None:
    folder = media.write_folder(tmp_path / "images", media.frames()[:6])
    frame_log = tmp_path / "frames.jsonl"
    server = processes.start(
        "teleop-server", "--source", str(folder), "--arm", "right", "--pace", "none", "--once",
        "--port", "0", "--frame-log", str(frame_log), "--rate", "10",
    )  # fmt: skip
    _, err = server.communicate(timeout=120)
    assert server.returncode == 0, err.decode()
    times = [r["t"] for r in read_frame_log(frame_log)]
    assert times and np.allclose(np.array(times) * 10.0, np.round(np.array(times) * 10.0))


@pytest.mark.slow
def test_a_video_without_a_person_warns_with_the_count_and_exits_0(
    processes: ProcessGroup, tmp_path: Path
) -> None:
    empty = media.empty_video(tmp_path / "nobody.avi", 5)
    server = processes.start(
        "teleop-server", "--source", str(empty), "--pace", "none", "--once", "--port", "0"
    )
    _, err = server.communicate(timeout=120)
    assert server.returncode == 0, err.decode()
    warnings = [
        line for line in err.decode().splitlines() if "WARNING" in line and "person" in line
    ]
    assert len(warnings) == 1 and "no person in any of the 5 images" in warnings[0]
    assert "0 packets produced (5 frames without values)" in err.decode()


def _bad_inputs(tmp_path: Path) -> dict[str, str]:
    not_a_video = tmp_path / "notes.webm"
    not_a_video.write_text("not a video\n")
    empty_folder = tmp_path / "no_images"
    empty_folder.mkdir()
    return {
        "camera:57": "camera:57: cannot open the camera: no such device /dev/video57",
        "camera:one": "camera:one: the camera must be camera or camera:N",
        str(tmp_path / "missing.mp4"): "missing.mp4: no such file",
        str(not_a_video): "notes.webm: not a video that can be decoded",
        str(empty_folder): "no_images: no images in the folder",
    }


@pytest.mark.slow
def test_bad_inputs_are_one_line_naming_the_source_and_exit_2_writing_nothing(
    processes: ProcessGroup, tmp_path: Path
) -> None:
    frame_log = tmp_path / "frames.jsonl"
    started = {
        spec: (
            message,
            processes.start(
                "teleop-server", "--source", spec, "--port", "0", "--frame-log", str(frame_log)
            ),
        )
        for spec, message in _bad_inputs(tmp_path).items()
    }
    for spec, (message, process) in started.items():
        out, err = process.communicate(timeout=60)
        lines = err.decode().splitlines()
        errors = [line for line in lines if "error" in line]
        assert process.returncode == EXIT_USAGE, (spec, err.decode())
        assert errors == [f"teleop-server: error: {errors[0].split('error: ', 1)[1]}"]
        assert message in errors[0] and "Traceback" not in err.decode(), err.decode()
        assert out == b""
    assert not frame_log.exists()  # nothing half-written


@pytest.mark.slow
def test_an_undecodable_image_mid_run_ends_the_run_with_one_line_and_exit_1(
    processes: ProcessGroup, tmp_path: Path
) -> None:
    folder = media.write_folder(tmp_path / "images", media.frames()[:4])
    (folder / "frame_0002.png").write_bytes(b"not a png")
    server = processes.start(
        "teleop-server", "--source", str(folder), "--pace", "none", "--once", "--port", "0"
    )
    _, err = server.communicate(timeout=120)
    errors = [line for line in err.decode().splitlines() if "error" in line]
    assert server.returncode == 1, err.decode()
    assert len(errors) == 1 and "frame_0002.png: not an image that can be decoded" in errors[0]
    assert "Traceback" not in err.decode()


def test_preview_needs_a_camera_or_video_source(tmp_path: Path) -> None:
    from teleop_server.cli import main

    assert main(["--source", "synthetic", "--preview", str(tmp_path / "p.jpg")]) == EXIT_USAGE
