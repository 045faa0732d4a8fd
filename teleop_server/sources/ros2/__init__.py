"""ROS 2 as a live source (``--source ros2:TOPIC``):

- `source`: `Ros2Source`, the topic read over zenoh or through rclpy;
- `trajectory`: a ``trajectory_msgs/JointTrajectory`` as joint targets in time (sans-IO).
"""
