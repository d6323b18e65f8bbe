"""Parameter validation and ROS params-file loading shared by every core module.

Every check raises :class:`ParameterError` with a message that names the parameter,
the offending value and what is allowed, so a user can fix a preset without reading code.
"""
from __future__ import annotations

import difflib
import math
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping

import yaml

from .errors import ParameterError  # noqa: F401  (re-exported: every check here raises it)

PACKAGE = "semiactive_suspension"


def _config_dir() -> Path:
    """``config/`` of the checkout (editable/venv use) or share/<package>/config (colcon)."""
    checkout = Path(__file__).resolve().parent.parent / "config"
    if checkout.is_dir():
        return checkout
    try:
        from ament_index_python.packages import get_package_share_directory  # only in a colcon install

        return Path(get_package_share_directory(PACKAGE)) / "config"
    except (ImportError, LookupError):
        return checkout


#: Root of the ``config/`` folder (presets, scenarios, controllers, FE models).
CONFIG_DIR = _config_dir()




def _describe(value: Any) -> str:
    return repr(value)


def check_finite(name: str, value: Any) -> float:
    """Return ``value`` as float; reject non-numbers (booleans too), NaN and inf."""
    try:
        if isinstance(value, bool):
            raise TypeError
        x = float(value)
    except (TypeError, ValueError, OverflowError):
        raise ParameterError(f"{name} = {_describe(value)} is not a number; a finite real number is required") from None
    if not math.isfinite(x):
        raise ParameterError(f"{name} = {_describe(value)} is not finite; a finite real number is required")
    return x


def check_positive(name: str, value: Any, unit: str = "") -> float:
    """Return ``value`` as float if it is finite and > 0, else a ParameterError naming it and its ``unit``.

    Examples
    --------
    >>> check_positive("sprung_mass_kg", 400, "kg")
    400.0
    >>> check_positive("sprung_mass_kg", 0.0, "kg")
    Traceback (most recent call last):
        ...
    suspension_common.errors.ParameterError: sprung_mass_kg = 0.0 kg is not allowed; it must be > 0
    """
    x = check_finite(name, value)
    if x <= 0.0:
        raise ParameterError(f"{name} = {_describe(value)}{' ' + unit if unit else ''} is not allowed; it must be > 0")
    return x


def check_nonnegative(name: str, value: Any, unit: str = "") -> float:
    """Return ``value`` as float if it is finite and >= 0, else a ParameterError naming it and its ``unit``."""
    x = check_finite(name, value)
    if x < 0.0:
        raise ParameterError(f"{name} = {_describe(value)}{' ' + unit if unit else ''} is not allowed; it must be >= 0")
    return x


def check_range(name: str, value: Any, lo: float, hi: float, unit: str = "") -> float:
    """Return ``value`` as float if ``lo <= value <= hi`` (closed interval), else a ParameterError.

    Examples
    --------
    >>> check_range("nu", 0.3, 0.0, 0.5)
    0.3
    >>> check_range("nu", 0.6, 0.0, 0.5)
    Traceback (most recent call last):
        ...
    suspension_common.errors.ParameterError: nu = 0.6 is out of range; allowed is [0.0, 0.5]
    """
    x = check_finite(name, value)
    if not lo <= x <= hi:
        raise ParameterError(
            f"{name} = {_describe(value)}{' ' + unit if unit else ''} is out of range; allowed is [{lo}, {hi}]"
        )
    return x


def check_int(name: str, value: Any, lo: int, hi: int | None = None) -> int:
    """Return ``value`` as int if it is integral (``2.0`` is, ``2.5`` and booleans are not) and in ``[lo, hi]``.

    Examples
    --------
    >>> check_int("substeps", 4.0, 1)
    4
    >>> check_int("substeps", 2.5, 1)
    Traceback (most recent call last):
        ...
    suspension_common.errors.ParameterError: substeps = 2.5 is not an integer
    """
    if (isinstance(value, bool) or not isinstance(value, (int, float))
            or isinstance(value, float) and not value.is_integer()):  # NaN and inf are no integers either
        raise ParameterError(f"{name} = {_describe(value)} is not an integer")
    n = int(value)
    if n < lo or (hi is not None and n > hi):
        allowed = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
        raise ParameterError(f"{name} = {n} is out of range; it must be {allowed}")
    return n


def check_choice(name: str, value: Any, allowed: Iterable[str]) -> str:
    """Return ``value`` if it is one of ``allowed``, else a ParameterError listing them.

    Examples
    --------
    >>> check_choice("mode", "lockstp", ["free", "lockstep", "realtime"])
    Traceback (most recent call last):
        ...
    suspension_common.errors.ParameterError: mode = 'lockstp' is unknown; allowed: free, lockstep, realtime
    """
    allowed = list(allowed)
    if value not in allowed:
        raise ParameterError(f"{name} = {_describe(value)} is unknown; allowed: {', '.join(map(str, allowed))}")
    return value


def check_name_list(name: str, value: Any) -> list[str]:
    """A YAML list of names (strings); a single string or anything else is refused."""
    if not isinstance(value, list) or not all(isinstance(v, str) and v for v in value):
        raise ParameterError(f"{name} = {_describe(value)} is not allowed; a list of names like [a, b] is required")
    return list(value)


def require(mapping: Mapping[str, Any], key: str, where: str) -> Any:
    """``mapping[key]`` or a ParameterError saying which file/section lacks it."""
    if key not in mapping:
        raise ParameterError(f"{where}: required parameter '{key}' is missing (present: {', '.join(sorted(mapping))})")
    return mapping[key]


PARAMS_FILE_FORM = "a ROS 2 params file '<node or /**>: {ros__parameters: {name: value, ...}}' is required"


class ParamsFile(dict):
    """The ``ros__parameters`` of a params file, remembering where each name was written.

    :attr:`lines` maps a name (nested ones also dotted, ``road.type``) to its 1-based line;
    :meth:`where` gives ``"file:line: "`` for error messages.
    """

    def __init__(self, values: Mapping[str, Any], path: Path, lines: Mapping[str, int]):
        super().__init__(values)
        self.path = path
        self.lines = dict(lines)

    def where(self, name: str | None = None) -> str:
        """``"file:line: "`` of ``name`` (``"file: "`` where its line is not known)."""
        line = self.lines.get(name) if name is not None else None
        return f"{self.path}:{line}: " if line else f"{self.path}: "

    def with_values(self, values: Mapping[str, Any]) -> "ParamsFile":
        """Other values (e.g. flattened) from the same file."""
        return ParamsFile(values, self.path, self.lines)

    @contextmanager
    def errors(self, name: str | None = None) -> Iterator[None]:
        """Prefix ParameterErrors raised inside the block with the file name and line.

        The line is that of ``name`` where given; errors already naming the file are left as they are.
        """
        try:
            yield
        except ParameterError as exc:
            if str(exc).startswith(str(self.path)):
                raise
            raise ParameterError(f"{self.where(name)}{exc}") from None


def _where(values: Mapping[str, Any], name: str | None = None) -> str:
    return values.where(name) if isinstance(values, ParamsFile) else ""


def read_text_file(path: str | Path, form: str) -> str:
    """A file as UTF-8 text, or a one-line error naming the line of the first bad byte.

    ``form`` says what is allowed; it ends every error message.
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ParameterError(f"{path} cannot be read: {exc.strerror or exc}; {form}") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise ParameterError(f"{path}:{line}: byte 0x{data[exc.start]:02x} is not UTF-8 text; {form} "
                             "(UTF-8 text)") from None


def read_yaml_file(path: str | Path, form: str = PARAMS_FILE_FORM) -> tuple[Any, yaml.Node | None]:
    """(document, its node tree) of a one-document UTF-8 YAML file.

    Every fault is one line with file:line:column where the parser knows it, and ``form``
    (what is allowed).
    """
    path = Path(path)
    text = read_text_file(path, form)
    loader = None
    try:
        loader = yaml.SafeLoader(text)  # checks the characters at once
        node = loader.get_single_node()
        _refuse_duplicate_keys(path, node)
        return (loader.construct_document(node) if node is not None else None), node
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"{path}:{mark.line + 1}:{mark.column + 1}" if mark is not None else str(path)
        problem = " ".join(str(exc.problem or exc.context or "invalid YAML").split())
        raise ParameterError(f"{where}: YAML syntax error: {problem}; {form}") from None
    except yaml.reader.ReaderError as exc:  # a character YAML does not allow (NUL, control characters)
        line = text.count("\n", 0, exc.position) + 1
        raise ParameterError(f"{path}:{line}: character {exc.character!r} is not allowed in YAML; {form}") from None
    except RecursionError:
        raise ParameterError(f"{path}: YAML nested too deeply; {form}") from None
    finally:
        if loader is not None:
            loader.dispose()


CSV_SEPARATORS = {";": "semicolon", "\t": "tab", "|": "bar"}


def read_numeric_csv(path: str | Path, form: str, *,
                     min_columns: int = 1) -> tuple[list[str] | None, list[list[float]]]:
    """``(header names or None, rows of floats)`` of a comma-separated UTF-8 file.

    '#' starts a comment; blank lines are skipped; one first row of names is allowed.
    Every row has the same number of fields, at least ``min_columns``. Faults give one
    line with file:line and ``form`` (what is allowed).
    """
    path = Path(path)
    text = read_text_file(path, form)
    names, rows = None, []
    for number, raw in enumerate(text.splitlines(), 1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        sep = next((c for c in CSV_SEPARATORS if c in line), None)
        if sep is not None:
            raise ParameterError(f"{path}:{number}: {CSV_SEPARATORS[sep]} separator found; fields are separated by "
                                 f"commas, with a decimal point; {form}")
        fields = [f.strip() for f in line.split(",")]
        if len(fields) < min_columns:
            raise ParameterError(f"{path}:{number}: {len(fields)} field(s) in {line!r}; at least {min_columns} "
                                 f"comma-separated are required; {form}")
        width = len(names or rows[0]) if (names or rows) else len(fields)
        if len(fields) != width:
            raise ParameterError(f"{path}:{number}: {len(fields)} fields where the rows above have {width}; {form}")
        try:
            values = [float(f) for f in fields]
        except ValueError:
            if names is None and not rows:
                names = fields
                continue
            bad = next(f for f in fields if not _is_number(f))
            raise ParameterError(f"{path}:{number}: {bad!r} is not a number; {form}") from None
        rows.append(values)
    return names, rows


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _refuse_duplicate_keys(path: Path, node: yaml.Node | None) -> None:
    """YAML loaders keep the last of two equal keys silently; a params file must not."""
    if isinstance(node, yaml.SequenceNode):
        for item in node.value:
            _refuse_duplicate_keys(path, item)
    elif isinstance(node, yaml.MappingNode):
        first: dict[str, yaml.Node] = {}
        for key, value in node.value:
            if isinstance(key, yaml.ScalarNode) and key.value != "<<":  # '<<' merges an anchor
                if key.value in first:
                    raise ParameterError(f"{path}:{_line(key)}: {key.value!r} is given twice (first on line "
                                         f"{_line(first[key.value])}); each name is allowed once per mapping")
                first[key.value] = key
            _refuse_duplicate_keys(path, value)


def _entries(node: yaml.Node) -> dict[Any, tuple[yaml.Node, yaml.Node]]:
    """Key -> (key node, value node) of a YAML mapping node."""
    if not isinstance(node, yaml.MappingNode):
        return {}
    return {k.value: (k, v) for k, v in node.value if isinstance(k, yaml.ScalarNode)}


def _line(node: yaml.Node | None) -> int | None:
    return node.start_mark.line + 1 if node is not None else None


def _kind(value: Any) -> str:
    return {list: "list", str: "string", type(None): "empty value"}.get(type(value), type(value).__name__)


def _parameter_lines(path: Path, params: Mapping, node: yaml.Node, prefix: str = "") -> dict[str, int]:
    """Line of every (dotted) parameter name; non-string names are refused."""
    lines = {}
    entries = _entries(node)
    for key, value in params.items():
        key_node, value_node = entries.get(key if isinstance(key, str) else str(key), (None, None))
        if not isinstance(key, str) or not key:
            line = _line(key_node) or _line(node)
            raise ParameterError(f"{path}:{line}: parameter name {key!r} is not allowed; names are non-empty strings "
                                 "(letters, digits, '_', '.')")
        name = f"{prefix}{key}"
        if key_node is not None:
            lines[name] = _line(key_node)
        if isinstance(value, Mapping):
            lines.update(_parameter_lines(path, value, value_node, name + "."))
    return lines


def load_params_file(path: str | Path, node: str | None = None) -> ParamsFile:
    """Read a ROS 2 params file and return the flat ``ros__parameters`` dict.

    The file has the standard form ``<node or /**>: {ros__parameters: {...}}``. With
    ``node`` given, that node's section is merged over the ``/**`` wildcard section.
    Nested dicts are kept nested (ROS flattens them to dotted names; see
    :func:`flatten` / :func:`unflatten`). Every fault of the file itself (missing, not
    UTF-8, YAML syntax, wrong structure) is a one-line ParameterError naming the file
    and, where the parser knows it, the line; the result remembers each name's line.
    """
    path = Path(path)
    if not path.is_file():
        raise ParameterError(f"params file {path} does not exist" + (" (it is a directory)" if path.is_dir() else ""))
    doc, root = read_yaml_file(path)
    if doc is None:
        raise ParameterError(f"{path}: the file is empty; {PARAMS_FILE_FORM}")
    if not isinstance(doc, dict):
        raise ParameterError(f"{path}:{_line(root)}: the top level is a {_kind(doc)}; {PARAMS_FILE_FORM}")
    top = _entries(root)
    merged: dict[str, Any] = {}
    lines: dict[str, int] = {}
    sections = ["/**"] + ([node, "/" + node] if node else [])
    if node is None and len(doc) == 1:
        sections = list(doc)
    for key in sections:
        if key not in doc:
            continue
        section = doc[key]
        key_node, section_node = top.get(key, (None, None))
        if not isinstance(section, dict) or "ros__parameters" not in section:
            raise ParameterError(f"{path}:{_line(key_node)}: section {key!r} has no 'ros__parameters' mapping; "
                                 f"{PARAMS_FILE_FORM}")
        params = section["ros__parameters"]
        params_node = _entries(section_node).get("ros__parameters", (None, None))[1]
        if params is None:
            continue
        if not isinstance(params, dict):
            raise ParameterError(f"{path}:{_line(params_node)}: 'ros__parameters' of {key!r} is a {_kind(params)}; "
                                 f"a mapping of parameter names to values is required")
        lines.update(_parameter_lines(path, params, params_node))
        merged.update(params)
    if not merged:
        names = [str(k) for k in doc]
        hint = difflib.get_close_matches(node, names, n=1) if node else []
        raise ParameterError(f"{path}: no ros__parameters for {node or 'any node'} (sections: "
                             f"{', '.join(map(repr, names))})"
                             + (f"; section {hint[0]!r} is close: did you mean '{node}'?" if hint else ""))
    return ParamsFile(merged, path, lines)


def flatten(params: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested dict -> ROS dotted parameter names; a :class:`ParamsFile` stays one (with its lines).

    Examples
    --------
    >>> flatten({"road": {"type": "bump", "bump": {"height_m": 0.05}}, "seed": 1})
    {'road.type': 'bump', 'road.bump.height_m': 0.05, 'seed': 1}
    """
    out: dict[str, Any] = {}
    for key, value in params.items():
        name = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, Mapping):
            out.update(flatten(value, name))
        else:
            out[name] = value
    return params.with_values(out) if isinstance(params, ParamsFile) else out


def unflatten(params: Mapping[str, Any]) -> dict[str, Any]:
    """ROS dotted parameter names -> nested dict (inverse of :func:`flatten`).

    Examples
    --------
    >>> unflatten({"road.type": "bump", "road.bump.height_m": 0.05, "seed": 1})
    {'road': {'type': 'bump', 'bump': {'height_m': 0.05}}, 'seed': 1}
    """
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


def close_names(name: str, known: Iterable[str], n: int = 3) -> list[str]:
    """The known names closest to a misspelled one (difflib), best first."""
    return difflib.get_close_matches(str(name), list(known), n=n, cutoff=0.6)


def unknown_names_message(unknown: Iterable[str], known: Iterable[str], what: str = "parameter") -> str:
    """``"unknown parameter 'mdoe' (did you mean 'mode'?); known: ..."``, for errors and warnings."""
    known = sorted(known)
    parts = []
    for name in sorted(map(str, unknown)):
        close = close_names(name, known)
        parts.append(repr(name) + (f" (did you mean {' or '.join(repr(c) for c in close)}?)" if close else ""))
    return f"unknown {what}{'s' if len(parts) > 1 else ''} {', '.join(parts)}; known: {', '.join(known)}"


def validate_all(specs: Iterable[ParamSpec], values: Mapping[str, Any]) -> dict[str, Any]:
    """Defaults overlaid with ``values`` and validated.

    Unknown names are an error naming the closest known ones. Values from a
    :class:`ParamsFile` get its file:line in errors.
    """
    specs = list(specs)
    known = {s.name: s for s in specs}
    unknown = sorted(set(values) - set(known), key=str)
    if unknown:
        raise ParameterError(_where(values, unknown[0]) + unknown_names_message(unknown, known))
    out = {}
    for s in specs:
        try:
            out[s.name] = s.validate(values.get(s.name, s.default))
        except ParameterError as exc:
            raise ParameterError(f"{_where(values, s.name)}{exc}") from None
    return out
