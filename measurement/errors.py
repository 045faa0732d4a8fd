"""The measurement tools' errors: one root, so a command can turn any of them into one line.

Error tree::

    MeasurementError      root
    ├── LogError          a log or report that cannot be read or joined (also a ValueError)
    ├── InputError        data that does not fit an analysis (also a ValueError)
    ├── StudyError        a source that cannot be read or gives no targets
    └── DemoError         the demo could not run (a process failed to start or exited)
"""

from __future__ import annotations


class MeasurementError(Exception):
    """Root of the measurement tools' errors; the message is one line for the user."""


class LogError(MeasurementError, ValueError):
    """A log or report that cannot be read or joined (malformed, missing, unordered)."""


class InputError(MeasurementError, ValueError):
    """Data handed to an analysis that does not fit it (shapes that differ, times that go back)."""


class StudyError(MeasurementError):
    """A source that cannot be read or gives no targets."""


class DemoError(MeasurementError):
    """The demo could not run: a process failed to start or exited with an error."""
