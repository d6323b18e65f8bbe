"""Turn core ParamSpecs into declared ROS parameters with descriptors and validation."""
from __future__ import annotations

from typing import Callable, Iterable

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter

from suspension_common.params import ParamSpec, ParameterError, unknown_names_message


def descriptor(spec: ParamSpec, read_only: bool = False) -> ParameterDescriptor:
    """A descriptor carrying the spec's description, unit, range and choices."""
    text = spec.description + (f" [{spec.unit}]" if spec.unit else "")
    if spec.choices is not None:
        text += f" (one of: {', '.join(spec.choices)})"
    d = ParameterDescriptor(description=text, read_only=read_only)
    if isinstance(spec.default, bool) or spec.choices is not None:
        return d
    if isinstance(spec.default, int) and (spec.min is not None or spec.max is not None):
        lo = int(spec.min) if spec.min is not None else -(2 ** 63)
        hi = int(spec.max) if spec.max is not None else 2 ** 63 - 1
        d.integer_range = [IntegerRange(from_value=lo, to_value=hi, step=0)]
    elif isinstance(spec.default, float) and spec.min is not None and spec.max is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(spec.min), to_value=float(spec.max), step=0.0)]
    return d


def declare_specs(node: Node, specs: Iterable[ParamSpec], read_only: bool = False) -> dict:
    """Declare every spec on ``node`` and return the validated values.

    Float specs are declared as doubles. A start-up value given as an integer (``1`` in a
    params file, ``-p name:=1``) is converted to a double before the declaration, so a
    params file need not care about the decimal point. This holds at start-up only: a
    value set while running (``ros2 param set``) must have the declared type, and rclpy
    refuses an integer for a double before any callback sees it ("Wrong parameter type,
    expected '3' got '2'", 3 = double, 2 = integer): write ``2.0``, not ``2``.
    """
    values = {}
    # rclpy keeps a node's start-up values (params files, -p) here; it has no public setter.
    overrides = node._parameter_overrides
    for spec in specs:
        given = overrides.get(spec.name)
        if isinstance(spec.default, float) and given is not None and given.type_ == Parameter.Type.INTEGER:
            overrides[spec.name] = Parameter(spec.name, value=float(given.value))
        node.declare_parameter(spec.name, spec.default, descriptor(spec, read_only))
        value = node.get_parameter(spec.name).value
        values[spec.name] = spec.validate(value)
    return values


def unknown_overrides_warning(node: Node) -> str | None:
    """A warning naming start-up parameters (params file, ``-p``) the node never declared.

    It names the closest declared names (a typo such as ``-p mdoe:=free`` is otherwise
    ignored without a word); None when every given name is known.
    """
    unknown = sorted(name for name in node._parameter_overrides if not node.has_parameter(name))
    if not unknown:
        return None
    return f"{unknown_names_message(unknown, node._parameters)} (ignored)"


def validating_callback(specs: Iterable[ParamSpec], on_change: Callable[[dict], None] | None = None):
    """An ``add_on_set_parameters_callback`` that refuses invalid values with the reason.

    The old value stays whenever any parameter of the set is refused. ``on_change``
    receives ``{name: validated value}`` of an accepted set. A value of another type than
    the declared one never gets here: rclpy refuses it first (see :func:`declare_specs`).
    """
    by_name = {s.name: s for s in specs}

    def callback(parameters) -> SetParametersResult:
        accepted = {}
        for p in parameters:
            spec = by_name.get(p.name)
            if spec is None:
                continue
            try:
                accepted[p.name] = spec.validate(p.value)
            except ParameterError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        if on_change is not None and accepted:
            try:
                on_change(accepted)
            except ParameterError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    return callback
