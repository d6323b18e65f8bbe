"""Parameter validation and ROS params-file loading shared by every core module.

Every check raises :class:`ParameterError` with a message that names the parameter,
the offending value and what is allowed, so a user can fix a preset without reading code.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Iterable, Mapping

import yaml

PACKAGE = "semiactive_suspension"


def _config_dir() -> Path:
    """``config/`` of the checkout (editable/venv use) or share/<package>/config (colcon)."""
    checkout = Path(__file__).resolve().parent.parent / "config"
    if checkout.is_dir():
        return checkout
    try:
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory(PACKAGE)) / "config"
    except (ImportError, LookupError):
        return checkout


#: Root of the ``config/`` folder (presets, scenarios, controllers, FE models).
CONFIG_DIR = _config_dir()


class ParameterError(ValueError):
    """A parameter is missing, non-physical or not one of the allowed values."""


def _describe(value: Any) -> str:
    return repr(value)


def check_finite(name: str, value: Any) -> float:
    """Return ``value`` as float; reject non-numbers, NaN and inf."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {_describe(value)} is not a number; a finite real number is required") from None
    if not math.isfinite(x):
        raise ParameterError(f"{name} = {_describe(value)} is not finite; a finite real number is required")
    return x


def check_positive(name: str, value: Any, unit: str = "") -> float:
    x = check_finite(name, value)
    if x <= 0.0:
        raise ParameterError(f"{name} = {_describe(value)}{' ' + unit if unit else ''} is not allowed; it must be > 0")
    return x


def check_nonnegative(name: str, value: Any, unit: str = "") -> float:
    x = check_finite(name, value)
    if x < 0.0:
        raise ParameterError(f"{name} = {_describe(value)}{' ' + unit if unit else ''} is not allowed; it must be >= 0")
    return x


def check_range(name: str, value: Any, lo: float, hi: float, unit: str = "") -> float:
    """Closed interval check ``lo <= value <= hi``."""
    x = check_finite(name, value)
    if not lo <= x <= hi:
        raise ParameterError(
            f"{name} = {_describe(value)}{' ' + unit if unit else ''} is out of range; allowed is [{lo}, {hi}]"
        )
    return x


def check_int(name: str, value: Any, lo: int, hi: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or int(value) != value:
        raise ParameterError(f"{name} = {_describe(value)} is not an integer")
    n = int(value)
    if n < lo or (hi is not None and n > hi):
        allowed = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
        raise ParameterError(f"{name} = {n} is out of range; it must be {allowed}")
    return n


def check_choice(name: str, value: Any, allowed: Iterable[str]) -> str:
    allowed = list(allowed)
    if value not in allowed:
        raise ParameterError(f"{name} = {_describe(value)} is unknown; allowed: {', '.join(map(str, allowed))}")
    return value


def require(mapping: Mapping[str, Any], key: str, where: str) -> Any:
    """``mapping[key]`` or a ParameterError saying which file/section lacks it."""
    if key not in mapping:
        raise ParameterError(f"{where}: required parameter '{key}' is missing (present: {', '.join(sorted(mapping))})")
    return mapping[key]


def load_params_file(path: str | Path, node: str | None = None) -> dict[str, Any]:
    """Read a ROS 2 params file and return the flat ``ros__parameters`` dict.

    The file has the standard form ``<node or /**>: {ros__parameters: {...}}``. With
    ``node`` given, that node's section is merged over the ``/**`` wildcard section.
    Nested dicts are kept nested (ROS flattens them to dotted names; see
    :func:`flatten` / :func:`unflatten`).
    """
    path = Path(path)
    if not path.is_file():
        raise ParameterError(f"params file {path} does not exist")
    with path.open() as fh:
        doc = yaml.safe_load(fh) or {}
    if not isinstance(doc, dict):
        raise ParameterError(f"{path}: top level must be a mapping of node names to sections")
    merged: dict[str, Any] = {}
    sections = ["/**"] + ([node, "/" + node] if node else [])
    if node is None and len(doc) == 1:
        sections = list(doc)
    for key in sections:
        section = doc.get(key)
        if section is None:
            continue
        if not isinstance(section, dict) or "ros__parameters" not in section:
            raise ParameterError(f"{path}: section '{key}' has no 'ros__parameters' mapping")
        merged.update(section["ros__parameters"] or {})
    if not merged:
        raise ParameterError(f"{path}: no ros__parameters for {node or 'any node'} (sections: {', '.join(doc)})")
    return merged


def flatten(params: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested dict -> ROS dotted parameter names (``{'a': {'b': 1}} -> {'a.b': 1}``)."""
    out: dict[str, Any] = {}
    for key, value in params.items():
        name = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, Mapping):
            out.update(flatten(value, name))
        else:
            out[name] = value
    return out


def unflatten(params: Mapping[str, Any]) -> dict[str, Any]:
    """ROS dotted parameter names -> nested dict (inverse of :func:`flatten`)."""
    out: dict[str, Any] = {}
    for name, value in params.items():
        node = out
        *parents, leaf = name.split(".")
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    return out


def config_path(*parts: str) -> Path:
    """Path of a file under ``config/`` (works from a checkout and from an install)."""
    return CONFIG_DIR.joinpath(*parts)


def config_names(folder: str) -> list[str]:
    """Names (file stems) of the YAML files shipped in ``config/<folder>/``."""
    return sorted(p.stem for p in config_path(folder).glob("*.yaml"))


def resolve_config_file(folder: str, name_or_path: str | Path, what: str) -> Path:
    """``config/<folder>/<name>.yaml`` for a bare name, or the given ``.yaml`` path.

    ``what`` names the thing in errors ("plant preset", "scenario", ...), which list the
    shipped names when a name is unknown.
    """
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml"):
        if not path.is_file():
            raise ParameterError(f"{what} file {path} does not exist")
        return path
    check_choice(what, str(name_or_path), config_names(folder))
    return config_path(folder, f"{name_or_path}.yaml")


class ParamSpec:
    """A user-facing parameter: name, default, description and allowed range/choices.

    Core modules list their parameters as ParamSpecs; the ROS shell turns each into a
    declared parameter with a descriptor (description, range) so users can discover
    them with ``ros2 param describe``, and :meth:`validate` gives the same check offline.
    """

    __slots__ = ("name", "default", "description", "min", "max", "choices", "unit")

    def __init__(self, name: str, default: Any, description: str, *, min: float | None = None,
                 max: float | None = None, choices: Iterable[str] | None = None, unit: str = ""):
        self.name = name
        self.default = default
        self.description = description
        self.min = min
        self.max = max
        self.choices = tuple(choices) if choices is not None else None
        self.unit = unit

    def with_default(self, default: Any) -> "ParamSpec":
        """The same spec with another default (e.g. taken from a scenario file)."""
        spec = ParamSpec(self.name, self.validate(default), self.description, min=self.min, max=self.max,
                         choices=self.choices, unit=self.unit)
        if isinstance(self.default, float):
            spec.default = float(spec.default)
        return spec

    def validate(self, value: Any) -> Any:
        """Return the value (int/float/str/bool as the default's type) or raise ParameterError."""
        if self.choices is not None:
            return check_choice(self.name, value, self.choices)
        if isinstance(self.default, bool):
            if not isinstance(value, bool):
                raise ParameterError(f"{self.name} = {value!r} is not a boolean; true or false is required")
            return value
        if isinstance(self.default, int):
            lo = int(self.min) if self.min is not None else -(2 ** 63)
            hi = int(self.max) if self.max is not None else None
            return check_int(self.name, value, lo, hi)
        if isinstance(self.default, float):
            lo = -math.inf if self.min is None else self.min
            hi = math.inf if self.max is None else self.max
            return check_range(self.name, value, lo, hi, self.unit)
        if isinstance(self.default, str) and not isinstance(value, str):
            raise ParameterError(f"{self.name} = {value!r} is not a string")
        return value

    def __repr__(self) -> str:
        return f"ParamSpec({self.name!r}, {self.default!r})"


def validate_all(specs: Iterable[ParamSpec], values: Mapping[str, Any]) -> dict[str, Any]:
    """Defaults overlaid with ``values`` and validated; unknown names are an error."""
    specs = list(specs)
    known = {s.name: s for s in specs}
    unknown = sorted(set(values) - set(known))
    if unknown:
        raise ParameterError(f"unknown parameter(s) {', '.join(unknown)}; known: {', '.join(sorted(known))}")
    return {s.name: s.validate(values.get(s.name, s.default)) for s in specs}
