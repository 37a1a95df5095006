"""Shared ROS-free math and schemas, plus the one place that converts to and from ROS messages."""
