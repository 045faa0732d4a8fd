"""ROS 2 without ROS: the LPC's state as ROS 2 topics over zenoh (rmw_zenoh's wire format) and
Foxglove's WebSocket protocol, and ROS 2 commands for the server.

Modules, one concept each:

- `types`: the message definitions (``msg/``), their REP 2016 type hashes and CDR encoders;
- `rmw_zenoh`: rmw_zenoh_cpp's naming (key expressions, liveliness tokens, QoS strings), the
  publisher GID and the sample attachment;
- `session`: a zenoh session that takes part in the ROS 2 graph as one node;
- `topics`: the state stream's messages as ROS 2 messages;
- `foxglove_server`: the read-only Foxglove WebSocket server;
- `robots`: the robot a bridge is for (joint names, URDF);
- `bridge`: the running bridge; `cli`: ``teleop-bridge``.
"""
