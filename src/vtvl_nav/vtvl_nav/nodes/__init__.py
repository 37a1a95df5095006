"""Thin ROS nodes over the navigation cores."""
