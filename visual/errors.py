"""The exception root of the visual outputs (tree in `visual`)."""

from __future__ import annotations


class VisualError(Exception):
    """Something a user can fix went wrong; the message is one line."""


class RunFilesError(VisualError):
    """A run folder's file is missing or cannot be read."""


class ViewError(VisualError):
    """The live view cannot start or its peer cannot be reached."""
