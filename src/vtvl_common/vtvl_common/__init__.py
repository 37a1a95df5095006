"""ROS-free shared math (quaternions, parameter schemas, lockstep helpers) and the one place that converts to and from ROS messages."""
