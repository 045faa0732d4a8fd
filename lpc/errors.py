"""Exceptions of the LPC runtime. None of them is ever raised inside a tick of the control loop:
the loop turns every runtime condition (unreachable pose, bad packet, lost link) into a counted
result.

Error tree::

    LpcError                  root (a robot kit's own root derives from it: one CLI handler)
    ├── ProfileError          a robot profile or URDF that cannot be loaded or is inconsistent
    ├── ConfigError           a client configuration (flags) that cannot work
    ├── ReportError           a run's record that cannot make a report (a fault without a kind)
    └── RealtimeError         a real-time set-up step failed in a way that cannot be run past

A client's `main` (`lpc.session.client_main`) maps them to its exit status: `ProfileError` and
`ConfigError` are usage errors (2), every other `LpcError` a failed run (5).
"""


class LpcError(Exception):
    """Root of every error of the LPC runtime and of the robot kits plugged into it."""


class ProfileError(LpcError):
    """A robot profile or URDF that cannot be loaded or is inconsistent."""


class ConfigError(LpcError):
    """A client configuration that cannot work."""


class ReportError(LpcError, ValueError):
    """A value of a run's record that cannot go into the report (a fault without a kind, a
    post-mortem of an unknown kind, counters that miss a key)."""


class RealtimeError(LpcError):
    """A real-time set-up step failed in a way the run cannot go past."""
