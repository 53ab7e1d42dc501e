"""Options declared once: a frozen dataclass per component type, everything else derived.

A component type used to state its options three or four times (a JSON Schema, the
defaults again in ``options.get(key, default)`` calls, a dataclass repeating the fields,
a table in the docs), and the copies drifted apart until an option could be accepted,
documented and parsed yet never read. Here a type declares each option once, as a field
of a :class:`Settings` subclass made with :func:`option`, and from that one declaration
come

- the JSON Schema fragment the workcell validator checks, with lines, before anything
  opens (:meth:`Settings.json_schema`; a component's ``options_schema`` is this);
- the filled and typed values the code reads (:meth:`Settings.from_options`), which also
  refuses what the schema refuses, for a component built in code rather than from a file;
- the table in the docs (:mod:`reachflow.settings_docs`).

::

    class EventLog(Output):
        class Settings(Settings):
            path: str = option(description="File to write.", min_length=1)
            hands: bool = option(False, description="Also write every hand sample.")

        def open(self) -> None:
            ... self.settings.path ...

The rules, and why they are what they are:

- The annotation is the option's JSON type: ``bool``, ``int``, ``float``, ``str``,
  ``Literal[...]`` (one of these values), ``tuple[X, ...]`` (a list; ``tuple[X, X]`` a
  list of exactly two), ``dict[str, X]`` (a mapping), another :class:`Settings` (a nested
  mapping), ``Any``, or a union of them. ``X | None`` with the default ``None`` is an
  option without a default: ``None`` means "not given" (a YAML ``null`` is refused,
  because an empty value is more often a slip than a choice). Annotations are resolved
  in the module's globals, so the types they name must exist there at run time.
- ``minimum``, ``maximum``, ``exclusive_minimum``, ``exclusive_maximum``, ``enum``,
  ``min_length`` and ``pattern`` constrain the numbers or strings of the value wherever
  they are: the value itself, the items of a list, the values of a mapping.
- A field without a default is a required option. Sequences arrive as tuples, nested
  mappings as their :class:`Settings`, numbers as the annotated ``int`` or ``float``.
- What one dataclass field cannot say goes beside it: ``schema_extra`` (JSON Schema
  keywords added to the object's schema, such as ``if``/``then`` or ``dependentRequired``
  for options that go together), :meth:`Settings.problems` (checks across options that
  JSON Schema cannot express, with a message each), ``option(schema=...)`` (keywords for
  one option), and ``option(key=...)`` for a YAML key that is no Python name (``in``).

Settings built directly (``EventLog.Settings(path="x")``) are trusted code and are not
checked; :meth:`Settings.from_options` is the way in for user data.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import types
import typing
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import MISSING, dataclass
from typing import Any, ClassVar, Literal, Self, Union, dataclass_transform

KeyPath = tuple[str | int, ...]
"""Where a value sits in the options: ``("dropout", "fraction")``, ``("stations", 0)``."""

_META = "reachflow.option"
_BOUNDS = (
    ("minimum", "minimum"),
    ("maximum", "maximum"),
    ("exclusive_minimum", "exclusiveMinimum"),
    ("exclusive_maximum", "exclusiveMaximum"),
)
_SCALARS: dict[Any, str] = {bool: "boolean", int: "integer", float: "number", str: "string"}


@dataclass(frozen=True)
class Option:
    """What :func:`option` records about one field, besides its type and default."""

    description: str
    key: str | None = None
    minimum: float | None = None
    maximum: float | None = None
    exclusive_minimum: float | None = None
    exclusive_maximum: float | None = None
    enum: tuple[Any, ...] | None = None
    min_items: int | None = None
    max_items: int | None = None
    min_length: int | None = None
    pattern: str | None = None
    default_text: str | None = None
    """How the docs describe the default of an option without one (``the sensor's``)."""
    schema: Mapping[str, Any] | None = None


def option(
    default: Any = MISSING,
    *,
    description: str,
    key: str | None = None,
    minimum: float | None = None,
    maximum: float | None = None,
    exclusive_minimum: float | None = None,
    exclusive_maximum: float | None = None,
    enum: Iterable[Any] | None = None,
    min_items: int | None = None,
    max_items: int | None = None,
    min_length: int | None = None,
    pattern: str | None = None,
    default_text: str | None = None,
    schema: Mapping[str, Any] | None = None,
) -> Any:
    """One option: its default (none: required), its meaning and its constraints.

    ``description`` is what editors, error messages and the docs show; its first
    sentence should say what the option is. ``key`` is the YAML key when it differs from
    the field's name. ``default_text`` describes, for the docs, what an option without a
    default means when it is not given. ``schema`` holds JSON Schema keywords for this
    option that the other arguments cannot express.
    """
    given = dict(locals())
    given["enum"] = tuple(enum) if enum is not None else None
    spec = Option(**{f.name: given[f.name] for f in dataclasses.fields(Option)})
    metadata = {_META: spec}
    if default is MISSING:
        return dataclasses.field(metadata=metadata)
    if isinstance(default, list):
        default = tuple(default)
    if isinstance(default, dict):
        frozen = dict(default)
        return dataclasses.field(default_factory=lambda: dict(frozen), metadata=metadata)
    return dataclasses.field(default=default, metadata=metadata)


@dataclass(frozen=True)
class OptionField:
    """One declared option, as the schema, the parser and the docs see it."""

    name: str
    """The Python attribute."""
    key: str
    """The YAML key."""
    hint: Any
    spec: Option
    default: Any
    required: bool


class SettingsError(ValueError):
    """Options that the declaration refuses; one line per problem, joined by ``; ``.

    ``problems`` holds ``(path, at_key, message)``: where in the options (empty for the
    options as a whole), whether the problem is the key itself (an unknown key), and
    what is wrong, so the validator can put each on its own line of the file.
    """

    def __init__(self, problems: list[tuple[KeyPath, bool, str]]) -> None:
        self.problems = problems
        super().__init__(self.describe())

    def describe(self, prefix: KeyPath = ()) -> str:
        """The problems as one line, each key path starting with ``prefix``."""
        from reachflow.workcell.errors import format_key_path

        parts = []
        for path, _, message in self.problems:
            where = format_key_path((*prefix, *path))
            parts.append(f"{where}: {message}" if where else message)
        return "; ".join(parts)


@dataclass_transform(kw_only_default=True, frozen_default=True, field_specifiers=(option,))
class Settings:
    """Base of every declaration of options; subclasses are made frozen dataclasses."""

    schema_extra: ClassVar[Mapping[str, Any]] = {}
    """JSON Schema keywords added to the object schema (``if``/``then``, ``anyOf`` …)."""

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        dataclass(frozen=True, kw_only=True)(cls)
        for f in dataclasses.fields(cls):
            if _META not in f.metadata:
                raise TypeError(
                    f"{cls.__qualname__}.{f.name}: declare it with option(..., description=...)"
                )

    def problems(self) -> Iterator[str]:
        """Problems across options that the schema cannot see (override to add checks).

        Yield one message per problem, starting with the option it is about
        (``release: must not exceed margin (0.8 > 0.7)``); the validator reports it at
        the options' block, :meth:`from_options` raises it.
        """
        return iter(())

    @classmethod
    def fields(cls) -> list[OptionField]:
        """The declared options, in declaration order (a parent's first)."""
        return list(_fields(cls))

    @classmethod
    def json_schema(cls) -> dict[str, Any]:
        """The JSON Schema of these options: a fresh copy the caller may change."""
        return copy.deepcopy(_json_schema(cls))

    @classmethod
    def from_options(cls, options: Mapping[str, Any] | None = None) -> Self:
        """These settings from a mapping of options: checked, defaults filled, typed.

        :raises SettingsError: what the schema or :meth:`problems` refuses.
        """
        data = plain(dict(options or {}))
        found = _schema_problems(cls, data)
        if found:
            raise SettingsError(found)
        settings = cls._build(data)
        problems = [((), False, message) for message in settings.problems()]
        if problems:
            raise SettingsError(problems)
        return settings

    @classmethod
    def _build(cls, data: Mapping[str, Any]) -> Self:
        values = {}
        for f in _fields(cls):
            if f.key in data:
                values[f.name] = _convert(f.hint, data[f.key])
        return cls(**values)


dataclass(frozen=True, kw_only=True)(Settings)


# --------------------------------------------------------------------------- fields


@functools.cache
def _fields(cls: type[Settings]) -> tuple[OptionField, ...]:
    hints = typing.get_type_hints(cls)
    found = []
    for f in dataclasses.fields(cls):
        spec: Option = f.metadata[_META]
        if f.default is not MISSING:
            default, required = f.default, False
        elif f.default_factory is not MISSING:
            default, required = f.default_factory(), False
        else:
            default, required = None, True
        found.append(OptionField(f.name, spec.key or f.name, hints[f.name], spec, default,
                                 required))
    return tuple(found)


# --------------------------------------------------------------------------- schema


@functools.cache
def _json_schema(cls: type[Settings]) -> dict[str, Any]:
    properties = {f.key: _field_schema(f) for f in _fields(cls)}
    schema: dict[str, Any] = {
        "type": "object",
        "properties": properties,
        "additionalProperties": False,
    }
    required = [f.key for f in _fields(cls) if f.required]
    if required:
        schema["required"] = required
    schema.update(copy.deepcopy(dict(cls.schema_extra)))
    return schema


def _field_schema(f: OptionField) -> dict[str, Any]:
    schema = _type_schema(f.hint, f.spec)
    schema["description"] = f.spec.description
    if not f.required and f.default is not None:
        schema["default"] = plain(f.default)
    if f.spec.schema:
        schema.update(copy.deepcopy(dict(f.spec.schema)))
    return schema


def _type_schema(hint: Any, spec: Option) -> dict[str, Any]:
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if hint is Any:
        return {}
    if origin in (Union, types.UnionType):
        members = [a for a in args if a is not type(None)]
        if len(members) == 1:
            return _type_schema(members[0], spec)
        schemas = [_type_schema(m, spec) for m in members]
        plain = [s for s in schemas if isinstance(s.get("type"), str) and "enum" not in s]
        if len(plain) == len(schemas) and all(set(s) == {"type"} for s in schemas):
            return {"type": [s["type"] for s in schemas]}
        return {"oneOf": schemas}
    if origin is Literal:
        return {"enum": list(args)}
    if origin is tuple:
        return _array_schema(args, spec, hint)
    if origin is dict:
        value = args[1] if len(args) == 2 else Any
        schema = {"type": "object"}
        if value is not Any:
            schema["additionalProperties"] = _type_schema(value, spec)
        return schema
    if isinstance(hint, type) and issubclass(hint, Settings):
        return hint.json_schema()
    if hint in _SCALARS:
        return _scalar_schema(hint, spec)
    raise TypeError(f"an option cannot be of type {hint!r}")


def _scalar_schema(hint: type, spec: Option) -> dict[str, Any]:
    if spec.enum is not None and hint is not bool:
        return {"enum": list(spec.enum)}
    schema: dict[str, Any] = {"type": _SCALARS[hint]}
    if hint in (int, float):
        for attribute, keyword in _BOUNDS:
            value = getattr(spec, attribute)
            if value is not None:
                schema[keyword] = value
    elif hint is str:
        if spec.min_length is not None:
            schema["minLength"] = spec.min_length
        if spec.pattern is not None:
            schema["pattern"] = spec.pattern
    return schema


def _array_schema(args: tuple[Any, ...], spec: Option, hint: Any) -> dict[str, Any]:
    fixed = not (len(args) == 2 and args[1] is Ellipsis)
    item = args[0]
    if fixed and any(a != item for a in args):
        raise TypeError(f"an option's tuple holds one type of item, not {hint!r}")
    schema: dict[str, Any] = {"type": "array", "items": _type_schema(item, spec)}
    low = len(args) if fixed else spec.min_items
    high = len(args) if fixed else spec.max_items
    if low is not None:
        schema["minItems"] = low
    if high is not None:
        schema["maxItems"] = high
    return schema


# --------------------------------------------------------------------------- values


def _schema_problems(cls: type[Settings], data: dict[str, Any]) -> list[tuple[KeyPath, bool, str]]:
    validator = _validator(cls)
    errors = sorted(validator.iter_errors(data), key=lambda e: list(map(str, e.absolute_path)))
    if not errors:
        return []
    from reachflow.workcell.schema_errors import describe_error

    found: list[tuple[KeyPath, bool, str]] = []
    for error in errors:
        found.extend(describe_error(error))
    return list(dict.fromkeys(found))


@functools.cache
def _validator(cls: type[Settings]) -> Any:
    from jsonschema import Draft202012Validator

    return Draft202012Validator(_json_schema(cls))


def plain(value: Any) -> Any:
    """JSON-shaped data: tuples as lists, settings as mappings (what a YAML file gives)."""
    if isinstance(value, Settings):
        return {f.key: plain(getattr(value, f.name)) for f in _fields(type(value))}
    if isinstance(value, Mapping):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    return value


def nested_settings(hint: Any) -> Iterator[type[Settings]]:
    """The :class:`Settings` an option's annotation holds (``Camera | None``: ``Camera``)."""
    if isinstance(hint, type) and issubclass(hint, Settings):
        yield hint
    for arg in typing.get_args(hint):
        yield from nested_settings(arg)


def _convert(hint: Any, value: Any) -> Any:
    """A checked JSON value as the annotation's Python type."""
    if value is None:
        return None
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin in (Union, types.UnionType):
        members = [a for a in args if a is not type(None)]
        for member in members:
            if _fits(member, value):
                return _convert(member, value)
        return value
    if origin is tuple:
        fixed = not (len(args) == 2 and args[1] is Ellipsis)
        return tuple(_convert(args[i] if fixed else args[0], v) for i, v in enumerate(value))
    if origin is dict:
        item = args[1] if len(args) == 2 else Any
        return {k: _convert(item, v) for k, v in value.items()}
    if isinstance(hint, type) and issubclass(hint, Settings):
        return hint._build(value)
    if hint is float:
        return float(value)
    if hint is int:
        return int(value)
    return value


def _fits(hint: Any, value: Any) -> bool:
    origin = typing.get_origin(hint)
    if origin is tuple:
        return isinstance(value, list | tuple)
    if origin is dict or (isinstance(hint, type) and issubclass(hint, Settings)):
        return isinstance(value, Mapping)
    if origin is Literal:
        return value in typing.get_args(hint)
    if hint is bool:
        return isinstance(value, bool)
    if hint in (int, float):
        return isinstance(value, int | float) and not isinstance(value, bool)
    if hint is str:
        return isinstance(value, str)
    return True
