"""The errors of a robot's body and link poses (tree in `robot_body`)."""

from __future__ import annotations


class RobotBodyError(Exception):
    """Root of the robot body's errors; the message is one line."""


class RobotModelError(RobotBodyError):
    """The physics client cannot open, the URDF cannot be loaded, or it lacks a joint or link
    the description names."""
