"""Figures for the camera and video sources: how fast images become packets, and how late.

A test video is made first (`tests.camera_media`: a CC0 photo of a person, 640 x 480, moving
sideways at 30 frames/s). Then:

- parts, in this process: decoding (OpenCV) frames/s; one pose estimate (BlazePose full, the
  CPU, tracking mode) p50/p99 ms; landmarks to SPEC 3 points p50 µs;
- the source alone: `PoseSource.frames()` (decode, estimate, points) frames/s;
- `teleop-server --pace none --once` with a client reading every packet: frames/s (packets over
  the span from the first image decoded to the last packet sent; target >= 25 on 2 cores) and
  capture -> packet sent p50/p99 from the frame log;
- `teleop-server --pace realtime`: the video played at its own 30 frames/s as a camera would
  deliver it, capture -> packet sent p50/p99/max (target p99 <= 60 ms) and the frames/s kept.

Each figure is printed with the 1-minute load average when it was taken: the machine is shared,
these are figures, not assertions.

    .venv/bin/python benchmarks/bench_camera.py [--frames N]
"""

from __future__ import annotations

import argparse
import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO_ROOT = Path(__file__).resolve().parent.parent
if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))

from media.pinhole import PinholeCamera  # noqa: E402
from media.readers import VideoReader  # noqa: E402
from media.spec import parse_media  # noqa: E402
from run_files.frame_log import read_frame_log  # noqa: E402
from teleop_server.sources.vision.estimator import PoseEstimator  # noqa: E402
from teleop_server.sources.vision.landmarks import skeleton_points  # noqa: E402
from teleop_server.sources.vision.pose_source import PoseSource  # noqa: E402
from tests import camera_media as media  # noqa: E402

VENV_BIN = Path(sys.executable).parent
FPS = 30.0
DEFAULT_FRAMES = 150
SWAY_PX = 40.0
"""The person sways this far either side of the canvas centre (where the detector finds him)."""
TARGET_FPS = 25.0
TARGET_P99_MS = 60.0


def _load() -> str:
    return f"load {os.getloadavg()[0]:.2f}"


def make_video(path: Path, frames: int) -> Path:
    picture = media.photo()
    half = 256 * media.BASE_SCALE
    images = []
    for i in range(frames):
        centre = 320.0 + SWAY_PX * np.sin(2 * np.pi * i / (2 * FPS))
        placement = media.Placement(
            left_px=centre - half, top_px=240.0 - half, scale=media.BASE_SCALE
        )
        images.append(media.frame(placement, picture))
    return media.write_video(path, images, FPS)


def _pct(values_ms: list[float] | np.ndarray) -> str:
    v = np.asarray(values_ms, dtype=np.float64)
    return f"p50 {np.percentile(v, 50):6.1f}  p99 {np.percentile(v, 99):6.1f}  max {v.max():6.1f}"


def bench_parts(video: Path) -> None:
    reader = VideoReader(video)
    images = []
    started = time.perf_counter()
    while (image := reader.read()) is not None:
        images.append(image)
    decode_s = time.perf_counter() - started
    reader.close()
    print(f"decode (OpenCV)          {len(images) / decode_s:7.1f} frames/s  ({_load()})")
    estimator = PoseEstimator()
    costs_ms, landmarks = [], []
    for image in images:
        t0 = time.perf_counter()
        landmarks.append(estimator.estimate(image.rgb))
        costs_ms.append((time.perf_counter() - t0) * 1e3)
    estimator.close()
    print(f"pose estimate ms         {_pct(costs_ms)}  ({_load()})")
    camera = PinholeCamera(width_px=media.CANVAS_W, height_px=media.CANVAS_H, hfov_deg=60.0)
    found = [lm for lm in landmarks if lm is not None]
    t0 = time.perf_counter()
    for lm in found:
        skeleton_points(lm, camera, 0.5)
    points_us = (time.perf_counter() - t0) / max(1, len(found)) * 1e6
    print(f"landmarks -> points      {points_us:7.1f} us a frame; a person in "
          f"{len(found)} of {len(images)} images")  # fmt: skip


def bench_source(video: Path) -> None:
    media_spec = parse_media(str(video))
    assert media_spec is not None
    source = PoseSource(media_spec)
    started = time.perf_counter()
    count = sum(1 for _ in source.frames())
    spent_s = time.perf_counter() - started
    source.close()
    print(f"source alone             {count / spent_s:7.1f} frames/s  ({_load()})")


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def _serve(video: Path, pace: str, folder: Path) -> list[dict]:  # type: ignore[type-arg]
    port = _free_port()
    frame_log = folder / f"frames_{pace}.jsonl"
    server = subprocess.Popen(
        [str(VENV_BIN / "teleop-server"), "--source", str(video), "--pace", pace, "--once",
         "--wait-clients", "1", "--port", str(port), "--arm", "right",
         "--frame-log", str(frame_log)],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                sock = socket.create_connection(("127.0.0.1", port), timeout=1)
                break
            except OSError:
                if time.monotonic() > deadline or server.poll() is not None:
                    raise RuntimeError("teleop-server did not start") from None
                time.sleep(0.1)
        with sock:  # the client the server waits for; it reads every packet
            while sock.recv(1 << 16):
                pass
        server.wait(timeout=120)
    finally:
        if server.poll() is None:
            server.kill()
            server.wait()
    if server.returncode != 0:
        raise RuntimeError(f"teleop-server failed: {server.stderr.read().decode()[-500:]}")
    return list(read_frame_log(frame_log))


def bench_server(video: Path, folder: Path) -> None:
    for pace in ("none", "realtime"):
        records = _serve(video, pace, folder)
        capture = np.array([r["capture_ns"] for r in records], dtype=np.int64)
        sent = np.array([r["sent_ns"] for r in records], dtype=np.int64)
        span_s = (sent[-1] - capture[0]) / 1e9
        fps = (len(records) - 1) / span_s if len(records) > 1 else 0.0
        latency = (sent - capture) / 1e6
        label = "teleop-server --pace none" if pace == "none" else "teleop-server realtime  "
        print(f"{label}  {fps:7.1f} frames/s, capture -> sent ms {_pct(latency)}  "
              f"({len(records)} packets, {_load()})")  # fmt: skip
        if pace == "none":
            verdict = "reached" if fps >= TARGET_FPS else "NOT reached"
            print(f"  target >= {TARGET_FPS:g} frames/s: {verdict}")
        else:
            p99 = float(np.percentile(latency, 99))
            verdict = "reached" if p99 <= TARGET_P99_MS else "NOT reached"
            print(f"  target capture -> sent p99 <= {TARGET_P99_MS:g} ms: {verdict} ({p99:.1f})")


def main() -> int:
    parser = argparse.ArgumentParser(description="Frames per second and capture-to-packet "
                                     "latency of the camera and video sources.")  # fmt: skip
    parser.add_argument("--frames", type=int, default=DEFAULT_FRAMES,
                        help=f"frames of the test video ({DEFAULT_FRAMES}, at 30/s)")  # fmt: skip
    args = parser.parse_args()
    print(f"bench_camera: {os.cpu_count()} CPUs, {args.frames} frames of 640x480 at {FPS:g}/s")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        video = make_video(folder / "sway.avi", args.frames)
        bench_parts(video)
        bench_source(video)
        bench_server(video, folder)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
