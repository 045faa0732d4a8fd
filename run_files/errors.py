"""The exceptions of the run files (tree in `run_files`)."""

from __future__ import annotations


class RunFileError(Exception):
    """Root of the run files' errors: a run file cannot be written or read; the message is one
    line naming the file."""


class LogWriteError(RunFileError):
    """A log cannot be written: its folder is missing or not writable, the disk is full."""


class FileFormatError(RunFileError, ValueError):
    """A run file (or one of its lines) that is not of its format, or is missing: the message
    names the file (and the line)."""
