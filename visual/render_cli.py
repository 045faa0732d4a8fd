"""`teleop-render`: a run folder to a video of the robot and the operator.

    teleop-render RUN_DIR --out FILE.{mp4,gif} [--fps 30] [--width 960] [--height 540]
                  [--start S] [--duration S] [--arm {left,right}] [--scene FILE] [--progress]
                  [--video FILE] [--camera-hfov-deg DEG]

Reads the client's ``trajectory.csv`` and the server's ``frames.jsonl`` (``teleop-server
--frame-log``; without it the skeleton panel says so), takes the robot from the client's report
(``robot``: the Comau or the NAO, whose URDF, joints and walk it shows), renders each frame
offscreen with
pybullet's TinyRenderer (no display, no GPU) and encodes it: MP4 (H.264) through imageio's ffmpeg
plugin, GIF through Pillow. The collision scene's obstacles are drawn when ``--scene`` is given
or the run folder has a ``scene.json``. A run from a video file or a folder of images (its
``summary.json`` names the source, or ``--video``) shows that video's frame beside the robot,
the estimated skeleton drawn on it, instead of the stick figure (`visual.video_panel`). Prints
the frames written and the render speed.

Exit codes: 0 written; 1 a run file is missing or bad, or the video cannot be written; 2 usage.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from teleop_cli.errors import EXIT_USAGE, UsageError
from teleop_cli.parser import ArgumentParser
from visual.errors import VisualError

EXIT_OK = 0
EXIT_FAILURE = 1
SCENE_FILE = "scene.json"
MP4_QUALITY = 7
"""imageio's libx264 quality (0-10): small files, the robot's edges stay sharp."""
GIF_COLOURS = 64
FORMATS = (".mp4", ".gif")
MAX_FPS = 240.0


def build_parser() -> argparse.ArgumentParser:
    p = ArgumentParser(
        prog="teleop-render", description="Render a run folder to an MP4 or GIF video."
    )
    p.add_argument("run_dir", type=Path, metavar="RUN_DIR")
    p.add_argument("--out", type=Path, required=True, metavar="FILE", help="FILE.mp4 or FILE.gif")
    p.add_argument("--fps", type=float, default=30.0, help="frames per second (30)")
    p.add_argument("--width", type=int, default=960, help="pixels, even (960)")
    p.add_argument("--height", type=int, default=540, help="pixels, even (540)")
    p.add_argument(
        "--start", type=float, default=0.0, metavar="S", help="skip the run's first S seconds (0)"
    )
    p.add_argument(
        "--duration",
        type=float,
        default=None,
        metavar="S",
        help="render at most S seconds (the whole run)",
    )
    p.add_argument(
        "--arm",
        choices=("left", "right"),
        default="left",
        help="the operator's driving arm, marked in red (left)",
    )
    p.add_argument(
        "--scene",
        type=Path,
        default=None,
        metavar="FILE",
        help=f"collision scene JSON (RUN_DIR/{SCENE_FILE} when present)",
    )
    p.add_argument(
        "--video",
        type=Path,
        default=None,
        metavar="FILE",
        help="the video or image folder the run's skeleton came from (the run's source when it "
        "is one)",
    )
    p.add_argument(
        "--camera-hfov-deg",
        type=float,
        default=None,
        metavar="DEG",
        help="the field of view the server placed the skeleton with (the server's default)",
    )
    p.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="progress bar on stderr (default: when stderr is a terminal)",
    )
    return p


def write_video(path: Path, frames: Iterable[npt.NDArray[np.uint8]], fps: float) -> int:
    """Encode frames (RGB uint8) to `path` by its suffix; returns the frame count."""
    count = 0
    if path.suffix.lower() == ".gif":
        from PIL import Image

        images = [
            Image.fromarray(f).quantize(colors=GIF_COLOURS, method=Image.Quantize.MEDIANCUT)
            for f in frames
        ]
        if not images:
            return 0
        images[0].save(
            path,
            save_all=True,
            append_images=images[1:],
            duration=round(1000 / fps),
            loop=0,
            optimize=False,
        )
        return len(images)
    import imageio.v2 as imageio

    writer = imageio.get_writer(
        path,
        format="FFMPEG",
        mode="I",
        fps=fps,
        codec="libx264",
        quality=MP4_QUALITY,
        macro_block_size=2,
        pixelformat="yuv420p",
        ffmpeg_log_level="error",
    )
    try:
        for frame in frames:
            writer.append_data(frame)
            count += 1
    finally:
        writer.close()
    return count


def _video_panel(run_dir: Path, video: Path | None, hfov_deg: float | None, arm: str) -> Any:
    """The video panel of a run from a video (`--video`, or the run's source), else None."""
    from run_files.names import FRAME_LOG, SUMMARY
    from teleop_server.errors import MediaError
    from teleop_server.sources.vision.media import parse_media
    from teleop_server.sources.vision.settings import DEFAULT_HFOV_DEG, HFOV_RANGE_DEG
    from visual.video_panel import VideoPanel

    if video is None:
        try:
            source = json.loads((run_dir / SUMMARY).read_text(encoding="utf-8")).get("source")
        except (OSError, ValueError):
            return None
        if not isinstance(source, str) or source == "camera" or source.startswith("camera:"):
            return None
        video = Path(source)
        if not video.exists():
            return None  # a run from a video that is not here: the stick figure
    try:
        media = parse_media(str(video))
    except MediaError as exc:
        raise VisualError(str(exc)) from exc
    if media is None or media.live:
        raise ValueError(f"--video {video}: not a video file or a folder of images")
    if not (run_dir / FRAME_LOG).exists():
        raise VisualError(f"{run_dir}: no {FRAME_LOG} to find each tick's video frame")
    hfov = DEFAULT_HFOV_DEG if hfov_deg is None else hfov_deg
    if not HFOV_RANGE_DEG[0] <= hfov <= HFOV_RANGE_DEG[1]:
        low, high = HFOV_RANGE_DEG
        raise ValueError(f"--camera-hfov-deg must be in [{low:g}, {high:g}]")
    return VideoPanel(media, run_dir / FRAME_LOG, hfov_deg=hfov, arm=arm)


def render_run(
    run_dir: Path,
    out: Path,
    *,
    fps: float = 30.0,
    width: int = 960,
    height: int = 540,
    start_s: float = 0.0,
    duration_s: float | None = None,
    arm: str = "left",
    scene: Path | None = None,
    progress: bool = False,
    video: Path | None = None,
    camera_hfov_deg: float | None = None,
) -> tuple[int, float]:
    """Render `run_dir` to `out`; returns (frames, seconds spent). VisualError when it cannot."""
    from tqdm import tqdm

    from visual.body import describe_run
    from visual.render import FrameLayout, frame_times, render_frames, run_camera, run_world
    from visual.run_files import load_run
    from visual.world import load_scene

    if out.suffix.lower() not in FORMATS:
        raise ValueError("--out must end in .mp4 or .gif")
    FrameLayout(width=width, height=height, arm=arm)  # the size and arm checked before the run
    run = load_run(run_dir)
    description = describe_run(run)
    if scene is None and (run_dir / SCENE_FILE).exists():
        scene = run_dir / SCENE_FILE
    obstacles = load_scene(scene) if scene is not None else None
    times = frame_times(run, fps, None if duration_s is None else start_s + duration_s)
    times = times[times >= run.t_s[0] + start_s]
    panel = _video_panel(run_dir, video, camera_hfov_deg, arm)
    started = time.perf_counter()
    with run_world(run, description, obstacles) as world:
        layout = FrameLayout(width=width, height=height, arm=arm, camera=run_camera(run, world))
        frames = tqdm(
            render_frames(run, times, layout, world, side_panel=panel),
            total=len(times),
            unit="frame",
            desc="teleop-render",
            disable=not progress,
            file=sys.stderr,
        )
        try:
            count = write_video(out, frames, fps)
        except OSError as exc:
            raise VisualError(f"cannot write {out}: {exc.strerror or exc}") from exc
    return count, time.perf_counter() - started


def main(argv: Sequence[str] | None = None) -> int:
    """Run `teleop-render`; returns the exit code."""
    try:
        args = build_parser().parse_args(argv)
        if args.duration is not None and not args.duration > 0:
            raise UsageError("--duration must be positive")
        if not args.start >= 0:
            raise UsageError("--start must not be negative")
        if not 0 < args.fps <= MAX_FPS:
            raise UsageError(f"--fps must be in (0, {MAX_FPS:g}]")
    except UsageError as exc:
        print(f"teleop-render: error: {exc} (see --help)", file=sys.stderr)
        return EXIT_USAGE
    except SystemExit as exc:  # --help
        return exc.code if isinstance(exc.code, int) else EXIT_OK
    progress = sys.stderr.isatty() if args.progress is None else bool(args.progress)
    try:
        count, spent_s = render_run(
            args.run_dir,
            args.out,
            fps=args.fps,
            width=args.width,
            height=args.height,
            start_s=args.start,
            duration_s=args.duration,
            arm=args.arm,
            scene=args.scene,
            progress=progress,
            video=args.video,
            camera_hfov_deg=args.camera_hfov_deg,
        )
    except ValueError as exc:
        print(f"teleop-render: error: {exc} (see --help)", file=sys.stderr)
        return EXIT_USAGE
    except VisualError as exc:
        print(f"teleop-render: error: {exc}", file=sys.stderr)
        return EXIT_FAILURE
    print(
        f"teleop-render: {args.out}: {count} frames, {args.width}x{args.height}, "
        f"rendered at {count / spent_s:.1f} frames/s"
    )
    return EXIT_OK
