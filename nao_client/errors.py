"""Exceptions of the NAO kit (its loop, link and reports are the runtime's, `lpc`).

Error tree::

    NaoClientError            root (an `lpc.errors.LpcError`: one CLI handler)
    ├── NaoProfileError       the NAO profile or URDF cannot be loaded or is inconsistent
    │                         (also an `lpc.errors.ProfileError`)
    └── NaoConfigError        a `nao-client` configuration (flags) that cannot work
                              (also an `lpc.errors.ConfigError`)
"""

from lpc.errors import ConfigError, LpcError, ProfileError


class NaoClientError(LpcError):
    """Root of every error of nao_client."""


class NaoProfileError(NaoClientError, ProfileError):
    """The NAO profile or its URDF cannot be loaded or is inconsistent."""


class NaoConfigError(NaoClientError, ConfigError):
    """A `nao-client` configuration that cannot work."""
