"""Exceptions of the NAO client (its loop, link and reports are the LPC's, `c5g_client`).

Error tree::

    NaoClientError            root (a `c5g_client.errors.C5GClientError`: one CLI handler)
    ├── NaoProfileError       the NAO profile or URDF cannot be loaded or is inconsistent
    └── NaoConfigError        a `nao-client` configuration (flags) that cannot work
"""

from c5g_client.errors import C5GClientError


class NaoClientError(C5GClientError):
    """Root of every error of nao_client."""


class NaoProfileError(NaoClientError):
    """The NAO profile or its URDF cannot be loaded or is inconsistent."""


class NaoConfigError(NaoClientError):
    """A `nao-client` configuration that cannot work."""
