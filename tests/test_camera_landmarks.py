"""Landmarks -> SPEC 3 points: the names, the pinhole placement and the visibility rule."""

from __future__ import annotations

import numpy as np
import pytest

from media.pinhole import PinholeCamera
from teleop_server.errors import SourceError
from teleop_server.sources.vision.landmarks import (
    ANKLE,
    ELBOW,
    HAND_FRACTION,
    HIP,
    INDEX,
    LANDMARKS,
    LEFT_EAR,
    NOSE,
    PINKY,
    RIGHT_EAR,
    SHOULDER,
    WRIST,
    Landmarks,
    skeleton_points,
)

CAMERA = PinholeCamera(width_px=640, height_px=480, hfov_deg=60.0)


def body(*, shift_px: float = 0.0, scale: float = 1.0, hidden: tuple[int, ...] = ()) -> Landmarks:
    """A person facing the camera: world landmarks of a 0.4 m wide, 0.5 m tall torso, seen
    at `scale` x 100 pixels per metre (so 1 m = 100 px at scale 1), centred + `shift_px`."""
    world = np.zeros((LANDMARKS, 3))
    world[SHOULDER["left"]] = (0.2, -0.5, 0.0)
    world[SHOULDER["right"]] = (-0.2, -0.5, 0.0)
    world[HIP["left"]] = (0.15, 0.0, 0.0)
    world[HIP["right"]] = (-0.15, 0.0, 0.0)
    world[ELBOW["left"]] = (0.45, -0.45, -0.1)
    world[WRIST["left"]] = (0.6, -0.6, -0.2)
    world[INDEX["left"]] = (0.7, -0.65, -0.2)
    world[PINKY["left"]] = (0.7, -0.6, -0.25)
    world[ELBOW["right"]] = (-0.3, -0.25, 0.0)
    world[WRIST["right"]] = (-0.3, 0.0, 0.0)
    world[NOSE] = (0.0, -0.7, -0.1)
    world[LEFT_EAR] = (0.07, -0.72, 0.0)
    world[RIGHT_EAR] = (-0.07, -0.72, 0.0)
    world[ANKLE["left"]] = (0.15, 0.9, 0.0)
    pixels = world[:, :2] * 100.0 * scale + (320.0 + shift_px, 240.0)
    visibility = np.ones(LANDMARKS)
    visibility[list(hidden)] = 0.1
    return Landmarks(image_xy=pixels / (640.0, 480.0), visibility=visibility, world_m=world)


def test_the_neck_is_placed_by_image_position_and_apparent_size() -> None:
    points = skeleton_points(body(), CAMERA, 0.5)
    f = CAMERA.focal_px
    # 100 px per metre: the distance is f / 100 m; the neck is 50 px above the centre.
    assert points["neck"] == pytest.approx([0.0, -0.5, f / 100.0])
    twice = skeleton_points(body(scale=2.0), CAMERA, 0.5)
    assert twice["neck"][2] == pytest.approx(points["neck"][2] / 2.0)


def test_a_sideways_shift_in_pixels_is_metres_whatever_the_field_of_view() -> None:
    for hfov in (40.0, 60.0, 90.0):
        camera = PinholeCamera(width_px=640, height_px=480, hfov_deg=hfov)
        still = skeleton_points(body(), camera, 0.5)["neck"]
        moved = skeleton_points(body(shift_px=50.0), camera, 0.5)["neck"]
        assert moved - still == pytest.approx([0.5, 0.0, 0.0])  # 50 px at 100 px/m


def test_the_body_shape_is_the_world_landmarks() -> None:
    points = skeleton_points(body(), CAMERA, 0.5)
    width = points["left_shoulder"] - points["right_shoulder"]
    assert width == pytest.approx([0.4, 0.0, 0.0])
    assert points["left_shoulder"][0] > points["right_shoulder"][0]  # their left: image right
    assert points["left_hip"][1] > points["left_shoulder"][1]  # hips below: y down


def test_spec_3_names_are_made_from_their_landmarks() -> None:
    points = skeleton_points(body(), CAMERA, 0.5)
    neck = points["neck"]
    shoulders = (points["left_shoulder"] + points["right_shoulder"]) / 2
    hips = (points["left_hip"] + points["right_hip"]) / 2
    assert neck == pytest.approx(shoulders)
    assert points["torso"] == pytest.approx((shoulders + hips) / 2)
    offset = neck - np.array([0.0, -0.5, 0.0])  # world -> camera: a translation
    knuckles = np.array([0.7, -0.625, -0.225]) + offset
    wrist = np.array([0.6, -0.6, -0.2]) + offset
    assert points["left_wrist"] == pytest.approx(wrist)
    assert points["left_fingertip"] == pytest.approx(knuckles)
    assert points["left_hand"] == pytest.approx(wrist + HAND_FRACTION * (knuckles - wrist))
    assert points["head"] == pytest.approx(np.array([0.0, -0.7, -0.1]) + offset)
    assert points["left_foot"] == pytest.approx(np.array([0.15, 0.9, 0.0]) + offset)


def test_a_landmark_below_the_visibility_threshold_is_missing() -> None:
    points = skeleton_points(body(hidden=(INDEX["left"],)), CAMERA, 0.5)
    assert "left_fingertip" not in points  # joints 4-5 then hold (SPEC 3)
    assert points["left_hand"] == pytest.approx(points["left_wrist"])
    without_wrist = skeleton_points(body(hidden=(WRIST["left"],)), CAMERA, 0.5)
    assert "left_wrist" not in without_wrist
    assert "left_hand" in without_wrist  # the knuckles are seen: the hand is
    no_nose = skeleton_points(body(hidden=(NOSE,)), CAMERA, 0.5)
    ears = (no_nose["neck"] - [0.0, -0.5, 0.0]) + [0.0, -0.72, 0.0]
    assert no_nose["head"] == pytest.approx(ears)
    no_hips = skeleton_points(body(hidden=(HIP["left"],)), CAMERA, 0.5)
    assert "torso" not in no_hips and "neck" in no_hips


def test_without_both_shoulders_there_is_no_frame() -> None:
    assert skeleton_points(body(hidden=(SHOULDER["right"],)), CAMERA, 0.5) == {}
    assert skeleton_points(body(), CAMERA, 1.01) == {}


def test_a_bad_landmark_table_is_refused() -> None:
    """A bad camera is refused by the camera model itself (`tests/test_media.py`)."""
    with pytest.raises(SourceError, match="33"):
        Landmarks(image_xy=np.zeros((17, 2)), visibility=np.zeros(17), world_m=np.zeros((17, 3)))
