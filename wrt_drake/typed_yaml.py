"""Strict loading of YAML documents into typed dataclasses.

``load_dataclass(Schema, data, where="scenario.yaml")`` walks the dataclass fields recursively and checks every
value against its annotation. An unknown key, a missing required key or a value of the wrong type raises
:class:`ConfigError` whose message names the document and the key path, e.g.
``scenario.yaml: plant.time_step: expected a number, got 'fast'``; an unknown key is answered with the
closest known one (``did you mean 'robot'?``) and the keys allowed there.

Annotations understood: ``bool``, ``int``, ``float`` (an int is accepted and converted; NaN and infinities
are refused: ``plant.time_step: must be finite, got nan``; write ``null`` where a field allows none), ``str``, ``Path``,
``Any``, ``list[T]``, ``tuple[T, ...]``, fixed ``tuple[A, B, C]`` (e.g. :data:`Vec3`), ``dict[K, V]``,
``Literal[...]``, ``X | None`` and other unions, nested dataclasses, and ``Annotated[T, ...]``:

* A **union of dataclasses** that all declare a ``Literal`` field of the same name (e.g. ``kind``) is a
  tagged union: that key of the mapping picks the dataclass, so each variant has its own required and
  allowed keys (``pieces[1].radius_m: unknown key`` for a box). Other unions try each option in turn and
  report the error of the option whose shape matched (``expected a list or a number`` if none did).
* ``Annotated[T, item, ...]`` loads ``T``, then applies the items in order: a callable is a **check**
  (``fn(value)`` returns an error string or None), a :class:`Transform` replaces the value by
  ``fn(value)``. Checks on the items of a tuple or list name the item: ``size_m[1]: must be > 0, got 0.0``.
  Ready-made: :data:`FiniteFloat`, :data:`PositiveFloat`, :data:`NonNegativeFloat`, :data:`Vec3`,
  :data:`PositiveVec3`, :data:`Text` (stripped, non-empty); checks :func:`finite`, :func:`positive`,
  :func:`non_negative`, :func:`within`, :func:`non_empty`.

Field metadata (``dataclasses.field(metadata={...})``):

* ``"check": fn`` -- a range check as above, applied to the loaded value;
* ``"choices": (...)`` -- the allowed values;
* ``"inline": True`` -- a dataclass-typed field whose keys sit directly in the enclosing mapping (a
  ``Pose`` field read from sibling keys ``xyz_m`` and ``rpy_deg``); the field's default is used when none
  of its keys is given;
* ``"load_as": T`` -- read the YAML value as ``T`` instead of the field's annotation (typically
  ``Annotated[..., Transform(...)]`` converting a file-side schema to the in-memory type);
* ``"yaml": False`` -- not a key of the document (e.g. the source path, filled in by the caller).

``Path`` values are taken as written, unless ``load_dataclass`` is given ``base_dir``: then ``~`` is
expanded and a relative path is resolved against ``base_dir`` (the folder of the file being read).
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import types
import typing
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, TypeVar

import yaml

T = TypeVar("T")


class ConfigError(ValueError):
    """A configuration document has an unknown key, a missing key or a bad value."""


class _WrongType(ConfigError):
    """The value at ``path`` is not of the expected kind at all (lets a union pick the option that fits)."""

    def __init__(self, path: str, expected: str, value: Any):
        super().__init__(f"{path}: expected {expected}, got {_show(value)}")
        self.path, self.expected, self.value = path, expected, value


@dataclass(frozen=True)
class Transform:
    """An ``Annotated`` item replacing the loaded value by ``fn(value)`` (after the items before it)."""

    fn: Callable[[Any], Any]


def _show(value: Any) -> str:
    """A value as it reads in a message: paths as strings, tuples as (YAML) lists."""
    if isinstance(value, Path):
        return repr(str(value))
    return repr(list(value)) if isinstance(value, tuple) else repr(value)


def _join(path: str, key: Any) -> str:
    return f"{path}.{key}" if path else str(key)


def _type_name(tp: Any) -> str:
    return getattr(tp, "__name__", str(tp))


def _hints(schema: type) -> dict[str, Any]:
    return typing.get_type_hints(schema, include_extras=True)


def _yaml_fields(schema: type) -> dict[str, dataclasses.Field]:
    """The fields of ``schema`` read from a document (init fields not marked ``yaml: False``)."""
    return {f.name: f for f in dataclasses.fields(schema) if f.init and f.metadata.get("yaml", True)}


def _strip_annotated(tp: Any) -> Any:
    while typing.get_origin(tp) is Annotated:
        tp = typing.get_args(tp)[0]
    return tp


def _known_keys(schema: type) -> list[str]:
    """The keys a mapping for ``schema`` may hold, with inline fields' keys in place of the field."""
    hints = _hints(schema)
    keys: list[str] = []
    for name, f in _yaml_fields(schema).items():
        if f.metadata.get("inline"):
            keys.extend(_known_keys(_strip_annotated(hints[name])))
        else:
            keys.append(name)
    return keys


def _apply(extras: tuple, value: Any, path: str) -> Any:
    """Run the checks and transforms of an ``Annotated`` (or a field's ``check``) on ``value``."""
    for extra in extras:
        if isinstance(extra, Transform):
            value = extra.fn(value)
        elif callable(extra) and value is not None:
            problem = extra(value)
            if problem:
                raise ConfigError(f"{path}: {problem}, got {_show(value)}")
    return value


def _tag_field(options: list) -> str | None:
    """The key that tells the dataclasses of a tagged union apart (a Literal field all of them have)."""
    if len(options) < 2 or not all(dataclasses.is_dataclass(o) for o in options):
        return None
    first = _yaml_fields(options[0])
    for name in first:
        if all(name in _yaml_fields(o) and typing.get_origin(_strip_annotated(_hints(o)[name])) is typing.Literal
               for o in options):
            return name
    return None


def _convert_union(args: tuple, value: Any, path: str, base: Path | None) -> Any:
    if value is None and type(None) in args:
        return None
    options = [a for a in args if a is not type(None)]
    tag = _tag_field(options)
    if tag is not None:
        if not isinstance(value, dict):
            raise _WrongType(path, "a mapping of keys to values", value)
        tag_path = _join(path, tag)
        if tag not in value:
            raise ConfigError(f"{tag_path}: required key is missing")
        by_tag = {v: o for o in options for v in typing.get_args(_strip_annotated(_hints(o)[tag]))}
        if value[tag] not in by_tag:
            raise ConfigError(f"{tag_path}: must be one of {', '.join(map(repr, by_tag))}, got {value[tag]!r}")
        return _load(by_tag[value[tag]], value, path, base)
    mismatches: list[_WrongType] = []
    problems: list[ConfigError] = []
    for option in options:
        try:
            return _convert(option, value, path, base)
        except _WrongType as error:
            (mismatches if error.path == path else problems).append(error)
        except ConfigError as error:  # the option's shape fitted; its value is wrong
            problems.append(error)
    if problems:
        raise problems[0]
    if not mismatches:
        raise ConfigError(f"{path}: bad value {_show(value)}")
    raise _WrongType(path, " or ".join(dict.fromkeys(m.expected for m in mismatches)), value)


def _convert(tp: Any, value: Any, path: str, base: Path | None = None) -> Any:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin is Annotated:
        return _apply(tp.__metadata__, _convert(args[0], value, path, base), path)
    if origin in (typing.Union, types.UnionType):
        return _convert_union(args, value, path, base)
    if origin is typing.Literal:
        if value not in args:
            raise ConfigError(f"{path}: must be one of {', '.join(map(repr, args))}, got {value!r}")
        return value
    if origin in (list, tuple):
        if not isinstance(value, (list, tuple)):
            raise _WrongType(path, "a list", value)
        if origin is tuple and args and args[-1] is not Ellipsis:
            if len(value) != len(args):
                raise ConfigError(f"{path}: expected a list of {len(args)} values, got {_show(value)}")
            return tuple(_convert(a, v, f"{path}[{i}]", base) for i, (a, v) in enumerate(zip(args, value)))
        item_type = args[0] if args else Any
        items = [_convert(item_type, v, f"{path}[{i}]", base) for i, v in enumerate(value)]
        return tuple(items) if origin is tuple else items
    if origin is dict:
        if not isinstance(value, dict):
            raise _WrongType(path, "a mapping", value)
        key_type, value_type = args if args else (Any, Any)
        return {_convert(key_type, k, path, base): _convert(value_type, v, f"{path}.{k}", base)
                for k, v in value.items()}
    if dataclasses.is_dataclass(tp):
        return _load(tp, value, path, base)
    if tp is Any:
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise _WrongType(path, "true or false", value)
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise _WrongType(path, "a number", value)
        if not math.isfinite(value):   # YAML's .nan, .inf, or an overflowing 1e999
            raise ConfigError(f"{path}: must be finite, got {_show(value)}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise _WrongType(path, "an integer", value)
        return value
    if tp is str:
        if not isinstance(value, str):
            raise _WrongType(path, "a string", value)
        return value
    if tp is Path:
        if not isinstance(value, (str, Path)):
            raise _WrongType(path, "a file path", value)
        if base is None:
            return Path(value)
        file = Path(value).expanduser()
        return (file if file.is_absolute() else base / file).resolve()
    raise ConfigError(f"{path}: unsupported field type {_type_name(tp)}")


def _load(schema: type[T], data: Any, path: str, base: Path | None = None) -> T:
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise _WrongType(path, "a mapping of keys to values", data)
    hints = _hints(schema)
    fields = _yaml_fields(schema)
    known = _known_keys(schema)
    unknown = sorted((k for k in data if k not in known), key=str)
    if unknown:
        close = difflib.get_close_matches(str(unknown[0]), known, n=1)
        hint = f"did you mean {close[0]!r}? " if close else ""
        raise ConfigError(f"{_join(path, unknown[0])}: unknown key ({hint}known keys here: {', '.join(sorted(known))})")
    kwargs = {}
    for name, field in fields.items():
        has_default = field.default is not dataclasses.MISSING or field.default_factory is not dataclasses.MISSING
        if field.metadata.get("inline"):
            sub_schema = _strip_annotated(hints[name])
            sub = {k: data[k] for k in _known_keys(sub_schema) if k in data}
            if not sub and has_default:
                continue
            key_path, value = path, _convert(hints[name], sub, path, base)
        else:
            key_path = _join(path, name)
            if name not in data:
                if not has_default:
                    raise ConfigError(f"{key_path}: required key is missing")
                continue
            value = _convert(field.metadata.get("load_as", hints[name]), data[name], key_path, base)
        choices = field.metadata.get("choices")
        if choices is not None and value not in choices:
            raise ConfigError(f"{key_path}: must be one of {', '.join(map(str, choices))}, got {value!r}")
        kwargs[name] = _apply((field.metadata.get("check"),) if "check" in field.metadata else (), value, key_path)
    return schema(**kwargs)


def load_dataclass(schema: type[T], data: Any, where: str = "", *, base_dir: Path | str | None = None) -> T:
    """Build ``schema`` from parsed YAML ``data``; errors are prefixed with ``where`` (e.g. a file name).

    With ``base_dir``, relative ``Path`` values are resolved against it (see the module docstring)."""
    try:
        return _load(schema, data, "", None if base_dir is None else Path(base_dir))
    except ConfigError as error:
        message = str(error).removeprefix(": ")  # a problem with the whole document has no key path
        raise ConfigError(f"{where}: {message}" if where else message) from None


def load_yaml_file(schema: type[T], path: Path | str) -> T:
    """Read a YAML file and build ``schema`` from it, naming the file in every error."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: no such file")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as error:
        raise ConfigError(f"{path.name}: not valid YAML: {error}") from None
    return load_dataclass(schema, data, where=path.name)


# ----------------------------------------------------------------------------------------------
# Checks (for ``Annotated[...]`` items and ``metadata={"check": ...}``): each returns an error or None.


def positive(value: float) -> str | None:
    """Field check: strictly positive."""
    return None if value > 0 else "must be > 0"


def non_negative(value: float) -> str | None:
    """Field check: zero or more."""
    return None if value >= 0 else "must be >= 0"


def finite(value: float) -> str | None:
    """Field check: not infinite and not NaN."""
    return None if math.isfinite(value) else "must be finite"


def within(lo: float, hi: float) -> Callable[[float], str | None]:
    """Field check factory: ``lo <= value <= hi``."""
    def check(value: float) -> str | None:
        return None if lo <= value <= hi else f"must be within [{lo:g}, {hi:g}]"
    return check


def non_empty(value: Any) -> str | None:
    """Field check: a non-empty string or list."""
    if isinstance(value, str):
        return None if value else "must be a non-empty string"
    return None if len(value) else "must be a non-empty list"


#: A finite number (int accepted, stored as float).
FiniteFloat = Annotated[float, finite]
#: A finite number > 0.
PositiveFloat = Annotated[float, finite, positive]
#: A finite number >= 0.
NonNegativeFloat = Annotated[float, finite, non_negative]
#: Three finite numbers, e.g. a position or roll-pitch-yaw angles.
Vec3 = tuple[FiniteFloat, FiniteFloat, FiniteFloat]
#: Three finite numbers > 0, e.g. box extents.
PositiveVec3 = tuple[PositiveFloat, PositiveFloat, PositiveFloat]
#: A string with surrounding white space removed, which must not be empty.
Text = Annotated[str, Transform(str.strip), non_empty]
