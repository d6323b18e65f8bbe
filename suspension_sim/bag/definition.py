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
