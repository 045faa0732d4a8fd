"""A robot's whole body at a tick and the world pose of each of its links, from its kit's
description (`lpc.kit.RobotDescription`): what the visualisers and the bridge both show.

- `robot_body.body`: `BodyPose`, one tick's body (the six driven joints, the undriven ones moved
  towards the posture commanded, a floating base's floor pose); `PostureMotion`, `PostureTrack`
  and `LiveBody`, that body from a recorded posture column or from a state stream;
- `robot_body.links`: `RobotLinks`, the robot's URDF in a DIRECT pybullet client (no display,
  no stepping) put in a body, and `LinkPose`, the world pose of one of its links (forward
  kinematics by pybullet);
- `robot_body.errors`: the package's errors.

Error tree::

    RobotBodyError            root of this package's errors
    └── RobotModelError       the URDF cannot be loaded, or lacks a joint or link it is asked for

It imports `lpc` (the description, pybullet imported once, a floating base stood on the floor)
and `protocol` (the state message), nothing of a robot kit or a tool.
"""
