"""Forward and analytical inverse kinematics of an ortho-parallel arm with a spherical wrist.

The closed form is Brandstötter, Angerer and Hofbaur, "An analytical solution of the inverse
kinematics problem of industrial serial manipulators with an ortho-parallel basis and a spherical
wrist" (Austrian Robotics Workshop 2014), "OPW" for short. The robot's joint values ``q`` map to the
OPW angles as ``theta = sign * q + offset`` (`comau_description.kinematics.geometry.OpwGeometry`).

The pose is the one of the flange frame (z the flange normal) in the base frame: a position in
metres and a 3x3 rotation matrix. Orientations in ``i`` packets are Comau ZYZ Euler angles in
degrees, ``R = Rz(phi) @ Ry(theta) @ Rz(psi)``.

Modules: ``geometry`` (the OPW parameters), ``rotations`` (ZYZ angles, packet poses), ``fk``
(forward), ``ik`` (inverse). Nothing here imports the robot profile: the profile imports this.
"""

from comau_description.kinematics.fk import forward
from comau_description.kinematics.geometry import OpwGeometry
from comau_description.kinematics.ik import (
    LimitedArm,
    inverse_all,
    inverse_nearest,
    inverse_nearest_values,
)
from comau_description.kinematics.rotations import (
    matrix_to_zyz_deg,
    pose_from_cartesian_values,
    pose_to_cartesian_values,
    zyz_deg_to_matrix,
)

__all__ = [
    "LimitedArm",
    "OpwGeometry",
    "forward",
    "inverse_all",
    "inverse_nearest",
    "inverse_nearest_values",
    "matrix_to_zyz_deg",
    "pose_from_cartesian_values",
    "pose_to_cartesian_values",
    "zyz_deg_to_matrix",
]
