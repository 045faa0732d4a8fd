"""A recording's text, read whole: the file the JSON Lines and the BVH readers parse, with a
`SourceError` naming the file when there is none or it cannot be read as UTF-8 text."""

from __future__ import annotations

from pathlib import Path

from teleop_server.errors import SourceError

__all__ = ["read_recording_text"]


def read_recording_text(path: Path) -> str:
    """The text of the file at `path`; `SourceError("FILE: ...")` when it cannot be read."""
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError as exc:
        raise SourceError(f"{path}: no such file") from exc
    except (OSError, UnicodeDecodeError) as exc:
        raise SourceError(f"{path}: cannot read: {exc}") from exc
