"""Fast, by-name copies between value sequences and the fields of rosidl messages.

Filling a message is on the loop's hot path, once per control period on each side. A
rosidl message keeps each field ``f`` in a slot ``_f`` behind a Python property whose
setter, unless the message's ``_check_fields`` is set (``ROS_PYTHON_CHECK_FIELDS=1``),
only stores into that slot. :func:`field_writer` compiles, once per message type and
field list, a function that does exactly that in one unpacking assignment: a plain store
into the slots, or the properties (with rosidl's checks) for a message that asks for
checks. It costs about a quarter of calling the setters one by one.
"""
from __future__ import annotations

from operator import attrgetter


def _check_fields_exist(msg_type, names) -> None:
    fields = msg_type.get_fields_and_field_types()
    unknown = [n for n in names if n not in fields]
    if unknown:
        raise ValueError(f"{msg_type.__name__} has no field {', '.join(unknown)}; its fields: {', '.join(fields)}")


def field_writer(msg_type, names):
    """Compile ``write(msg, values)`` for the fields ``names`` of a ``msg_type`` message.

    ``write`` stores ``values`` (a sequence as long as ``names``) into those fields, as
    ``msg.name = value`` would.
    """
    _check_fields_exist(msg_type, names)
    checked = ", ".join(f"msg.{n}" for n in names) + ","
    if "_check_fields" not in msg_type.__slots__:       # older rosidl: the setters always check
        body = f"{checked} = values"
    else:
        plain = ", ".join(f"msg._{n}" for n in names) + ","
        body = f"if msg._check_fields:\n        {checked} = values\n    else:\n        {plain} = values"
    namespace = {}
    exec(f"def write(msg, values):\n    {body}\n", namespace)   # field names are identifiers (checked above)
    write = namespace["write"]
    write.__qualname__ = write.__name__ = f"write_{msg_type.__name__}_fields"
    return write


def field_reader(msg_type, names):
    """``read(msg) -> tuple`` of the fields ``names`` of a ``msg_type`` message.

    One C-level call that reads the slots (the properties' getters only return them).
    """
    _check_fields_exist(msg_type, names)
    slots = ["_" + n for n in names]
    return attrgetter(*slots) if set(slots) <= set(msg_type.__slots__) else attrgetter(*names)
