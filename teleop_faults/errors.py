"""The fault-injection peer's exceptions.

Error tree::

    FaultsError        root
    ├── ScenarioError  a scenario file or argument that is not valid
    ├── PeerError      the peer could not run its scenario
    └── CheckError     a report or summary that `--check` cannot read
"""

from __future__ import annotations


class FaultsError(Exception):
    """Root of the exceptions of `teleop_faults`."""


class ScenarioError(FaultsError):
    """A scenario file or argument that is not valid; the message names the file and the field."""


class PeerError(FaultsError):
    """The peer could not run its scenario (cannot listen, no client connected in time)."""


class CheckError(FaultsError):
    """A report or summary that `--check` cannot read; the message names the file."""
