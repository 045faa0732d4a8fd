"""The source a ``--source`` text names, parsed once: a `SourceSpec`.

The grammar, tried in this order:

- ``synthetic``: the synthetic operator;
- ``ros2:TOPIC``: a ROS 2 topic, ``TOPIC`` absolute (``ros2:/position_controller/commands``);
  what it carries is told by its last name (`command_kind`);
- ``camera`` or ``camera:N``, a video file (``.mp4``, ``.avi``, ``.mkv``, ``.mov``, ``.webm``) or
  a folder of images: a medium (`media.spec.parse_media`);
- ``FILE.jsonl``, ``FILE.bvh`` (any case): a recording.

`parse_source` raises `MediaError` for a camera with a bad device number, `Ros2Error` for a topic
that is no absolute topic name and `SourceError` for anything else it does not know, each with a
one-line message naming the text. Everything downstream (the configuration's checks, opening the
source, the server) reads the spec's fields; none parses the text again. ``str(spec)`` is the text
it parses from (`parse_source(str(spec)) == spec`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from media.spec import VIDEO_SUFFIXES, MediaSpec, parse_media
from teleop_server.errors import Ros2Error, SourceError, media_errors

__all__ = [
    "ROS2_PREFIX",
    "SYNTHETIC",
    "CommandKind",
    "SourceKind",
    "SourceSpec",
    "command_kind",
    "parse_source",
]

SYNTHETIC = "synthetic"
ROS2_PREFIX = "ros2:"

SourceKind = Literal["synthetic", "ros2", "camera", "video", "images", "jsonl", "bvh"]
CommandKind = Literal["commands", "trajectory", "skeleton"]
_MEDIA_KINDS = ("camera", "video", "images")
_PATH_KINDS = ("video", "images", "jsonl", "bvh")
RecordingKind = Literal["jsonl", "bvh"]
RECORDING_SUFFIXES: dict[str, RecordingKind] = {".jsonl": "jsonl", ".bvh": "bvh"}


def command_kind(topic: str) -> CommandKind:
    """What a topic carries, by its last name: a skeleton, a joint trajectory or commands."""
    last = topic.rsplit("/", 1)[-1]
    if last == "skeleton":
        return "skeleton"
    return "trajectory" if last == "joint_trajectory" else "commands"


@dataclass(frozen=True, slots=True, kw_only=True)
class SourceSpec:
    """One source as ``--source`` names it: its kind and what locates it (a file or folder
    `path`, a camera `device`, a ROS 2 `topic`); the fields another kind has not are unset."""

    kind: SourceKind
    path: Path | None = None
    device: int = 0
    topic: str = ""

    def __post_init__(self) -> None:
        if (self.path is not None) != (self.kind in _PATH_KINDS):
            raise SourceError(f"a {self.kind} source: a path is for {', '.join(_PATH_KINDS)}")
        if self.device < 0 or (self.device != 0 and self.kind != "camera"):
            raise SourceError(f"a {self.kind} source: device {self.device} is for a camera, >= 0")
        if bool(self.topic) != (self.kind == "ros2"):
            raise SourceError(f"a {self.kind} source: a topic is for ros2, and ros2 needs one")

    def __str__(self) -> str:
        if self.kind == "ros2":
            return f"{ROS2_PREFIX}{self.topic}"
        if self.kind == "camera":
            return f"camera:{self.device}"
        return SYNTHETIC if self.path is None else str(self.path)

    @property
    def media(self) -> MediaSpec | None:
        """The medium of a camera, video or image folder source; None for the others."""
        if self.kind == "camera":
            return MediaSpec(kind="camera", device=self.device)
        if self.kind == "video" or self.kind == "images":
            return MediaSpec(kind=self.kind, path=self.path)
        return None

    @property
    def is_media(self) -> bool:
        return self.kind in _MEDIA_KINDS

    @property
    def command_kind(self) -> CommandKind | None:
        """What a ROS 2 topic carries (`command_kind`); None for a source of another kind."""
        return command_kind(self.topic) if self.kind == "ros2" else None


def parse_source(text: str) -> SourceSpec:
    """The source `text` names (the module docstring's grammar); a one-line `SourceError`
    (`MediaError`, `Ros2Error`) when it names none."""
    if text == SYNTHETIC:
        return SourceSpec(kind="synthetic")
    if text.startswith(ROS2_PREFIX):
        return SourceSpec(kind="ros2", topic=_topic(text))
    with media_errors():
        media = parse_media(text)
    if media is not None:
        if media.kind == "camera":
            return SourceSpec(kind="camera", device=media.device)
        return SourceSpec(kind=media.kind, path=media.path)
    path = Path(text)
    kind = RECORDING_SUFFIXES.get(path.suffix.lower())
    if kind is not None:
        return SourceSpec(kind=kind, path=path)
    expected = (
        f"expected 'synthetic', FILE.jsonl, FILE.bvh, camera, camera:N, a video "
        f"({' '.join(VIDEO_SUFFIXES)}) or a folder of images"
    )
    if not path.exists():
        raise SourceError(f"unknown source {text!r}: {expected}")
    raise SourceError(f"{text}: unknown source file type ({expected})")


def _topic(text: str) -> str:
    topic = text[len(ROS2_PREFIX) :]
    if not topic.startswith("/") or topic.endswith("/") or "//" in topic or " " in topic:
        raise Ros2Error(
            f"{text!r}: expected ros2:/absolute/topic, e.g. ros2:/position_controller/commands"
        )
    return topic
