"""ROS 2 without ROS: the LPC's state as ROS 2 topics over zenoh (rmw_zenoh's wire format) and
Foxglove's WebSocket protocol (``teleop-bridge``), on the wire layer of `ros2_wire`.

Modules, one concept each:

- `topics`: the state stream's messages as ROS 2 messages;
- `foxglove_server`: the read-only Foxglove WebSocket server;
- `robots`: the robot a bridge is for (joint names, URDF);
- `config`: the flags; `bridge`: the running bridge; `cli`: ``teleop-bridge``.
"""
