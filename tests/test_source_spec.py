"""`parse_source`: each kind of `--source` text, each error as one line, and the round trip to
text; the configuration holds the parsed spec."""

from __future__ import annotations

from pathlib import Path

import pytest

from media.spec import MediaSpec
from teleop_server.config import ServerConfig
from teleop_server.errors import MediaError, Ros2Error, SourceError
from teleop_server.sources.spec import SourceSpec, command_kind, parse_source


def test_synthetic() -> None:
    assert parse_source("synthetic") == SourceSpec(kind="synthetic")


@pytest.mark.parametrize(("text", "device"), [("camera", 0), ("camera:0", 0), ("camera:3", 3)])
def test_camera_and_its_device(text: str, device: int) -> None:
    spec = parse_source(text)
    assert spec == SourceSpec(kind="camera", device=device)
    assert spec.is_media and spec.media == MediaSpec(kind="camera", device=device)


@pytest.mark.parametrize("text", ["take.jsonl", "TAKE.JSONL", "dir/take.jsonl"])
def test_jsonl_recording(text: str) -> None:
    assert parse_source(text) == SourceSpec(kind="jsonl", path=Path(text))


@pytest.mark.parametrize("text", ["take.bvh", "TAKE.BVH"])
def test_bvh_recording(text: str) -> None:
    spec = parse_source(text)
    assert spec == SourceSpec(kind="bvh", path=Path(text))
    assert not spec.is_media and spec.media is None


@pytest.mark.parametrize("suffix", [".mp4", ".avi", ".mkv", ".mov", ".webm", ".MP4"])
def test_video_by_its_suffix_whether_it_exists_or_not(suffix: str) -> None:
    spec = parse_source(f"absent{suffix}")
    assert spec == SourceSpec(kind="video", path=Path(f"absent{suffix}"))
    assert spec.media == MediaSpec(kind="video", path=Path(f"absent{suffix}"))


def test_an_existing_folder_is_images(tmp_path: Path) -> None:
    spec = parse_source(str(tmp_path))
    assert spec == SourceSpec(kind="images", path=tmp_path)
    assert spec.is_media


@pytest.mark.parametrize(
    ("topic", "kind"),
    [
        ("/position_controller/commands", "commands"),
        ("/joint_trajectory_controller/joint_trajectory", "trajectory"),
        ("/operator/skeleton", "skeleton"),
    ],
)
def test_ros2_topic_and_what_it_carries(topic: str, kind: str) -> None:
    spec = parse_source(f"ros2:{topic}")
    assert spec == SourceSpec(kind="ros2", topic=topic)
    assert spec.command_kind == kind == command_kind(topic)
    assert spec.media is None


def test_only_a_ros2_spec_carries_commands() -> None:
    assert parse_source("synthetic").command_kind is None


@pytest.mark.parametrize("text", ["camera:x", "camera:", "camera:-1", "camera:one"])
def test_bad_camera_device_is_a_media_error(text: str) -> None:
    with pytest.raises(MediaError) as caught:
        parse_source(text)
    assert str(caught.value) == f"{text}: the camera must be camera or camera:N, N a device number"


@pytest.mark.parametrize("text", ["ros2:", "ros2:relative", "ros2:/a/", "ros2://a", "ros2:/a b"])
def test_bad_ros2_topic_is_a_ros2_error(text: str) -> None:
    with pytest.raises(Ros2Error) as caught:
        parse_source(text)
    assert str(caught.value) == (
        f"{text!r}: expected ros2:/absolute/topic, e.g. ros2:/position_controller/commands"
    )


@pytest.mark.parametrize("text", ["synthetc", "kinect", "recording.csv"])
def test_unknown_text_is_one_line(text: str) -> None:
    with pytest.raises(SourceError, match=rf"^unknown source '{text}': expected 'synthetic'") as e:
        parse_source(text)
    assert "\n" not in str(e.value) and not isinstance(e.value, MediaError | Ros2Error)


def test_existing_file_of_unknown_type(tmp_path: Path) -> None:
    path = tmp_path / "take.csv"
    path.write_text("t,x\n")
    with pytest.raises(SourceError, match=r"take\.csv: unknown source file type \(expected"):
        parse_source(str(path))


@pytest.mark.parametrize(
    "text",
    [
        "synthetic",
        "camera:0",
        "camera:2",
        "take.jsonl",
        "dir/take.BVH",
        "clip.webm",
        "ros2:/position_controller/commands",
        "ros2:/operator/skeleton",
    ],
)
def test_round_trip_to_text(text: str) -> None:
    spec = parse_source(text)
    assert str(spec) == text
    assert parse_source(str(spec)) == spec


def test_round_trip_of_a_folder(tmp_path: Path) -> None:
    spec = parse_source(str(tmp_path))
    assert parse_source(str(spec)) == spec


def test_camera_is_camera_0_as_text() -> None:
    assert str(parse_source("camera")) == "camera:0"


@pytest.mark.parametrize(
    "fields",
    [
        {"kind": "jsonl"},
        {"kind": "synthetic", "path": Path("x.jsonl")},
        {"kind": "synthetic", "device": 1},
        {"kind": "camera", "device": -1},
        {"kind": "ros2"},
        {"kind": "camera", "topic": "/a"},
    ],
)
def test_a_spec_with_fields_its_kind_has_not_is_refused(fields: dict[str, object]) -> None:
    with pytest.raises(SourceError):
        SourceSpec(**fields)  # type: ignore[arg-type]


def test_the_configuration_holds_the_parsed_spec() -> None:
    config = ServerConfig(source="ros2:/position_controller/commands")
    assert config.source == "ros2:/position_controller/commands"  # the text, as in the file
    assert config.source_spec == SourceSpec(kind="ros2", topic="/position_controller/commands")
    assert config.source_spec is config.source_spec  # parsed once


def test_a_copy_with_another_source_has_its_spec() -> None:
    config = ServerConfig().model_copy(update={"source": "take.jsonl"})
    assert config.source_spec == SourceSpec(kind="jsonl", path=Path("take.jsonl"))


def test_a_configuration_of_a_bad_spec_fails_where_the_source_opens() -> None:
    """The spec's error comes when the source is opened, as the source's own errors do: the
    configuration itself (and --print-config) still stands."""
    config = ServerConfig(source="kinect")
    with pytest.raises(SourceError, match="unknown source 'kinect'"):
        _ = config.source_spec
