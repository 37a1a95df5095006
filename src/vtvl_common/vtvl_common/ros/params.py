"""Declare a node's ROS parameters from a :mod:`vtvl_common.params` schema, with descriptors that carry
unit, range and meaning, and read them back into the validated config dataclass."""

from __future__ import annotations

from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node

from vtvl_common.params import describe, from_flat


def declare_schema(node: Node, cls: type, prefix: str = "") -> None:
    """Declare every leaf of ``cls`` as a parameter ``prefix + dotted name``."""
    for key, default, ps in describe(cls):
        unit = f" [{ps.unit}]" if ps.unit else ""
        choices = f" (one of: {', '.join(ps.choices)})" if ps.choices else ""
        desc = ParameterDescriptor(description=f"{ps.doc}{unit}{choices}")
        if ps.lo is not None and ps.hi is not None and not isinstance(default, (bool, str, tuple)):
            if isinstance(default, int):
                desc.integer_range = [IntegerRange(from_value=int(ps.lo), to_value=int(ps.hi), step=1)]
            else:
                desc.floating_point_range = [FloatingPointRange(from_value=float(ps.lo), to_value=float(ps.hi))]
        value: Any = [float(x) for x in default] if isinstance(default, tuple) else default
        node.declare_parameter(prefix + key, value, desc)


def read_schema(node: Node, cls: type, prefix: str = "", source: str = "ROS parameters") -> Any:
    """Build the validated config from the node's parameters (raises ConfigError)."""
    flat = {}
    for key, default, _ps in describe(cls):
        v = node.get_parameter(prefix + key).value
        flat[key] = list(v) if isinstance(default, tuple) else v
    return from_flat(cls, flat, source=source)
