"""Config fields that carry their unit and meaning, and the table rows made from them.

A config dataclass (``RobotSpec``, ``ControllerConfig``, ``InitialCondition``,
``FitnessConfig``, ``LearnConfig`` ...) declares each field with :func:`setting`
instead of a bare default and a comment, so that the unit and the one-line meaning
live in one place.  The documentation's reference tables (``docs/_ext``) and any
help text read them back with :func:`describe`::

    @dataclasses.dataclass(frozen=True)
    class Spec:
        friction: float = setting(0.8, unit="-", doc="Sliding friction, rubber on floor.")

    for row in describe(Spec):
        print(row.name, row.default, row.unit, row.doc)

The module imports nothing from ``biped``, so every layer may use it.
"""

from __future__ import annotations

import dataclasses
import typing
from typing import Any, Callable, Iterator, NamedTuple

UNIT = "unit"  # metadata key: the field's unit ("m", "N m s/rad", "-" for dimensionless)
DOC = "doc"  # metadata key: one or two sentences saying what the field means and why its default

_MISSING = dataclasses.MISSING


class Row(NamedTuple):
    """One config field, as a reference table shows it.

    Attributes:
      name: the field's name (the config file's key).
      type: the annotation as written in the source, e.g. ``"float"``.
      default: the default value (a ``default_factory`` is called), or
        ``dataclasses.MISSING`` when the field is required.
      unit: the unit, ``""`` where the field was declared without :func:`setting`.
      doc: the meaning, ``""`` where the field was declared without :func:`setting`.
    """

    name: str
    type: str
    default: Any
    unit: str
    doc: str


def setting(
    default: Any = _MISSING,
    *,
    unit: str,
    doc: str,
    default_factory: Callable[[], Any] | Any = _MISSING,
    **field_kwargs: Any,
) -> Any:
    """A ``dataclasses.field`` whose metadata holds the field's unit and meaning.

    Args:
      default: the default value; leave it out for a required field or when
        ``default_factory`` is given.
      unit: the unit as the docs print it (``"m"``, ``"N m/rad"``, ``"s"``);
        ``"-"`` for a dimensionless number, ``""`` for a name or a flag.
      doc: what the field means, in one or two sentences (why its default, where
        the paper says so).
      default_factory: a zero-argument callable making the default (for lists
        and other mutable defaults), as in ``dataclasses.field``.
      **field_kwargs: passed on to ``dataclasses.field`` (``repr``, ``compare``,
        ``metadata`` ...); a given ``metadata`` mapping is kept and extended.

    Returns:
      The ``dataclasses.Field`` to assign as the class attribute's default.

    Raises:
      TypeError: if both ``default`` and ``default_factory`` are given, or
        ``unit`` or ``doc`` is not a string (a programming error, not user input).
    """
    if default is not _MISSING and default_factory is not _MISSING:
        raise TypeError("setting() takes default or default_factory, not both")
    if not isinstance(unit, str) or not isinstance(doc, str):
        raise TypeError(f"setting() needs unit and doc as strings, got unit={unit!r}, doc={doc!r}")
    metadata = dict(field_kwargs.pop("metadata", None) or {})
    metadata[UNIT] = unit
    metadata[DOC] = " ".join(doc.split())
    if default_factory is not _MISSING:
        return dataclasses.field(default_factory=default_factory, metadata=metadata, **field_kwargs)
    return dataclasses.field(default=default, metadata=metadata, **field_kwargs)


def unit(cls_or_instance: Any, name: str) -> str:
    """The unit declared for field ``name`` of a config dataclass (``""`` if none)."""
    return _field(cls_or_instance, name).metadata.get(UNIT, "")


def doc(cls_or_instance: Any, name: str) -> str:
    """The meaning declared for field ``name`` of a config dataclass (``""`` if none)."""
    return _field(cls_or_instance, name).metadata.get(DOC, "")


def describe(cls: Any) -> Iterator[Row]:
    """Yields one :class:`Row` per field of the dataclass ``cls``, in declaration order.

    Args:
      cls: a dataclass type or instance.  For an instance the rows hold the
        class defaults, not the instance's values.

    Yields:
      Row(name, type, default, unit, doc).

    Raises:
      TypeError: if ``cls`` is not a dataclass.
    """
    if not dataclasses.is_dataclass(cls):
        raise TypeError(f"describe() needs a dataclass, got {cls!r}")
    if not isinstance(cls, type):
        cls = type(cls)
    for field in dataclasses.fields(cls):
        if field.default is not _MISSING:
            default = field.default
        elif field.default_factory is not _MISSING:
            default = field.default_factory()
        else:
            default = _MISSING
        yield Row(
            name=field.name,
            type=_type_name(field.type),
            default=default,
            unit=field.metadata.get(UNIT, ""),
            doc=field.metadata.get(DOC, ""),
        )


def _field(cls_or_instance: Any, name: str) -> dataclasses.Field:
    for field in dataclasses.fields(cls_or_instance):
        if field.name == name:
            return field
    raise KeyError(f"{type(cls_or_instance).__name__ if not isinstance(cls_or_instance, type) else cls_or_instance.__name__} has no field {name!r}")


def _type_name(annotation: Any) -> str:
    # With `from __future__ import annotations` the annotation is already the source text.
    if isinstance(annotation, str):
        return annotation
    if isinstance(annotation, type) and not typing.get_args(annotation):
        return annotation.__name__
    return str(annotation).replace("typing.", "")
