"""TOML into frozen dataclasses, with every key checked (shared by both boards' configs and the
simulator's scenario files; it lives here because ``protocol`` is the one package every process
imports, and it needs only the standard library).

A config class is a frozen dataclass whose fields carry their unit in the name (``speed_mps``) and
optionally ``metadata={"min": ..., "max": ..., "min_exclusive": bool, "choices": (...)}``. Nested
dataclass fields are TOML tables. Unknown keys, wrong types and out-of-range values raise
:class:`ConfigError` with ``"{source}: {dotted.key}: {problem}"``, so a typo never passes silently.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import types
import typing
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    # mypy reads this branch for python_version 3.10 whatever runs it, and tomli is installed
    # only on 3.10: missing under a newer interpreter, found (and the ignore unused) on 3.10.
    import tomli as tomllib  # type: ignore[import-not-found, unused-ignore]

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

T = TypeVar("T", bound="DataclassInstance")


class ConfigError(ValueError):
    """A config or scenario file that cannot be used; the message names the file and the key."""


def read_toml(path: str | Path) -> dict[str, Any]:
    """Parse a TOML file; a missing file or a syntax error becomes a ConfigError naming it."""
    source = str(path)
    try:
        with open(path, "rb") as handle:
            return tomllib.load(handle)
    except FileNotFoundError:
        raise ConfigError(f"{source}: no such file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{source}: not valid TOML ({exc})") from None
    except OSError as exc:
        raise ConfigError(f"{source}: cannot read ({exc.strerror})") from None


def _convert(value: Any, kind: Any, where: str) -> Any:
    origin = typing.get_origin(kind)
    if origin in (typing.Union, types.UnionType):
        options = [k for k in typing.get_args(kind) if k is not type(None)]
        if value is None:
            return None
        return _convert(value, options[0], where)
    if dataclasses.is_dataclass(kind):
        if not isinstance(value, dict):
            raise ConfigError(f"{where}: expected a table, got {value!r}")
        return value  # built by the caller, which knows the source
    if origin is tuple:
        if not isinstance(value, list):
            raise ConfigError(f"{where}: expected an array, got {value!r}")
        args = typing.get_args(kind)
        item_kind = args[0]
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(v, item_kind, f"{where}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConfigError(f"{where}: expected {len(args)} values, got {len(value)}")
        pairs = enumerate(zip(value, args, strict=True))
        return tuple(_convert(v, k, f"{where}[{i}]") for i, (v, k) in pairs)
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where}: expected a number, got {value!r}")
        if not math.isfinite(value):
            raise ConfigError(f"{where}: expected a finite number, got {value!r}")
        return float(value)
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: expected an integer, got {value!r}")
        return value
    if kind is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true or false, got {value!r}")
        return value
    if kind is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string, got {value!r}")
        return value
    raise TypeError(f"{where}: unsupported config field type {kind!r}")


def _check_range(value: Any, meta: typing.Mapping[str, Any], where: str) -> None:
    if value is None:
        return
    choices = meta.get("choices")
    if choices is not None and value not in choices:
        raise ConfigError(f"{where}: expected one of {', '.join(map(str, choices))}, got {value!r}")
    low, high = meta.get("min"), meta.get("max")
    items = value if isinstance(value, tuple) else (value,)
    for item in items:
        if not isinstance(item, (int, float)) or isinstance(item, bool):
            continue
        if low is not None:
            if meta.get("min_exclusive") and item <= low:
                raise ConfigError(f"{where}: must be > {low}, got {item}")
            if item < low:
                raise ConfigError(f"{where}: must be >= {low}, got {item}")
        if high is not None and item > high:
            raise ConfigError(f"{where}: must be <= {high}, got {item}")


def build(cls: type[T], table: dict[str, Any], source: str, prefix: str = "") -> T:
    """Build the frozen dataclass ``cls`` from a TOML table, checking every key.

    ``source`` names the file in error messages; ``prefix`` is the dotted path of ``table``.
    Missing keys take the field default; a field with no default is required.
    """
    if not isinstance(table, dict):
        raise ConfigError(f"{source}: {prefix or 'top level'}: expected a table")
    hints = typing.get_type_hints(cls)
    known = {f.name: f for f in dataclasses.fields(cls)}
    for key in table:
        if key not in known:
            where = f"{prefix}.{key}" if prefix else key
            raise ConfigError(f"{source}: {where}: unknown key")
    values: dict[str, Any] = {}
    for name, spec in known.items():
        where = f"{prefix}.{name}" if prefix else name
        kind = hints[name]
        if name not in table:
            if spec.default is dataclasses.MISSING and spec.default_factory is dataclasses.MISSING:
                raise ConfigError(f"{source}: {where}: missing")
            continue
        value = _convert(table[name], kind, f"{source}: {where}")
        if isinstance(kind, type) and dataclasses.is_dataclass(kind) and value is not None:
            value = build(kind, value, source, where)
        _check_range(value, spec.metadata, f"{source}: {where}")
        values[name] = value
    try:
        return cls(**values)
    except ConfigError:
        raise
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{source}: {prefix or 'top level'}: {exc}") from None


def load(cls: type[T], path: str | Path, section: str | None = None) -> T:
    """Read ``path`` and build ``cls`` from it (or from its ``[section]`` table)."""
    table = read_toml(path)
    if section is not None:
        unknown = sorted(k for k in table if k != section)
        if unknown:
            raise ConfigError(f"{path}: {unknown[0]}: unknown key")
        table = table.get(section, {})
    return build(cls, table, str(path), section or "")


def field(default: Any = dataclasses.MISSING, **meta: Any) -> Any:
    """A dataclass field with range metadata: ``field(15.0, min=0.0, doc="...")``."""
    if isinstance(default, (list, dict, set)):
        raise TypeError("use a tuple or a dataclass for a mutable default")
    if dataclasses.is_dataclass(default) and not isinstance(default, type):
        return dataclasses.field(default_factory=lambda: default, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)
