"""A pose estimator's 33 landmarks -> the named points of a skeleton frame (SPEC section 3).

The estimator (BlazePose, `teleop_server.sources.vision.estimator`) gives per landmark its image
position (normalised to the image's width and height), a visibility (0..1) and a metric 3-D
"world" position: metres, origin between the hips, axes aligned with the camera (x right,
y down, z away from the camera). The world landmarks give the body's shape but not where it
stands; that comes from the image through a pinhole camera of horizontal field of view
``hfov_deg``, focal length ``f = (width / 2) / tan(hfov / 2)`` pixels, centred:

- the anchor is the neck (the midpoint of the shoulders), seen at pixel ``(u, v)``;
- its distance is ``Z = f * L / l``: ``L`` the summed lengths, in metres, of the torso's
  segments (shoulder to shoulder, each shoulder to its hip, hip to hip; those whose ends are
  visible) projected onto the image plane (their world x and y), ``l`` the same segments'
  lengths in pixels. A person twice as close looks twice as large: ``Z`` halves;
- the neck is at ``Z * ((u - cx) / f, (v - cy) / f, 1)`` in the camera optical frame, and every
  other point at the neck plus its world offset from the world neck.

A sideways step of ``d`` pixels in the image is ``d * L / l`` metres whatever the field of view;
the field of view scales only the distance (and so the steps towards and away from the camera).
The world landmarks are those of an average-sized adult: a child or a tall person is placed a
little too close or too far, in proportion.

Names follow SPEC 3: ``neck`` the shoulders' midpoint, ``torso`` the midpoint of shoulders and
hips, ``head`` the nose (the ears' midpoint when the nose is not visible), ``wrist`` the wrist
landmark, ``fingertip`` the midpoint of the index and little-finger knuckles, ``hand`` the wrist
moved `HAND_FRACTION` of the way towards them (the palm's centre, where a NiTE tracker puts the
hand); ``foot`` the ankle. Left and right are the person's own (the estimator's, on an image that
is not mirrored). A landmark whose visibility is below ``min_visibility`` is missing, and so is
every point made from it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from media.pinhole import PinholeCamera
from teleop_server.errors import SourceError

__all__ = ["HAND_FRACTION", "LANDMARKS", "Landmarks", "skeleton_points"]

FloatArray = npt.NDArray[np.float64]

LANDMARKS = 33
"""BlazePose's landmark count (the indices below are its)."""
NOSE, LEFT_EAR, RIGHT_EAR = 0, 7, 8
SHOULDER = {"left": 11, "right": 12}
ELBOW = {"left": 13, "right": 14}
WRIST = {"left": 15, "right": 16}
PINKY = {"left": 17, "right": 18}
INDEX = {"left": 19, "right": 20}
HIP = {"left": 23, "right": 24}
KNEE = {"left": 25, "right": 26}
ANKLE = {"left": 27, "right": 28}
TORSO_SEGMENTS = (
    (SHOULDER["left"], SHOULDER["right"]),
    (SHOULDER["left"], HIP["left"]),
    (SHOULDER["right"], HIP["right"]),
    (HIP["left"], HIP["right"]),
)
HAND_FRACTION = 0.5
"""The palm's centre lies about halfway from the wrist to the knuckles."""
MIN_TORSO_PIXELS = 4.0
"""Below this the torso is too small in the image to give a distance."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Landmarks:
    """One image's landmarks: `image_xy` (33, 2) normalised to [0, 1] across the image's width
    and height, `visibility` (33,), `world_m` (33, 3) metres, camera-aligned axes."""

    image_xy: FloatArray
    visibility: FloatArray
    world_m: FloatArray

    def __post_init__(self) -> None:
        shapes = (self.image_xy.shape, self.visibility.shape, self.world_m.shape)
        if shapes != ((LANDMARKS, 2), (LANDMARKS,), (LANDMARKS, 3)):
            raise SourceError(f"landmarks must be 33 x 2, 33 and 33 x 3, got {shapes}")


def skeleton_points(
    landmarks: Landmarks, camera: PinholeCamera, min_visibility: float
) -> dict[str, FloatArray]:
    """The frame's points (camera optical frame, metres) from one image's landmarks; empty when
    the shoulders are not both visible (no neck: the frame is invalid, SPEC 3)."""
    seen = landmarks.visibility >= min_visibility
    if not (seen[SHOULDER["left"]] and seen[SHOULDER["right"]]):
        return {}
    pixels = landmarks.image_xy * np.array([camera.width_px, camera.height_px], dtype=np.float64)
    world = landmarks.world_m
    pixel_length = metric_length = 0.0
    for a, b in TORSO_SEGMENTS:
        if seen[a] and seen[b]:
            pixel_length += float(np.hypot(*(pixels[a] - pixels[b])))
            metric_length += float(np.hypot(*(world[a, :2] - world[b, :2])))
    if pixel_length < MIN_TORSO_PIXELS or metric_length <= 0.0:
        return {}
    f = camera.focal_px
    depth_m = f * metric_length / pixel_length
    left_s, right_s = SHOULDER["left"], SHOULDER["right"]
    neck_px = (pixels[left_s] + pixels[right_s]) / 2.0
    neck_world = (world[left_s] + world[right_s]) / 2.0
    neck = np.array(
        [
            depth_m * (neck_px[0] - camera.width_px / 2.0) / f,
            depth_m * (neck_px[1] - camera.height_px / 2.0) / f,
            depth_m,
        ]
    )
    placed = world - neck_world + neck  # every landmark in the camera optical frame

    points: dict[str, FloatArray] = {"neck": neck}

    def put(name: str, *indices: int) -> bool:
        """The mean of the landmarks `indices` as `name`, if every one is visible."""
        if all(seen[i] for i in indices):
            points[name] = placed[list(indices)].mean(axis=0)
            return True
        return False

    if not put("head", NOSE):
        put("head", LEFT_EAR, RIGHT_EAR)
    put("torso", left_s, right_s, HIP["left"], HIP["right"])
    for side in ("left", "right"):
        put(f"{side}_shoulder", SHOULDER[side])
        put(f"{side}_elbow", ELBOW[side])
        put(f"{side}_hip", HIP[side])
        put(f"{side}_knee", KNEE[side])
        put(f"{side}_foot", ANKLE[side])
        has_wrist = put(f"{side}_wrist", WRIST[side])
        has_knuckles = put(f"{side}_fingertip", INDEX[side], PINKY[side])
        if has_wrist and has_knuckles:
            wrist, knuckles = points[f"{side}_wrist"], points[f"{side}_fingertip"]
            points[f"{side}_hand"] = wrist + HAND_FRACTION * (knuckles - wrist)
        elif has_wrist or has_knuckles:  # the hand is seen; without both, joints 4-5 hold
            points[f"{side}_hand"] = points[f"{side}_wrist" if has_wrist else f"{side}_fingertip"]
    return points
