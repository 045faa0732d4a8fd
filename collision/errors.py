"""Exceptions of the collision monitor; the tree is drawn in the package docstring."""


class CollisionError(Exception):
    """Root of every error of the collision monitor."""


class SceneError(CollisionError):
    """A scene file that cannot be read or is invalid."""


class MonitorError(CollisionError):
    """The client's state stream cannot be reached or read."""
