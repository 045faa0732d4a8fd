"""Exceptions of the NAO client (its loop, link and reports are the LPC's, `c5g_client`).

Error tree::

    NaoClientError            root (a `lpc.errors.C5GClientError`: one CLI handler)
    ├── NaoProfileError       the NAO profile or URDF cannot be loaded or is inconsistent
    │                         (also a `lpc.errors.ProfileError`)
    └── NaoConfigError        a `nao-client` configuration (flags) that cannot work
                              (also a `lpc.errors.ConfigError`)
"""

from lpc.errors import C5GClientError, ConfigError, ProfileError


class NaoClientError(C5GClientError):
    """Root of every error of nao_client."""


class NaoProfileError(NaoClientError, ProfileError):
    """The NAO profile or its URDF cannot be loaded or is inconsistent."""


class NaoConfigError(NaoClientError, ConfigError):
    """A `nao-client` configuration that cannot work."""
