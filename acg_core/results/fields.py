"""Field-wise JSON for the frozen result records: each record lists its JSON object once, as a
:class:`Layout` of :class:`Field` entries, and :class:`JsonRecord` writes and reads it.

Why one helper: most of the records' ``to_json``/``from_json`` pairs were the same mechanical
code twice (write each field in the documented key order; read each key back with a
conversion). A layout states the key order, the conversion and whether a field may be missing
once, so writing and reading cannot drift apart. What a layout does is exactly what the
hand-written pairs did, in the same order: required keys are read with ``d[key]`` (a missing
one is a ``KeyError`` naming it), optional ones with ``d.get(key, default)``, each value is
converted as it is read, and a field written only when present is left out when it is ``None``
(or empty), so older files round-trip unchanged.

Every reader takes a JSON object only through :func:`json_object`: a file whose record (or
nested record) is a list, a number or a string is a ``TypeError`` naming what was found, which
every caller reports as an unreadable file in one line. :func:`parse_json` is ``json.loads``
for the files acg reads, with nesting too deep for the parser a ``ValueError`` as well
(:func:`acg_core.validate.parse_json`, re-exported here for the readers).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Literal, Protocol, Self

from acg_core.validate import parse_json

__all__ = [
    "BOOL",
    "DICT",
    "FLOAT",
    "INT",
    "INTS",
    "LIST",
    "MANY_PARAMS",
    "PARAMS",
    "PLAIN",
    "REQUIRED",
    "WALL_TOTALS",
    "Codec",
    "Field",
    "JsonReadable",
    "JsonRecord",
    "Layout",
    "Params",
    "json_object",
    "maybe",
    "optional_record",
    "parse_json",
    "record",
    "record_map",
    "records",
]

#: A task as the JSON files write it: parameter name → value, in the space's dimension order.
Params = Mapping[str, float]

Convert = Callable[[Any], Any]


def _same(value: Any) -> Any:
    return value


def json_object(value: Any, what: str = "a record") -> Mapping[str, Any]:
    """``value`` when it is a JSON object (a mapping).

    :raises TypeError: naming ``what`` and the JSON type found instead.
    """
    if not isinstance(value, Mapping):
        found = {list: "a list", str: "a string", bool: "a boolean", type(None): "null"}
        kind = found.get(type(value), "a number" if isinstance(value, int | float) else "")
        raise TypeError(f"{what} must be a JSON object, not {kind or type(value).__name__}")
    return value


@dataclass(frozen=True)
class Codec:
    """How one field's value is read from its JSON value and written back to it."""

    read: Convert = _same
    write: Convert = _same


#: written and read as it is (strings, and optional numbers the files store as written)
PLAIN = Codec()
INT = Codec(int)
FLOAT = Codec(float)
BOOL = Codec(bool)
#: a JSON object, a plain ``dict`` either way
DICT = Codec(dict, dict)
#: a task: a JSON object of parameter values
PARAMS = DICT
#: a tuple of strings, a JSON list
LIST = Codec(tuple, list)
INTS = Codec(lambda v: tuple(int(s) for s in v), list)
MANY_PARAMS = Codec(lambda v: tuple(dict(p) for p in v), lambda v: [dict(p) for p in v])


class JsonReadable(Protocol):
    """A record with its own JSON pair (a :class:`JsonRecord`, or one written by hand)."""

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> Any: ...

    def to_json(self) -> dict[str, Any]: ...


def maybe(codec: Codec) -> Codec:
    """``codec``, with ``None`` (JSON ``null``) passed through unconverted."""
    return Codec(
        lambda v: codec.read(v) if v is not None else None,
        lambda v: codec.write(v) if v is not None else None,
    )


def record(cls: type[JsonReadable]) -> Codec:
    """A nested record, a JSON object."""
    return Codec(cls.from_json, lambda r: r.to_json())


def optional_record(cls: type[JsonReadable]) -> Codec:
    """A nested record that older files lack: an absent, ``null`` or empty object reads as
    ``None``."""
    return Codec(lambda v: cls.from_json(v) if v else None, lambda r: r.to_json())


def records(cls: type[JsonReadable]) -> Codec:
    """A tuple of records, a JSON list of objects."""
    return Codec(lambda v: tuple(cls.from_json(x) for x in v), lambda rs: [r.to_json() for r in rs])


def record_map(cls: type[JsonReadable]) -> Codec:
    """A mapping of names to records, a JSON object of objects (in its order)."""
    return Codec(
        lambda v: {k: cls.from_json(x) for k, x in json_object(v).items()},
        lambda rs: {k: r.to_json() for k, r in rs.items()},
    )


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


#: the ``default`` of a field whose key every file has (read with ``d[key]``)
REQUIRED: Any = _Required()


@dataclass(frozen=True)
class Field:
    """One entry of a record's JSON object.

    :param name: the record's attribute.
    :param codec: how the value is converted (applied to ``default`` too when the key is
        missing).
    :param key: the JSON key, when it is not ``name``.
    :param default: what a missing key reads as; :data:`REQUIRED`: the key must be there.
    :param omit: ``none``: left out when the value is ``None``; ``empty``: when it is empty
        (fields that older files lack, or that are written only when they say something).
    :param computed: written from a property, never read back.
    """

    name: str
    codec: Codec = PLAIN
    key: str | None = None
    default: Any = REQUIRED
    omit: Literal["never", "none", "empty"] = "never"
    computed: bool = False

    @property
    def json_key(self) -> str:
        return self.key if self.key is not None else self.name

    def omitted(self, value: Any) -> bool:
        if self.omit == "none":
            return value is None
        return self.omit == "empty" and not value


#: a whole record's wall time, stored as ``"totals": {"wall_seconds": ...}`` (0 when the file
#: has none): the field ``wall_seconds`` of ``study.json`` and ``train.json``
WALL_TOTALS = Field(
    "wall_seconds",
    Codec(
        lambda t: float(json_object(t, "totals").get("wall_seconds", 0.0)),
        lambda w: {"wall_seconds": w},
    ),
    key="totals",
    default={},
)


class Layout:
    """A record's JSON object: its fields in the documented key order.

    The hand-written readers this replaces did not all read in key order, and which error a bad
    file raises first depends on it (``KeyError``, ``TypeError`` and ``ValueError`` are reported
    as an unreadable file; ``AttributeError`` is not), so a layout can keep their order:

    :param reads: the attributes in the order they are read, when it is not the key order.
    :param probed: kept for the layouts that name it; every layout now checks first that it
        reads a JSON object (:func:`json_object`: a ``TypeError`` otherwise).
    """

    def __init__(
        self, *fields: Field, reads: tuple[str, ...] | None = None, probed: bool = False
    ) -> None:
        self.fields = fields
        self.probed = probed
        by_name = {f.name: f for f in fields}
        self.reading = fields if reads is None else tuple(by_name[n] for n in reads)

    def __add__(self, other: Layout) -> Layout:
        """This layout's fields followed by ``other``'s (a subclass's record)."""
        return Layout(
            *self.fields,
            *other.fields,
            reads=tuple(f.name for f in (*self.reading, *other.reading)),
            probed=self.probed or other.probed,
        )

    def write(self, obj: object) -> dict[str, Any]:
        """The JSON object of ``obj``, keys in the layout's order."""
        out: dict[str, Any] = {}
        for f in self.fields:
            value = getattr(obj, f.name)
            if not f.omitted(value):
                out[f.json_key] = f.codec.write(value)
        return out

    def read(self, d: Mapping[str, Any]) -> dict[str, Any]:
        """The record's constructor arguments read from ``d``.

        :raises TypeError: when ``d`` is not a JSON object.
        """
        d = json_object(d)
        out: dict[str, Any] = {}
        for f in self.reading:
            if f.computed:
                continue
            value = d[f.json_key] if f.default is REQUIRED else d.get(f.json_key, f.default)
            out[f.name] = f.codec.read(value)
        return out


class JsonRecord:
    """A frozen record whose JSON object is its class's ``layout``."""

    layout: ClassVar[Layout]

    def to_json(self) -> dict[str, Any]:
        """The exact JSON object, keys in the documented order."""
        return self.layout.write(self)

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> Self:
        """The record ``d`` writes (``KeyError``, ``TypeError``, ``ValueError``: it is not one;
        a ``d`` that is not a JSON object is a ``TypeError``)."""
        return cls(**cls.layout.read(d))
