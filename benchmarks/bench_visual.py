"""Figures for the visual outputs: the renderer's frames per second, the live view's update cost,
and what the state stream the view reads costs the client's loop.

- render: per frame, pybullet's TinyRenderer alone (the baseline), the whole video frame
  (robot + stick figure + text) and MP4 encoding; medians, frames/s, ratios to the baseline;
  for the Comau and for the NAO (its 78 links, its posture replayed, its base on a grid floor);
- view: one scene update of the live view (forward kinematics and the link poses to viser, in
  one batch), against forward kinematics alone; the Comau's and the NAO's (walking);
- state stream: `c5g-client --state-port` for a few seconds with the view's reader connected and
  without one; the tick's ``state`` part and whole execution time (p50/p99, µs) from its report.

Figures, not assertions: the machine is shared and noisy.

    .venv/bin/python benchmarks/bench_visual.py [--quick]
"""

from __future__ import annotations

import argparse
import json
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from kits import describe
from robot_body.body import BodyPose
from visual.render import FrameLayout, render_frames, run_camera, run_world
from visual.render_cli import write_video
from visual.run_files import Run
from visual.world import RobotWorld

VENV_BIN = Path(sys.executable).parent


def _run(ticks: int, robot: str) -> Run:
    """A made-up run: every joint swept; the NAO also stands up and walks 0.05 m/s."""
    t_s = np.arange(ticks) * 0.002
    sweep = np.column_stack([np.sin(t_s * k) * 0.8 for k in (1.0, 0.5, 0.7, 1.3, 0.9, 0.0)])
    walk = {}
    if robot == "nao":
        x = 0.05 * t_s
        walk = {
            "floor": np.column_stack([x, np.zeros(ticks), 0.1 * t_s]),
            "posture": (t_s > 0.5).astype(np.int64),
        }
        sweep = np.clip(sweep, -0.3, 0.3)
    else:
        sweep[:, 2] -= 1.2
    return Run(
        folder=Path("."),
        t_s=t_s,
        seq=np.zeros(ticks, dtype=np.int64),
        target=sweep,
        cmd=sweep,
        meas=sweep,
        wake_us=np.zeros(ticks),
        exec_us=np.zeros(ticks),
        report={"period_s": 0.002},
        frames={},
        robot=robot,
        **walk,
    )


def _median_ms(samples: list[float]) -> float:
    return 1e3 * float(np.median(samples))


def bench_render(frames: int, width: int, height: int, robot: str) -> None:
    run = _run(frames * 17, robot)
    times = run.t_s[::17][:frames]
    with run_world(run, describe(robot)) as world:
        layout = FrameLayout(width=width, height=height, camera=run_camera(run, world))
        base = []
        for tick in range(0, frames * 17, 17):
            world.set_joints(run.meas[tick])
            began = time.perf_counter()
            world.render(int(width * 0.62) // 2 * 2, height, layout.camera)
            base.append(time.perf_counter() - began)
        whole, images = [], []
        generator = render_frames(run, times, layout, world)
        while True:
            began = time.perf_counter()
            image = next(generator, None)
            if image is None:
                break
            whole.append(time.perf_counter() - began)
            images.append(image)
    with tempfile.TemporaryDirectory() as tmp:
        began = time.perf_counter()
        write_video(Path(tmp) / "bench.mp4", images, 30.0)
        encode_s = (time.perf_counter() - began) / len(images)
    b, w = _median_ms(base), _median_ms(whole)
    print(f"render {robot} {width}x{height}, {frames} frames (median per frame):")
    print(f"  TinyRenderer alone   {b:7.2f} ms  {1e3 / b:6.1f} frames/s  (baseline)")
    print(f"  whole video frame    {w:7.2f} ms  {1e3 / w:6.1f} frames/s  ({w / b:.2f} x baseline)")
    print(
        f"  + MP4 encoding       {w + 1e3 * encode_s:7.2f} ms  "
        f"{1e3 / (w + 1e3 * encode_s):6.1f} frames/s  (teleop-render's speed)"
    )


def bench_view(updates: int, robot_name: str) -> None:
    import viser

    from visual.urdf_visuals import read_visuals
    from visual.view import _Robot

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    world = RobotWorld(describe(robot_name))
    robot = _Robot(server, "/robot", read_visuals(world.description.urdf_path), None)
    q = np.zeros(6)
    fk, pose = [], []
    for i in range(updates):
        q[0] = 0.001 * i
        body = BodyPose(driven_rad=q, floor=(0.001 * i, 0.0, 0.0))  # walks, if it can
        began = time.perf_counter()
        world.set_body(body)
        world.link_poses()
        fk.append(time.perf_counter() - began)
        began = time.perf_counter()
        with server.atomic():
            robot.pose(world, body)
        pose.append(time.perf_counter() - began)
    world.close()
    server.stop()
    f, p = _median_ms(fk), _median_ms(pose)
    print(f"view update {robot_name}, {updates} updates, no browser (median):")
    print(f"  forward kinematics   {f:7.3f} ms  (baseline)")
    print(
        f"  scene update         {p:7.3f} ms  ({p / f:.1f} x baseline; "
        f"{1e3 / p:.0f} updates/s possible, the view runs 30)"
    )


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _client_run(tmp: Path, name: str, seconds: float, observe: bool) -> dict[str, object]:
    from protocol.state import state_reader
    from stream_feed.feed import StreamFeed

    state_port = _free_port()
    report = tmp / f"{name}.json"
    client = subprocess.Popen(
        [
            str(VENV_BIN / "c5g-client"),
            "--port",
            str(_free_port()),
            "--state-port",
            str(state_port),
            "--duration",
            f"{seconds:g}",
            "--no-realtime",
            "--no-status",
            "--report",
            str(report),
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    feed = None
    if observe:
        feed = StreamFeed(
            ("127.0.0.1", state_port),
            state_reader,
            lambda r: r.next_message(),
            lambda r: r.broken,
            name="bench-feed",
        ).start()
    client.wait(timeout=seconds + 60)
    messages = feed.stats().messages if feed is not None else 0
    if feed is not None:
        feed.close()
    data = json.loads(report.read_text())
    return {
        "state": data["exec_parts_us"]["state"],
        "exec": data["exec_time_us"],
        "messages": messages,
        "seconds": seconds,
    }


def bench_stream(seconds: float) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        alone = _client_run(Path(tmp), "alone", seconds, observe=False)
        watched = _client_run(Path(tmp), "watched", seconds, observe=True)
    print(f"state stream (c5g-client --state-port, 100 Hz, {seconds:g} s each, µs p50 / p99):")
    for name, r in (("no observer", alone), ("the view's reader", watched)):
        s, e = r["state"], r["exec"]  # type: ignore[index]
        print(
            f"  {name:<18} state part {s['p50']:6.1f} / {s['p99']:6.1f}   "  # type: ignore[index]
            f"tick {e['p50']:6.1f} / {e['p99']:6.1f}"
        )  # type: ignore[index]
    rate = int(watched["messages"]) / float(watched["seconds"])  # type: ignore[call-overload]
    print(
        f"  the reader got {watched['messages']} messages ({rate:.0f}/s, "
        f"{rate * 235 / 1e3:.1f} kB/s of 235-byte messages)"
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer frames, shorter runs")
    args = parser.parse_args()
    for robot in ("comau", "nao"):
        bench_render(30 if args.quick else 120, 960, 540, robot)
    for robot in ("comau", "nao"):
        bench_view(200 if args.quick else 2000, robot)
    bench_stream(3.0 if args.quick else 8.0)
    return 0


if __name__ == "__main__":
    sys.exit(main())
