"""ROS 2 message types for bags: names, classes, ``ros2msg`` schema text and type hashes.

The schema text is built the way rosbag2 does it (``LocalMessageDefinitionSource``): the
type's own ``.msg`` file verbatim, then every dependency once, depth first in sorted
order, each after an 80-character ``=`` line and a ``MSG: pkg/Type`` line. That is what
Foxglove, ``mcap-ros2-support`` and ``rosbags`` expect to parse.
"""
from __future__ import annotations

import functools
import importlib
import json
import os
import re
import sys
from pathlib import Path

from suspension_common.params import ParameterError

SEPARATOR = "=" * 80

# Field types that are not messages (ros2msg primitive names).
_PRIMITIVES = {
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string", "wstring", "time", "duration",
}
# A field line starts with its type: optional "pkg/", the type name, optional array suffix.
_FIELD_TYPE = re.compile(r"^\s*(?:([A-Za-z]\w*)/)?([A-Za-z]\w*)(?:\[[^\]]*\])?(?:<=\d+)?\s+\w", re.M)


def type_name(msg_type) -> str:
    """``'pkg/msg/Type'`` for a message class, instance or a type name (``pkg/Type`` too).

    Parameters
    ----------
    msg_type : type, message or str
        A generated ROS 2 message class or instance, or ``'pkg/msg/Type'`` / ``'pkg/Type'``.

    Returns
    -------
    str
        The full type name.

    Raises
    ------
    ParameterError
        If the string is not a type name or the object is not a ROS 2 message.
    """
    if isinstance(msg_type, str):
        parts = msg_type.split("/")
        if len(parts) == 2:
            parts.insert(1, "msg")
        if len(parts) != 3 or not all(parts):
            raise ParameterError(f"message type = {msg_type!r} is not a type name; expected 'pkg/msg/Type'")
        return "/".join(parts)
    cls = msg_type if isinstance(msg_type, type) else type(msg_type)
    module = cls.__module__.split(".")
    if len(module) < 2 or not hasattr(cls, "get_fields_and_field_types"):
        raise ParameterError(f"message type = {cls!r} is not a ROS 2 message class")
    return f"{module[0]}/{module[1]}/{cls.__name__}"


@functools.lru_cache(maxsize=None)
def message_class(name: str):
    """The generated Python class of a type name, e.g. ``'std_msgs/msg/Header'``.

    Parameters
    ----------
    name : str
        Type name (``pkg/msg/Type`` or ``pkg/Type``).

    Returns
    -------
    type
        The message class (cached).

    Raises
    ------
    ParameterError
        If the name is malformed or the type is not installed in this environment.
    """
    pkg, sub, cls = type_name(name).split("/")
    try:
        return getattr(importlib.import_module(f"{pkg}.{sub}"), cls)
    except (ImportError, AttributeError):
        raise ParameterError(
            f"message type = {name!r} is not installed in this Python environment; "
            "build/source the package that defines it"
        ) from None


def _share_dirs() -> list[Path]:
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    prefixes.append(sys.prefix)  # PyPI ROS wheels install share/ into the venv
    return [Path(p) / "share" for p in prefixes]


def _interface_file(name: str, suffix: str) -> Path:
    pkg, sub, cls = type_name(name).split("/")
    for share in _share_dirs():
        path = share / pkg / sub / f"{cls}{suffix}"
        if path.is_file():
            return path
    raise ParameterError(
        f"message type = {name!r}: {pkg}/{sub}/{cls}{suffix} not found under {', '.join(map(str, _share_dirs()))}; "
        "is the interface package built and sourced?"
    )


@functools.lru_cache(maxsize=None)
def msg_text(name: str) -> str:
    """The installed ``.msg`` file of a type, verbatim.

    Parameters
    ----------
    name : str
        Type name; its package's ``share/<pkg>/msg`` folder must be installed.

    Returns
    -------
    str
        The file's text.

    Raises
    ------
    ParameterError
        If no ``share/<pkg>/msg/<Type>.msg`` is found under ``AMENT_PREFIX_PATH`` or the venv.
    """
    return _interface_file(name, ".msg").read_text()


def _dependencies(text: str, package: str) -> list[str]:
    deps = set()
    for line in text.splitlines():
        line = line.split("#", 1)[0]
        m = _FIELD_TYPE.match(line)
        if m is None:
            continue
        pkg, typ = m.group(1), m.group(2)
        if pkg is None and typ in _PRIMITIVES:  # constants are always primitive
            continue
        deps.add(f"{pkg or package}/{typ}")
    return sorted(deps)


@functools.lru_cache(maxsize=None)
def definition_text(name: str) -> str:
    """rosbag2-style ``ros2msg`` schema text: the type and all nested definitions.

    Parameters
    ----------
    name : str
        Type name of the root message.

    Returns
    -------
    str
        The schema text stored in the bag (see the module).

    Raises
    ------
    ParameterError
        If the ``.msg`` file of the type or of a dependency is not installed.
    """
    root = type_name(name)
    seen: set[str] = set()

    def append(full: str) -> str:
        pkg = full.split("/")[0]
        text = msg_text(full)
        out = text
        for dep in _dependencies(text, pkg):
            if dep not in seen:
                seen.add(dep)
                out += f"\n{SEPARATOR}\nMSG: {dep}\n" + append(dep)
        return out

    return append(root)


@functools.lru_cache(maxsize=None)
def type_hash(name: str) -> str:
    """The type's ``RIHS01_...`` description hash, read from the installed ``.json``.

    Parameters
    ----------
    name : str
        Type name; its package's ``.json`` type description must be installed.

    Returns
    -------
    str
        The hash string, as rosbag2 writes it into metadata.yaml and the channel metadata.

    Raises
    ------
    ParameterError
        If the ``.json`` is not installed or holds no hash for the type.
    """
    full = type_name(name)
    doc = json.loads(_interface_file(full, ".json").read_text())
    for entry in doc.get("type_hashes", []):
        if entry.get("type_name") == full:
            return entry["hash_string"]
    raise ParameterError(f"message type = {name!r}: its .json has no type hash")


def schema_fields(text: str, name: str) -> dict[str, tuple[tuple[str, str], ...]]:
    """What a ``ros2msg`` schema text puts on the wire: per type, its fields in order.

    Comments, blank lines, constants and default values are left out (they are not
    serialized); a nested type without package gets its section's package.

    Parameters
    ----------
    text : str
        Schema text as :func:`definition_text` builds it (or rosbag2 stores it).
    name : str
        Type name of the root message (the schema's name).

    Returns
    -------
    dict of str to tuple of (str, str)
        ``{'pkg/msg/Type': ((field type, field name), ...)}`` for the root and every ``MSG:`` section.

    Raises
    ------
    ParameterError
        If a section's type name is malformed.
    """
    sections: dict[str, list[tuple[str, str]]] = {}
    current = type_name(name)
    fields = sections.setdefault(current, [])
    lines = iter(text.splitlines())
    for line in lines:
        if line.strip() == SEPARATOR:
            header = next(lines, "").strip()
            current = type_name(header.removeprefix("MSG:").strip())
            fields = sections.setdefault(current, [])
            continue
        parts = line.split("#", 1)[0].split(None, 1)
        if len(parts) < 2 or re.match(r"\w+\s*=", parts[1]):  # blank, comment or constant
            continue
        pkg, typ, suffix = re.match(r"(?:(\w+)/)?(\w+)(.*)", parts[0]).groups()
        if pkg is None and typ not in _PRIMITIVES:
            pkg = current.split("/")[0]
        fields.append((f"{pkg}/{typ}{suffix}" if pkg else parts[0], parts[1].split()[0]))
    return {key: tuple(value) for key, value in sections.items()}


@functools.lru_cache(maxsize=None)
def installed_fields(name: str) -> dict[str, tuple[tuple[str, str], ...]]:
    """:func:`schema_fields` of the installed :func:`definition_text` of a type (cached).

    Parameters
    ----------
    name : str
        Type name.

    Returns
    -------
    dict of str to tuple of (str, str)
        Per type, its fields in order.

    Raises
    ------
    ParameterError
        If the ``.msg`` file of the type or of a dependency is not installed.
    """
    return schema_fields(definition_text(name), name)


def schema_differences(recorded_text: str, name: str) -> list[str]:
    """How a recorded schema text of a type differs on the wire from the installed definition.

    Parameters
    ----------
    recorded_text : str
        The ``ros2msg`` schema text a bag stores for ``name``.
    name : str
        Type name.

    Returns
    -------
    list of str
        One phrase per differing type (fields only in the bag, only installed, of another
        type, or in another order); empty if both serialize alike.

    Raises
    ------
    ParameterError
        If the installed ``.msg`` files are missing or a section's type name is malformed.
    """
    recorded, installed = schema_fields(recorded_text, name), installed_fields(name)
    out = []
    # Types in only one text show up as a changed field type of the type that uses them.
    for full in (key for key in installed if key in recorded):
        bag, here = recorded[full], installed[full]
        if bag == here:
            continue
        bag_types, here_types = dict((n, t) for t, n in bag), dict((n, t) for t, n in here)
        where = "" if full == type_name(name) else f"in {full}: "
        notes = []
        added = [n for n in here_types if n not in bag_types]
        removed = [n for n in bag_types if n not in here_types]
        changed = [f"{n} {bag_types[n]} -> {here_types[n]}" for n in here_types
                   if n in bag_types and bag_types[n] != here_types[n]]
        if added:
            notes.append(f"the installed one has fields {', '.join(added)} that the bag's lacks")
        if removed:
            notes.append(f"the bag's has fields {', '.join(removed)} that the installed one lacks")
        if changed:
            notes.append(f"field types changed (bag -> installed): {', '.join(changed)}")
        out.append(where + ("; ".join(notes) or "the same fields in another order"))
    return out
