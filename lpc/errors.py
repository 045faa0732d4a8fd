"""Exceptions of the LPC side. None of them is ever raised inside a tick of the control loop:
the loop turns every runtime condition (unreachable pose, bad packet, lost link) into a counted
result.

Error tree::

    C5GClientError            root
    ├── ProfileError          a robot profile or URDF that cannot be loaded or is inconsistent
    ├── ConfigError           a client configuration (flags) that cannot work
    ├── ModalityError         a modality change the C5G does not allow (only from LISTEN)
    ├── LimitsError           commands that cannot be checked against the limits (their shape)
    ├── ReportError           a run's record that cannot make a report (a fault without a kind)
    └── RealtimeError         a real-time set-up step failed in a way that cannot be run past
"""


class C5GClientError(Exception):
    """Root of every error of c5g_client."""


class ProfileError(C5GClientError):
    """A robot profile or URDF that cannot be loaded or is inconsistent."""


class ConfigError(C5GClientError):
    """A client configuration that cannot work."""


class ModalityError(C5GClientError):
    """A modality change that the controller does not allow."""


class LimitsError(C5GClientError, ValueError):
    """A sequence of commands that cannot be checked against the joint limits (its shape)."""


class ReportError(C5GClientError, ValueError):
    """A value of a run's record that cannot go into the report (a fault without a kind, a
    post-mortem of an unknown kind, counters that miss a key)."""


class RealtimeError(C5GClientError):
    """A real-time set-up step failed in a way the run cannot go past."""
