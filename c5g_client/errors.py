"""Exceptions of the Comau kit (the runtime's are `lpc.errors`).

Error tree::

    C5GClientError            root (an `lpc.errors.LpcError`: one CLI handler)
    ├── ProfileError          a robot profile or URDF that cannot be loaded or is inconsistent
    │                         (also an `lpc.errors.ProfileError` and the description's
    │                         `comau_description.errors.ProfileError`)
    ├── ConfigError           a `c5g-client` configuration that cannot work
    │                         (also an `lpc.errors.ConfigError`)
    ├── ModalityError         a modality change the C5G does not allow (only from LISTEN)
    └── LimitsError           commands that cannot be checked against the limits (their shape)
"""

from comau_description import errors as description_errors
from lpc import errors as lpc_errors


class C5GClientError(lpc_errors.LpcError):
    """Root of every error of c5g_client."""


class ProfileError(C5GClientError, lpc_errors.ProfileError, description_errors.ProfileError):
    """A robot profile or URDF that cannot be loaded or is inconsistent."""


class ConfigError(C5GClientError, lpc_errors.ConfigError):
    """A Comau configuration that cannot work."""


class ModalityError(C5GClientError):
    """A modality change that the controller does not allow."""


class LimitsError(C5GClientError, ValueError):
    """A sequence of commands that cannot be checked against the joint limits (its shape)."""
