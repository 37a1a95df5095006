"""Import a generated ROS 2 message class from its type name (node-side helper; needs the ROS Python packages)."""

from __future__ import annotations

import importlib

from vtvl_bringup.record.bag import normalize_msgtype


def msg_class(msgtype: str):
    """``"sensor_msgs/msg/Imu"`` (or ``"sensor_msgs/Imu"``) -> the class ``sensor_msgs.msg.Imu``."""
    pkg, sub, name = normalize_msgtype(msgtype).split("/")
    return getattr(importlib.import_module(f"{pkg}.{sub}"), name)
