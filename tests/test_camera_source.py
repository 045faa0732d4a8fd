"""The video and image-folder sources with the real estimator on a real photo of a person.

The test video (`tests.camera_media`) moves a CC0 photo of a man sideways by a known number of
pixels, then scales it up in place: the skeleton must move with him (direction and metres),
come closer as he grows, keep his left on his left and his hips below his shoulders. A camera
cannot be opened here (no /dev/video*): its path shares the reader and the estimator with the
video's, and its newest-image grabber is tested on a real video read as fast as it decodes.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np
import pytest
from pydantic import ValidationError

from media.pinhole import DEFAULT_HFOV_DEG, PinholeCamera
from media.readers import CapturedImage, VideoReader
from media.spec import MediaSpec, parse_media
from teleop_server.errors import MediaError
from teleop_server.skeleton import CapturedFrame, SkeletonFrame
from teleop_server.sources import RECORDED, open_source
from teleop_server.sources.vision import pose_source
from teleop_server.sources.vision.latest import LatestImage
from teleop_server.sources.vision.pose_source import PoseSettings, PoseSource
from teleop_server.sources.vision.settings import CameraSettings
from teleop_server.sources.vision.stillness import StillnessGate
from tests import camera_media as media

FOCAL_PX = PinholeCamera(
    width_px=media.CANVAS_W, height_px=media.CANVAS_H, hfov_deg=DEFAULT_HFOV_DEG
).focal_px


@pytest.fixture(scope="module")
def video(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return media.person_video(tmp_path_factory.mktemp("video") / "person.avi")


@pytest.fixture(scope="module")
def video_frames(video: Path) -> list[SkeletonFrame]:
    return list(open_source(str(video)).frames())


def check_follows_the_person(frames: list[SkeletonFrame]) -> None:
    placements = media.placements()
    assert len(frames) == len(placements)
    assert all("neck" in f.joints for f in frames), "a person in every image"
    shift = slice(0, media.SHIFT_FRAMES)
    necks = np.array([f.joints["neck"] for f in frames])
    depth_m = float(np.mean(necks[shift, 2]))
    # Sideways: x follows the photo's shift, at the pinhole's metres per pixel at that depth.
    moved_px = np.array([p.left_px for p in placements[shift]])
    slope, _ = np.polyfit(moved_px, necks[shift, 0], 1)
    assert slope == pytest.approx(depth_m / FOCAL_PX, rel=0.15)
    assert np.corrcoef(moved_px, necks[shift, 0])[0, 1] > 0.98
    assert np.ptp(necks[shift, 1]) < 0.05  # no vertical motion
    assert np.ptp(necks[shift, 2]) < 0.15 * depth_m  # nor towards the camera
    # Closer: a person who looks s times as large is 1/s times as far (the estimator's body
    # size varies by a few per cent from image to image, and so does the distance).
    for placement, neck in zip(placements[shift.stop :], necks[shift.stop :], strict=True):
        assert neck[2] / depth_m == pytest.approx(media.BASE_SCALE / placement.scale, rel=0.15)
    first, last = placements[shift.stop].scale, placements[-1].scale
    assert necks[-1, 2] / necks[shift.stop, 2] == pytest.approx(first / last, rel=0.15)
    assert necks[-1, 2] < 0.95 * necks[shift.stop, 2]
    for frame in frames:
        joints = frame.joints
        assert joints["left_shoulder"][0] > joints["right_shoulder"][0], "left is left"
        width_m = float(np.linalg.norm(joints["left_shoulder"] - joints["right_shoulder"]))
        assert 0.2 < width_m < 0.5
        for side in ("left", "right"):
            if f"{side}_hip" in joints:
                assert joints[f"{side}_hip"][1] > joints[f"{side}_shoulder"][1] + 0.2
        assert 1.0 < joints["neck"][2] < 4.0  # in front of the camera, at a few metres


def test_the_skeleton_follows_the_person_in_a_video(video_frames: list[SkeletonFrame]) -> None:
    check_follows_the_person(video_frames)


def test_video_frames_keep_their_time_in_the_file_and_their_capture_times(
    video_frames: list[SkeletonFrame],
) -> None:
    times = [f.t_s for f in video_frames]
    assert times == pytest.approx([i / media.FPS for i in range(len(times))], abs=1e-3)
    for frame in video_frames:
        assert isinstance(frame, CapturedFrame)
        assert frame.estimated_ns > frame.capture_ns


def test_a_folder_of_images_is_a_source_like_a_video(tmp_path: Path) -> None:
    folder = media.write_folder(tmp_path / "images", media.frames())
    (folder / "notes.txt").write_text("not an image, not read\n")
    frames = list(open_source(str(folder), rate_hz=10.0).frames())
    check_follows_the_person(frames)
    assert [f.t_s for f in frames] == pytest.approx([i / 10.0 for i in range(len(frames))])


def test_a_video_starts_again_at_each_call_and_is_repeatable(video: Path) -> None:
    source = open_source(str(video))
    first = [f.joints["neck"] for f in source.frames()]
    again = [f.joints["neck"] for f in source.frames()]
    assert np.array(again) == pytest.approx(np.array(first), abs=1e-6)


def test_a_video_without_a_person_gives_empty_frames_and_says_so(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    source = open_source(str(media.empty_video(tmp_path / "empty.avi", 4)))
    frames = list(source.frames())
    assert len(frames) == 4 and all(not f.joints for f in frames)
    assert isinstance(source, PoseSource) and source.stats.without_person == 4
    assert "no person in any of the 4 images" in caplog.text


@pytest.mark.parametrize(
    ("spec", "kind", "device"), [("camera", "camera", 0), ("camera:3", "camera", 3)]
)
def test_camera_specs(spec: str, kind: str, device: int) -> None:
    parsed = parse_media(spec)
    assert parsed is not None and parsed.kind == kind and parsed.device == device
    assert parsed.live and parsed.name == f"camera:{device}"


def test_bad_media_are_one_line_errors_naming_the_source(tmp_path: Path) -> None:
    not_a_video = tmp_path / "notes.mp4"
    not_a_video.write_text("hello\n")
    empty_folder = tmp_path / "empty"
    empty_folder.mkdir()
    cases = {
        "camera:x": "camera:x: the camera must be camera or camera:N",
        "camera:57": "camera:57: cannot open the camera: no such device /dev/video57",
        str(tmp_path / "missing.mkv"): "missing.mkv: no such file",
        str(not_a_video): "notes.mp4: not a video that can be decoded",
        str(empty_folder): "empty: no images in the folder",
    }
    for spec, message in cases.items():
        with pytest.raises(MediaError) as caught:
            open_source(spec)
        assert message in str(caught.value) and "\n" not in str(caught.value)


def test_an_undecodable_image_in_a_folder_names_the_file(tmp_path: Path) -> None:
    folder = media.write_folder(tmp_path / "images", media.frames()[:2])
    (folder / "frame_0001.png").write_bytes(b"not a png")
    with pytest.raises(MediaError, match=r"frame_0001.png: not an image"):
        list(open_source(str(folder)).frames())


def test_the_grabber_keeps_the_newest_image_and_counts_the_stale_ones(video: Path) -> None:
    """A video read as fast as it decodes stands in for a camera faster than the estimator."""
    grabber = LatestImage(VideoReader(video))
    taken = []
    while (image := grabber.take()) is not None:
        taken.append(image.index)
        time.sleep(0.02)  # a slow estimator
    grabber.close()
    total = len(media.placements())
    assert grabber.read == total
    assert taken == sorted(taken) and len(set(taken)) == len(taken)
    assert grabber.stale == total - len(taken) and grabber.stale > 0
    assert taken[-1] == total - 1  # the newest is never dropped


class _CameraThatGoes:
    """Stands in for `CameraReader` on a machine without a camera: a real video's images as a
    camera delivers them (capture time now), then nothing, as `CameraReader.read` returns None
    once the device gave no image for its read timeout (unplugged)."""

    def __init__(self, video: Path, images: int) -> None:
        self.name = "camera:0"
        self._video = VideoReader(video)
        self._left = images
        self.closed = False

    def read(self) -> CapturedImage | None:
        if self._left == 0:
            return None
        self._left -= 1
        time.sleep(1 / 30)  # a camera's rate
        return self._video.read()

    def close(self) -> None:
        self.closed = True
        self._video.close()


def test_a_camera_that_goes_away_mid_run_ends_the_source_with_one_warning(
    video: Path, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    """The camera's own path (opened at start, its first image, the grabber thread, the live
    end): the frames it delivered, then the end of the source, one warning, the device closed."""
    cameras: list[_CameraThatGoes] = []

    def open_camera(spec: MediaSpec, *, rate_hz: float = 30.0) -> _CameraThatGoes:
        assert spec.kind == "camera"
        cameras.append(_CameraThatGoes(video, images=12))
        return cameras[-1]

    monkeypatch.setattr(pose_source, "open_reader", open_camera)
    spec = parse_media("camera")
    assert spec is not None
    source = PoseSource(spec)
    try:
        with caplog.at_level(logging.INFO, logger=pose_source.__name__):
            frames = list(source.frames())
        with pytest.raises(MediaError, match="cannot be replayed"):
            next(iter(source.frames()))
    finally:
        source.close()
    # The image read at start only showed that the camera delivers; of the other 11, the
    # grabber hands over the newest each time the estimator is free (the rest are stale).
    assert 1 <= len(frames) <= 11
    assert len(frames) + source.stats.stale == 11
    assert all(isinstance(f, CapturedFrame) and "neck" in f.joints for f in frames)
    gone = [r for r in caplog.records if "stopped delivering images" in r.getMessage()]
    assert len(gone) == 1 and gone[0].levelno == logging.WARNING
    assert gone[0].getMessage().startswith("camera:0: ")
    assert cameras[0].closed


class _Still:
    """A source whose operator walks in (moving), then stands still."""

    name = "still"
    traits = RECORDED

    def frames(self):  # type: ignore[no-untyped-def]
        for i in range(30):
            x = 0.1 * min(i, 10)  # moves 1 m over the first 10 frames, then still
            yield SkeletonFrame(
                t_s=i * 0.1,
                joints={
                    "neck": np.array([x, -0.4, 2.0]),
                    "left_shoulder": np.array([x + 0.2, -0.4, 2.0]),
                    "right_shoulder": np.array([x - 0.2, -0.4, 2.0]),
                    "left_hand": np.array([x + 0.4, 0.0, 1.8]),
                },
            )


def test_calibration_waits_for_stillness() -> None:
    frames = list(StillnessGate(_Still(), 1.0).frames())
    assert frames[0].t_s == pytest.approx(2.0)  # still from t = 1.0 s, for 1 s
    assert len(frames) == 10


def test_camera_settings_are_checked() -> None:
    with pytest.raises(ValidationError, match="min_visibility"):
        CameraSettings(min_visibility=1.5)
    with pytest.raises(MediaError, match="rate"):
        PoseSettings(rate_hz=0.0)
