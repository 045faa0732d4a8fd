"""Test media for the camera and video sources, made at test time from a real photo.

The photo is scikit-image's ``camera.png`` (a man with a camera on a tripod, 512 x 512 grey;
"No copyright restrictions. CC0 by the photographer (Lav Varshney)", scikit-image's
`skimage.data.camera`), read from the installed wheel: nothing is downloaded and no binary is
committed. It is pasted onto a larger canvas with a known motion: first moved sideways at a
fixed size (`SHIFT_PX` in all), then scaled up in place (`SCALES`), so that a test knows how far
and in which direction the person moved, in pixels and in apparent size.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import numpy.typing as npt

Image = npt.NDArray[np.uint8]

CANVAS_W, CANVAS_H = 640, 480
BASE_SCALE = 0.6
"""The photo's size on the canvas while it moves sideways (307 x 307 pixels)."""
SHIFT_FRAMES = 8
SHIFT_PX = 160
"""How far the photo moves right over the first `SHIFT_FRAMES` frames (canvas pixels)."""
START_CENTRE_PX = 240.0
"""The photo's centre (x) in the first frame; the shift ends with it at x = 400. The person
detector finds this man at sizes 0.55 to 0.7 wherever he stands on the canvas, but not reliably
larger (his camera and tripod then fill the frame): the motion stays inside that range."""
SCALES = (0.55, 0.6, 0.65, 0.7)
"""The photo's size in the frames after the shift (centred where the shift ended)."""
FPS = 15.0
GREY = 128


def photo() -> Image:
    """The CC0 photo, RGB."""
    import cv2

    path = Path(str(resources.files("skimage") / "data" / "camera.png"))
    grey = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    if grey is None:
        raise FileNotFoundError(path)
    return np.asarray(np.repeat(grey[:, :, None], 3, axis=2), dtype=np.uint8)


@dataclass(frozen=True, slots=True)
class Placement:
    """Where the photo is on the canvas: its top-left corner and its scale."""

    left_px: float
    top_px: float
    scale: float


def placements() -> list[Placement]:
    """The photo's placement in every frame of the test video."""
    half = 256 * BASE_SCALE
    centre_y = CANVAS_H / 2
    shifts = [
        Placement(
            left_px=START_CENTRE_PX + SHIFT_PX * i / (SHIFT_FRAMES - 1) - half,
            top_px=centre_y - half,
            scale=BASE_SCALE,
        )
        for i in range(SHIFT_FRAMES)
    ]
    centre_x = START_CENTRE_PX + SHIFT_PX
    grown = [
        Placement(left_px=centre_x - 256 * s, top_px=centre_y - 256 * s, scale=s) for s in SCALES
    ]
    return shifts + grown


def frame(placement: Placement, picture: Image | None = None) -> Image:
    """One canvas with the photo placed (an affine warp: exact sub-pixel placement)."""
    import cv2

    source = photo() if picture is None else picture
    matrix = np.array(
        [[placement.scale, 0.0, placement.left_px], [0.0, placement.scale, placement.top_px]]
    )
    warped = cv2.warpAffine(
        source,
        matrix,
        (CANVAS_W, CANVAS_H),
        flags=cv2.INTER_AREA,
        borderMode=cv2.BORDER_CONSTANT,
        borderValue=(GREY, GREY, GREY),
    )
    return np.asarray(warped, dtype=np.uint8)


def frames() -> list[Image]:
    picture = photo()
    return [frame(p, picture) for p in placements()]


def write_video(path: Path, images: list[Image], fps: float = FPS) -> Path:
    """An MJPEG AVI (OpenCV's own encoder) of RGB images."""
    import cv2

    writer = cv2.VideoWriter(
        str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, (images[0].shape[1], images[0].shape[0])
    )
    if not writer.isOpened():
        raise OSError(f"cannot write {path}")
    try:
        for image in images:
            writer.write(cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    finally:
        writer.release()
    return path


def write_folder(path: Path, images: list[Image]) -> Path:
    """The images as PNG files named in order."""
    import cv2

    path.mkdir(parents=True, exist_ok=True)
    for index, image in enumerate(images):
        cv2.imwrite(str(path / f"frame_{index:04d}.png"), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    return path


def person_video(path: Path) -> Path:
    """The test video: the photo moved sideways, then scaled up."""
    return write_video(path, frames())


def empty_video(path: Path, count: int = 6) -> Path:
    """A video of a plain grey canvas: no person in it."""
    blank = np.full((CANVAS_H, CANVAS_W, 3), GREY, dtype=np.uint8)
    return write_video(path, [blank] * count)
