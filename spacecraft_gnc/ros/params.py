"""Parameter declaration for every node: one table of :class:`ParamSpec` per node, one helper.

A spec gives the name, default (its type is the parameter's type), description, an optional numeric range
or list of choices, and whether it is read-only (start-up only). :func:`declare_params` declares them all
with descriptors (what ``ros2 param describe`` shows) and returns the values by name, checked; a bad value
raises :class:`ParamError` naming the parameter.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor


class ParamError(ValueError):
    """A parameter has a bad type or value; the message starts with ``parameter <name>:``."""


@dataclass(frozen=True)
class ParamSpec:
    name: str
    default: object
    description: str
    low: float | None = None          # numeric range [low, high], inclusive
    high: float | None = None
    choices: tuple[str, ...] = ()     # allowed string values
    read_only: bool = True            # start-up only (the default) or changeable live

    def descriptor(self) -> ParameterDescriptor:
        desc = ParameterDescriptor(description=self.description, read_only=self.read_only)
        if self.choices:
            desc.additional_constraints = "one of: " + ", ".join(self.choices)
        if self.low is not None or self.high is not None:
            if isinstance(self.default, bool) or not isinstance(self.default, (int, float)):
                raise TypeError(f"parameter {self.name}: a range needs a numeric default")
            if isinstance(self.default, int):
                desc.integer_range = [IntegerRange(from_value=int(self.low), to_value=int(self.high), step=1)]
            else:
                desc.floating_point_range = [FloatingPointRange(from_value=float(self.low),
                                                                to_value=float(self.high), step=0.0)]
        return desc

    def check(self, value):
        """The value, or ParamError naming the parameter (choices; ranges are enforced by rclpy too)."""
        if self.choices and value not in self.choices:
            raise ParamError(f"parameter {self.name}: must be one of {', '.join(self.choices)}, got {value!r}")
        if self.low is not None and isinstance(value, (int, float)) and not isinstance(value, bool):
            if not self.low <= value <= self.high:
                raise ParamError(f"parameter {self.name}: {value} is outside [{self.low}, {self.high}]")
        return value

    def usage_row(self) -> tuple[str, str, str, str, str]:
        """(name, default, range or choices, read-only or live, description): one row of ``--help``."""
        if self.choices:
            allowed = "|".join(self.choices)
        elif self.low is not None or self.high is not None:
            kind = int if isinstance(self.default, int) else float
            allowed = f"[{_plain(kind(self.low))}, {_plain(kind(self.high))}]"
        else:
            allowed = "-"
        return (self.name, _plain(self.default), allowed, "read-only" if self.read_only else "live",
                self.description)


def _plain(value) -> str:
    """A parameter value as it is written after ``-p name:=`` (YAML)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return repr(value) if value == "" or " " in value else value
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_plain(v) for v in value) + "]"
    return repr(float(value)) if isinstance(value, float) else str(value)


#: rclpy's own parameter every node has (the suite's nodes set it in their parameter files).
USE_SIM_TIME = ParamSpec("use_sim_time", False, "rclpy: the node's clock follows /clock (the plant's simulated "
                         "time) instead of the system clock")


def usage_text(prog: str, description: str, specs: Iterable[ParamSpec]) -> str:
    """What ``<node executable> --help`` prints: the command line, the node's description and one line per
    parameter (name, default, range or choices, read-only or live, description)."""
    import textwrap
    rows = [(n, d if len(d) <= 40 else d[:37] + "...", *rest)
            for n, d, *rest in (s.usage_row() for s in (*specs, USE_SIM_TIME))]
    widths = [max(len(r[i]) for r in rows + [("name", "default", "range", "mode", "")]) for i in range(3)]
    lines = [f"usage: {prog} [-h] [--ros-args [--params-file FILE] [-p NAME:=VALUE ...] [-r FROM:=TO ...]]",
             "", *textwrap.wrap(" ".join(description.replace("``", "").split()), 100), "",
             "parameters (-p NAME:=VALUE or a --params-file; live ones also while running, ros2 param set):",
             f"  {'name':<{widths[0]}}  {'default':<{widths[1]}}  {'range':<{widths[2]}}  {'mode':<9}  description"]
    for name, default, allowed, mode, text in rows:
        lines.append(f"  {name:<{widths[0]}}  {default:<{widths[1]}}  {allowed:<{widths[2]}}  {mode:<9}  {text}")
    return "\n".join(lines) + "\n"


def declare_params(node, specs: Iterable[ParamSpec]) -> dict:
    """Declare every spec on ``node``; return ``{name: value}``, each checked, or raise ParamError."""
    from rclpy.exceptions import (InvalidParameterTypeException, InvalidParameterValueException,
                                  ParameterException)
    values = {}
    for spec in specs:
        try:
            value = node.declare_parameter(spec.name, spec.default, spec.descriptor()).value
        except InvalidParameterTypeException as exc:
            raise ParamError(f"parameter {spec.name}: wrong type ({exc})") from None
        except InvalidParameterValueException as exc:
            raise ParamError(f"parameter {spec.name}: value out of range ({exc})") from None
        except (ParameterException, TypeError, ValueError) as exc:
            raise ParamError(f"parameter {spec.name}: {exc}") from None
        values[spec.name] = spec.check(value)
    return values


def declare(node, name: str, default, description: str, *, low=None, high=None, choices=(),
            read_only: bool = True):
    """Declare one parameter (see :class:`ParamSpec`) and return its value."""
    spec = ParamSpec(name, default, description, low=low, high=high, choices=tuple(choices), read_only=read_only)
    return declare_params(node, [spec])[name]


def reject_unknown_overrides(node, known: Iterable[str] = ()) -> None:
    """Raise ParamError naming a key of a parameter file (or ``-p``) that the node does not declare: a
    misspelled key would otherwise be ignored silently. Call after every parameter is declared."""
    import difflib
    declared = set(node._parameters) | set(known)        # noqa: SLF001  (rclpy keeps no public list)
    unknown = sorted(set(node._parameter_overrides) - declared)    # noqa: SLF001
    if unknown:
        key = unknown[0]
        close = difflib.get_close_matches(key, sorted(declared), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ParamError(f"parameter {key}: {node.get_name()} has no such parameter{hint}; it declares "
                         f"{', '.join(sorted(n for n in declared if '.' not in n))}")


def live_parameters_callback(specs: Iterable[ParamSpec], validate, apply):
    """An on-set-parameters callback for the live (``read_only=False``) specs: every value is checked
    (``spec.check`` and ``validate(name, value)``, which raises ParamError) before any is applied with
    ``apply(name, value)``; a refusal returns the reason (what ``ros2 param set`` prints). rclpy itself
    refuses read-only parameters, type changes and values outside a declared range."""
    from rcl_interfaces.msg import SetParametersResult
    by_name = {s.name: s for s in specs}

    def on_set(parameters):
        checked = []
        for p in parameters:
            spec = by_name.get(p.name)
            if spec is None:
                continue                      # use_sim_time and other rclpy parameters
            try:
                value = spec.check(p.value)
                validate(p.name, value)
            except ParamError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
            checked.append((p.name, value))
        for name, value in checked:
            apply(name, value)
        return SetParametersResult(successful=True)
    return on_set


def wheel_names(value) -> list[str]:
    """Parameter ``wheel_names``: 4 distinct non-empty names (ParamError naming it)."""
    names_ = [str(v) for v in value]
    if len(names_) != 4 or not all(n.strip() for n in names_) or len(set(names_)) != 4:
        raise ParamError(f"parameter wheel_names: 4 distinct non-empty names, got {names_}")
    return names_


def disturbance_vector(value):
    """Parameter ``disturbance_torque``: 3 finite values [N m] as an array (ParamError naming it)."""
    import numpy as np
    d = np.asarray(value, dtype=float)
    if d.shape != (3,) or not np.all(np.isfinite(d)):
        raise ParamError(f"parameter disturbance_torque: 3 finite values [N m], got {list(value)}")
    return d
