"""Messages as plain Python values, read from the proto's descriptors, so a
field or an enum value the proto gains needs no code here: enum values by
their names in lower case without the enum's prefix (`OBSERVATION_PARTIAL`
is "partial", as the trace writes it), a `Point` as [x, y], an unset
optional scalar as None, an unset message left out."""

from __future__ import annotations

from typing import Any

from google.protobuf.descriptor import EnumDescriptor, FieldDescriptor
from google.protobuf.message import Message


def enum_prefix(enum: EnumDescriptor) -> str:
    """The prefix every value of `enum` carries (`SENSOR_KIND_`): its
    unspecified value's name without `UNSPECIFIED`, else the common start."""
    names = [v.name for v in enum.values]
    for name in names:
        if name.endswith("_UNSPECIFIED"):
            return name.removesuffix("UNSPECIFIED")
    prefix = names[0]
    for name in names[1:]:
        while not name.startswith(prefix):
            prefix = prefix[:-1]
    return prefix[: prefix.rfind("_") + 1]


def enum_name(enum: EnumDescriptor, value: int) -> str:
    """`value`'s name in lower case without the prefix; a value this
    package's stubs do not know (a newer server's) as `"<enum>_<value>"`."""
    known = enum.values_by_number.get(value)
    if known is None:
        return f"{enum_prefix(enum).lower()}{value}"
    return known.name.removeprefix(enum_prefix(enum)).lower()


def plain(message: Message) -> dict[str, Any]:
    """`message` as a dict of plain values, field by field."""
    out: dict[str, Any] = {}
    for field in message.DESCRIPTOR.fields:
        value = getattr(message, field.name)
        if _repeated(field):
            out[field.name] = [_value(field, v) for v in value]
        elif field.has_presence and not message.HasField(field.name):
            if field.type != FieldDescriptor.TYPE_MESSAGE and field.containing_oneof is None:
                out[field.name] = None
        else:
            out[field.name] = _value(field, value)
    return out


def _repeated(field: FieldDescriptor) -> bool:
    # `label` is deprecated in protobuf 6.32 in favour of `is_repeated`,
    # which older releases lack.
    flag = getattr(field, "is_repeated", None)
    if flag is None:
        return field.label == FieldDescriptor.LABEL_REPEATED
    return bool(flag() if callable(flag) else flag)


def _value(field: FieldDescriptor, value: Any) -> Any:
    if field.type == FieldDescriptor.TYPE_ENUM:
        return enum_name(field.enum_type, value)
    if field.type == FieldDescriptor.TYPE_MESSAGE:
        if field.message_type.full_name == "marcopolo.v1.Point":
            return [value.x, value.y]
        return plain(value)
    return value
