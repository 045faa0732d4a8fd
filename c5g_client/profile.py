"""The Comau kit's view of the robot's description (`comau_description.profile`).

The profile, its URDF and the kinematics live in `comau_description`, which the ROS-PC reads too.
The kit loads them through `load_profile`, which raises the kit's own `ProfileError` (an
`lpc.errors.ProfileError`, so that the client's one handler reports it) from the description's.
"""

from __future__ import annotations

from pathlib import Path

from c5g_client.errors import ProfileError
from comau_description import errors as description_errors
from comau_description import profile as description
from comau_description.profile import BUNDLED_PROFILE, JOINT_COUNT, OpwGeometry, RobotProfile

__all__ = ["BUNDLED_PROFILE", "JOINT_COUNT", "OpwGeometry", "RobotProfile", "load_profile"]


def load_profile(path: str | Path | None = None) -> RobotProfile:
    """`comau_description.profile.load_profile`, its error raised as the kit's `ProfileError`."""
    try:
        return description.load_profile(path)
    except description_errors.ProfileError as exc:
        raise ProfileError(str(exc)) from exc
