"""`c5g-collision`: the collision-avoidance monitor of thesis 5.2.2 (eq. 5.1).

It connects to a `c5g-client`'s state stream (``--state-port``), keeps a pybullet world of the
robot (the client's profile and URDF) and of the scene's obstacles, computes each cycle the
minimum distance between the robot's links and every obstacle, and sends back the speed override
of eq. 5.1 with a braking look-ahead.

- ``scene``: the scene file (JSON, pydantic): boxes, spheres, capsules in the robot base frame;
- ``distance``: the pybullet world and the minimum distance (``getClosestPoints`` with ``d_max``);
- ``lookahead``: where the robot would stop if braked now (the configurations the law checks);
- ``law``: eq. 5.1, decreasing only while the distance shrinks, rising back when moving away;
- ``monitor``: the cycle against a live client; ``cli``: the command.

Error tree::

    CollisionError        root
    ├── SceneError        a scene file that cannot be read or is invalid (says which field)
    └── MonitorError      the client cannot be reached, or its stream is not a state stream
"""
