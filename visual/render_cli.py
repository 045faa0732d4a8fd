"""`teleop-render`: a run folder to a video of the robot and the operator.

    teleop-render RUN_DIR --out FILE.{mp4,gif} [--fps 30] [--width 960] [--height 540]
                  [--start S] [--duration S] [--arm {left,right}] [--scene FILE] [--progress]
                  [--video FILE] [--camera-hfov-deg DEG]
    teleop-render --config FILE.toml [flags that override it] [--print-config]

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

import json
import sys
import time
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from teleop_cli.errors import EXIT_USAGE
from teleop_cli.model_cli import ModelCommandLine
from visual.errors import VisualError
from visual.render_config import FORMATS, SCENE_FILE, RenderConfig

EXIT_OK = 0
EXIT_FAILURE = 1
MP4_QUALITY = 7
"""imageio's libx264 quality (0-10): small files, the robot's edges stay sharp."""
GIF_COLOURS = 64

COMMAND_LINE = ModelCommandLine(
    RenderConfig,
    prog="teleop-render",
    description="Render a run folder to an MP4 or GIF video. Every flag and RUN_DIR is a key of "
    "the --config file.",
)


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
    from media.errors import MediaError
    from media.pinhole import DEFAULT_HFOV_DEG, HFOV_RANGE_DEG
    from media.spec import parse_media
    from run_files.names import FRAME_LOG, SUMMARY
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
    parsed = COMMAND_LINE.parse_or_status(argv)
    if isinstance(parsed, int):
        return parsed
    config = parsed.config
    progress = sys.stderr.isatty() if config.progress is None else config.progress
    try:
        count, spent_s = render_run(
            config.run_dir,
            config.out_path,
            fps=config.fps,
            width=config.width_px,
            height=config.height_px,
            start_s=config.start_s,
            duration_s=config.duration_s,
            arm=config.arm,
            scene=config.scene_path,
            progress=progress,
            video=config.video_path,
            camera_hfov_deg=config.camera_hfov_deg,
        )
    except ValueError as exc:
        print(f"teleop-render: error: {exc} (see --help)", file=sys.stderr)
        return EXIT_USAGE
    except VisualError as exc:
        print(f"teleop-render: error: {exc}", file=sys.stderr)
        return EXIT_FAILURE
    print(
        f"teleop-render: {config.out_path}: {count} frames, {config.width_px}x{config.height_px}, "
        f"rendered at {count / spent_s:.1f} frames/s"
    )
    return EXIT_OK
