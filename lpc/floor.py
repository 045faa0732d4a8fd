"""A walking robot put on the floor: its base placed so that its foot stands flat on the floor.

The robot stand-in does it every period (`nao_client.sim`), and the tools that replay a run or
follow a live one do it again from the recorded floor pose (`robot_body.links`): one function, so
that both put the robot at the same place.

The floor point ``(x, y)`` is under the middle of the feet and ``yaw`` is the robot's heading.
The foot's frame is put at the floor point moved sideways by the foot's side offset from the
base (in the base frame), at height 0, turned by ``yaw`` about the vertical and level; the base
follows from the joints' forward kinematics (the torso leans as the legs fold).
"""

from __future__ import annotations

import math

from lpc.bullet import pybullet

__all__ = ["stand_on_floor"]


def stand_on_floor(
    client: int, body: int, foot_link: int, x_m: float, y_m: float, yaw_rad: float
) -> None:
    """Put the base of `body` so that link `foot_link` stands flat on the floor at the floor
    point (`x_m`, `y_m`) with heading `yaw_rad` (the module docstring), at its current joints."""
    base_pos, base_orn = pybullet.getBasePositionAndOrientation(body, physicsClientId=client)
    foot = pybullet.getLinkState(
        body, foot_link, computeForwardKinematics=1, physicsClientId=client
    )
    inv_pos, inv_orn = pybullet.invertTransform(base_pos, base_orn)
    rel_pos, rel_orn = pybullet.multiplyTransforms(inv_pos, inv_orn, foot[4], foot[5])
    heading = pybullet.getQuaternionFromEuler((0.0, 0.0, yaw_rad))
    offset = rel_pos[1]  # the foot's side offset from the middle of the feet
    foot_pos = (x_m - math.sin(yaw_rad) * offset, y_m + math.cos(yaw_rad) * offset, 0.0)
    back_pos, back_orn = pybullet.invertTransform(rel_pos, rel_orn)
    new_pos, new_orn = pybullet.multiplyTransforms(foot_pos, heading, back_pos, back_orn)
    pybullet.resetBasePositionAndOrientation(body, new_pos, new_orn, physicsClientId=client)
