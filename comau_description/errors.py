"""Exceptions of the Comau description.

Error tree::

    DescriptionError          root: the robot's description cannot be used
    └── ProfileError          a profile or URDF that cannot be loaded or is inconsistent
                              (also a `ValueError`); the kit raises its own `ProfileError`
                              from it (`c5g_client.profile`)
"""


class DescriptionError(Exception):
    """Root of every error of comau_description."""


class ProfileError(DescriptionError, ValueError):
    """A robot profile or URDF that cannot be loaded or is inconsistent."""
