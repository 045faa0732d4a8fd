"""Video frames of a run: the robot (pybullet TinyRenderer) beside the operator's stick figure.

Each video frame at time ``t`` shows the tick in force at ``t``: the robot in that tick's body
(its measured joints; a robot with postures and a floating base, the NAO, its undriven joints in
their posture and its base where the walk took it, `visual.body`), the skeleton frame of that
tick's newest applied packet (from the frame log), and as text the time, the packet seq, the
measured and commanded joints by name in degrees and a walking robot's floor pose. Frames are
numpy RGB arrays; `teleop-render` encodes them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt
from PIL import Image, ImageDraw, ImageFont

from collision.scene import Scene
from lpc.kit import RobotDescription
from skeleton.bones import bone_segments
from visual.body import RunBody
from visual.run_files import Points, Run
from visual.world import BACKGROUND_RGB, Camera, RobotWorld

__all__ = ["FrameLayout", "frame_times", "render_frames", "run_camera", "run_world"]

Uint8Array = npt.NDArray[np.uint8]
ROBOT_SHARE = 0.62
"""Width of the robot's part of the frame; the skeleton panel has the rest."""
SKELETON_HEIGHT_M = 2.2
"""Operator height the skeleton panel shows (head to feet with a margin)."""
PANEL_RGB = (250, 250, 252)
BONE_RGB = (90, 90, 100)
DRIVING_RGB = (210, 40, 40)
TEXT_RGB = (20, 20, 30)
WALK_GRID_M = 0.1
"""The floor grid under a walking robot (the NAO walks 0.05 m/s): its motion shows against it."""
WALK_FLOOR_MARGIN_M = 1.0


@dataclass(frozen=True, slots=True, kw_only=True)
class FrameLayout:
    """The video frame's size (pixels, even for the encoder) and what it shows."""

    width: int = 960
    height: int = 540
    arm: str = "left"
    camera: Camera = field(default_factory=Camera)

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            value = getattr(self, name)
            if value < 64 or value % 2:
                raise ValueError(f"--{name} must be an even number of pixels, at least 64")
        if self.arm not in ("left", "right"):
            raise ValueError("--arm must be left or right")


def run_world(run: Run, description: RobotDescription, scene: Scene | None = None) -> RobotWorld:
    """The robot's world: for a walking robot, a floor that covers its path with a grid on it."""
    if run.floor is None or description.floating_base is None:
        return RobotWorld(description, scene)
    path = run.floor[:, :2]
    low, high = path.min(axis=0), path.max(axis=0)
    center = (float(low[0] + high[0]) / 2, float(low[1] + high[1]) / 2)
    half = float(np.max(high - low)) / 2 + WALK_FLOOR_MARGIN_M
    return RobotWorld(
        description, scene, floor_center_m=center, floor_half_m=half, grid_m=WALK_GRID_M
    )


def run_camera(run: Run, world: RobotWorld) -> Camera:
    """The default camera (a Comau-sized robot); a walking robot's frames it and its path."""
    if not world.floating or run.floor is None:
        return Camera()
    return Camera.framing(world.height_m(), run.floor[:, :2])


def frame_times(run: Run, fps: float, duration_s: float | None = None) -> npt.NDArray[np.float64]:
    """The times (s, the CSV's clock) of the video frames: every 1/fps from the first tick."""
    if not (math.isfinite(fps) and fps > 0):
        raise ValueError("--fps must be positive")
    length = run.duration_s if duration_s is None else min(duration_s, run.duration_s)
    count = max(1, int(length * fps) + 1)
    times: npt.NDArray[np.float64] = run.t_s[0] + np.arange(count, dtype=np.float64) / fps
    return times


def _skeleton_panel(
    draw: ImageDraw.ImageDraw, box: tuple[int, int, int, int], points: Points | None, arm: str
) -> None:
    left, top, right, bottom = box
    draw.rectangle(box, fill=PANEL_RGB)
    draw.text((left + 8, top + 6), f"operator (camera view, {arm} arm drives)", fill=TEXT_RGB)
    if not points or "neck" not in points:
        draw.text((left + 8, top + 26), "no skeleton frame for this tick", fill=TEXT_RGB)
        return
    scale = (bottom - top) / SKELETON_HEIGHT_M
    neck = points["neck"]
    cx, cy = (left + right) / 2, top + 0.28 * (bottom - top)

    def xy(p: Sequence[float]) -> tuple[float, float]:
        return (cx + (p[0] - neck[0]) * scale, cy + (p[1] - neck[1]) * scale)

    for a, b, driving in bone_segments(points, arm):
        draw.line(
            [xy(a), xy(b)], fill=DRIVING_RGB if driving else BONE_RGB, width=5 if driving else 3
        )
    if "head" in points:
        hx, hy = xy(points["head"])
        r = 0.09 * scale
        draw.ellipse((hx - r, hy - r, hx + r, hy + r), outline=BONE_RGB, width=3)


def _text_block(
    draw: ImageDraw.ImageDraw,
    body: RunBody,
    tick: int,
    t_s: float,
    font: ImageFont.ImageFont | ImageFont.FreeTypeFont,
) -> None:
    run = body.run
    meas = np.degrees(run.meas[tick])
    cmd = np.degrees(run.cmd[tick])
    names = body.description.joint_names
    width = max(len(name) for name in names)
    lines = [
        f"t {t_s - run.t_s[0]:6.2f} s   tick {tick}   seq {int(run.seq[tick])}   "
        + ("mirror" if run.mirror else "same heading"),
        f"{'joint':<{width}}   measured  command (deg)",
    ]
    lines += [f"{names[j]:<{width}}   {meas[j]:+8.2f}  {cmd[j]:+8.2f}" for j in range(6)]
    floor = run.floor
    if body.floating and floor is not None:
        x, y, yaw = floor[tick]
        posture = ""
        if run.posture is not None and body.posture_names:
            index = min(max(int(run.posture[tick]), 0), len(body.posture_names) - 1)
            posture = f"   {body.posture_names[index]}"
        lines.append(f"base x {x:+.3f} m  y {y:+.3f} m  yaw {np.degrees(yaw):+.1f} deg{posture}")
    draw.multiline_text((10, 8), "\n".join(lines), fill=TEXT_RGB, font=font, spacing=3)


def _font(size: int) -> ImageFont.ImageFont | ImageFont.FreeTypeFont:
    try:
        return ImageFont.load_default(size=size)
    except (OSError, ImportError, TypeError):
        return ImageFont.load_default()


SidePanel = Callable[[Image.Image, tuple[int, int, int, int], int], None]
"""Draws the right-hand panel (canvas, box, the tick's packet seq) instead of the stick figure:
`visual.video_panel.VideoPanel` for a run from a video."""


def render_frames(
    run: Run,
    times_s: Sequence[float],
    layout: FrameLayout,
    world: RobotWorld,
    frames: Mapping[int, Points] | None = None,
    side_panel: SidePanel | None = None,
) -> Iterator[Uint8Array]:
    """One RGB frame (height x width x 3) per time, the robot `world`'s (its description's);
    `frames` overrides the run's frame log, `side_panel` draws the right-hand panel instead of
    the stick figure."""
    skeletons = run.frames if frames is None else frames
    body = RunBody(run, world.description)
    robot_width = int(layout.width * ROBOT_SHARE) // 2 * 2
    font = _font(max(11, layout.height // 36))
    for t_s in times_s:
        tick = run.tick_at(float(t_s))
        world.set_body(body.at(tick))
        robot = world.render(robot_width, layout.height, layout.camera)
        canvas = Image.new("RGB", (layout.width, layout.height), BACKGROUND_RGB)
        canvas.paste(Image.fromarray(robot), (0, 0))
        draw = ImageDraw.Draw(canvas)
        box = (robot_width, 0, layout.width - 1, layout.height - 1)
        if side_panel is not None:
            side_panel(canvas, box, int(run.seq[tick]))
        else:
            _skeleton_panel(draw, box, skeletons.get(int(run.seq[tick])), layout.arm)
        _text_block(draw, body, tick, float(t_s), font)
        yield np.asarray(canvas, dtype=np.uint8)
