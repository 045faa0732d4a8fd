"""The ground floor's media: the pinhole camera refuses what cannot be, the media grammar's
errors are the media root's, and the ROS-PC's `MediaError` is both its own source error and a
media error (every ``except`` of either kind holds)."""

from __future__ import annotations

import math

import pytest

from media.errors import CameraModelError, MediaError
from media.pinhole import HFOV_RANGE_DEG, PinholeCamera
from media.spec import parse_media
from teleop_server.errors import MediaError as ServerMediaError
from teleop_server.errors import SourceError, media_errors


def test_a_bad_camera_is_refused() -> None:
    with pytest.raises(CameraModelError, match="field of view"):
        PinholeCamera(width_px=640, height_px=480, hfov_deg=math.nan)
    with pytest.raises(CameraModelError, match=r"must be in \[1, 179\] degrees"):
        PinholeCamera(width_px=640, height_px=480, hfov_deg=HFOV_RANGE_DEG[1] + 1.0)
    with pytest.raises(CameraModelError, match="image size must be positive, got 0x480"):
        PinholeCamera(width_px=0, height_px=480, hfov_deg=60.0)


def test_a_camera_model_error_is_a_media_error_and_a_value_error() -> None:
    assert issubclass(CameraModelError, MediaError)
    assert issubclass(CameraModelError, ValueError)


def test_a_bad_camera_device_is_a_media_error() -> None:
    with pytest.raises(MediaError, match=r"^camera:x: the camera must be camera or camera:N"):
        parse_media("camera:x")


def test_the_server_s_media_error_is_a_source_error_and_a_media_error() -> None:
    assert issubclass(ServerMediaError, SourceError)
    assert issubclass(ServerMediaError, MediaError)


def test_the_sources_boundary_gives_the_server_s_error_with_the_same_message() -> None:
    with pytest.raises(ServerMediaError) as caught, media_errors():
        parse_media("camera:x")
    assert str(caught.value) == "camera:x: the camera must be camera or camera:N, N a device number"
    assert type(caught.value.__cause__) is MediaError
