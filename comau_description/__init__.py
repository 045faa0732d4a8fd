"""The Comau Smart5 SiX's description, read by both ends of the chain (like a ROS
``*_description`` package): its profile (limits, speeds, geometry), its URDF and its kinematics.

The ROS-PC's retargeting reads it for the robot's forearm frame and its joint limits; the LPC's
kit (`c5g_client`) for the loop's limits, inverse kinematics and stand-in. It imports only
`protocol` (the packet's value layout), numpy and pydantic: nothing of either end.

- ``profile``: `RobotProfile`, `load_profile`, the bundled ``robots/smart5_six.json`` and its URDF;
- ``kinematics``: forward and analytical inverse kinematics (OPW form), the forearm frame;
- ``errors``: `DescriptionError` and its tree.
"""
