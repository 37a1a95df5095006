"""ROS-facing helpers of vtvl_common: the one place that converts to and from ROS messages, and QoS."""
