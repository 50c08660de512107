"""Parameter declaration for every node: one helper, with descriptions, ranges and read-only."""
from __future__ import annotations

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor


def declare(node, name: str, default, description: str, *, low=None, high=None, step=None,
            read_only: bool = False):
    """Declare a parameter with a description (and a range for numbers); return its value."""
    desc = ParameterDescriptor(description=description, read_only=read_only)
    if low is not None or high is not None:
        if isinstance(default, bool):
            raise TypeError("no range for a bool parameter")
        if isinstance(default, int):
            desc.integer_range = [IntegerRange(from_value=int(low), to_value=int(high), step=int(step or 1))]
        else:
            desc.floating_point_range = [FloatingPointRange(from_value=float(low), to_value=float(high),
                                                            step=float(step or 0.0))]
    return node.declare_parameter(name, default, desc).value
