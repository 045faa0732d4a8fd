"""ROS 2's wire without ROS: message types, rmw_zenoh's conventions, a zenoh session in the graph.

The layer under the bridge (``ros2_bridge``) and the server's ROS 2 source
(``teleop_server.sources.ros2.source``); it imports nothing of the project's other packages.

- `types`: the message definitions (``msg/``, ROS 2 Lyrical), REP 2016 type hashes, CDR;
- `rmw_zenoh`: rmw_zenoh_cpp 0.10.5's key expressions, liveliness tokens, QoS strings, the GID
  and the sample attachment (sans-IO);
- `session`: a zenoh session that takes part in the ROS 2 graph as one node;
- `markers`: how the operator's skeleton travels as a visualization_msgs/MarkerArray.
"""
