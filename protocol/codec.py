"""Encode and decode protocol v1 frames: one msgpack map per ZeroMQ frame.

``decode`` validates every field and raises :class:`ProtocolError` (and nothing else) naming the
field at fault. ``encode`` runs the same validation on what it is about to send, so a frame that
``encode`` produces always decodes. Range and bearing arrays travel as little-endian float32
``bin`` fields, never as msgpack lists.
"""

from __future__ import annotations

import array
import bisect
import math
import sys
from collections.abc import Callable
from dataclasses import MISSING, fields
from typing import Any

import msgpack

from protocol.messages import (
    ERROR_CODES,
    MAX_FRAME_BYTES,
    MODES,
    PROTOCOL_VERSION,
    TYPE_NAMES,
    UNKNOWN_RANGE_M,
    Decide,
    Error,
    Heading,
    Heartbeat,
    Hello,
    Message,
    Ranges,
    Welcome,
    no_echo_m,
)

_BIG_ENDIAN = sys.byteorder == "big"
_MAX_STR = 1024
_MAX_PARAMS = 64


class ProtocolError(ValueError):
    """A frame that is not valid protocol v1.

    ``code`` is the ERROR code to answer with, ``seq`` the offending frame's seq when it could be
    read (so the reply can name it), ``field`` the dotted field name at fault.
    """

    def __init__(
        self, message: str, *, code: str = "bad_frame", seq: int | None = None, field: str = ""
    ) -> None:
        super().__init__(message)
        self.message = message
        self.code = code
        self.seq = seq
        self.field = field


class _FieldError(Exception):
    """Raised by a field check with the problem; the caller adds the field's name."""


# --- field checks: each returns the decoded value or raises _FieldError -------------------------


def _describe(value: object) -> str:
    if isinstance(value, (bytes, bytearray)):
        return f"{len(value)} bytes"
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _uint32(value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise _FieldError(f"expected an unsigned 32-bit integer, got {_describe(value)}")
    if not 0 <= value < 2**32:
        raise _FieldError(f"expected an unsigned 32-bit integer, got {value}")
    return value


def _uint64(value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise _FieldError(f"expected an unsigned 64-bit integer, got {_describe(value)}")
    if not 0 <= value < 2**64:
        raise _FieldError(f"expected an unsigned 64-bit integer, got {value}")
    return value


def _count(value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise _FieldError(f"expected a positive integer, got {_describe(value)}")
    if not 1 <= value <= 3600:
        raise _FieldError(f"expected a positive integer up to 3600, got {value}")
    return value


def _finite(value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _FieldError(f"expected a finite number, got {_describe(value)}")
    number = float(value)
    if not math.isfinite(number):
        raise _FieldError(f"expected a finite number, got {number}")
    return number


def _non_negative(value: object) -> float:
    number = _finite(value)
    if number < 0.0:
        raise _FieldError(f"expected a number >= 0, got {number}")
    return number


def _positive(value: object) -> float:
    number = _finite(value)
    if number <= 0.0:
        raise _FieldError(f"expected a number > 0, got {number}")
    return number


MAX_COORDINATE_M = 1e7
"""World coordinates beyond +-10,000 km are no survey: refused, so no grid index can overflow."""


def _coordinate(value: object) -> float:
    number = _finite(value)
    if abs(number) > MAX_COORDINATE_M:
        raise _FieldError(f"expected metres within +-{MAX_COORDINATE_M:g}, got {number}")
    return number


def _yaw_rate(value: object) -> float:
    number = _finite(value)
    if not 0.01 <= number <= 3600.0:
        raise _FieldError(f"expected degrees per second in [0.01, 3600], got {number}")
    return number


def _angle(value: object) -> float:
    number = _finite(value)
    if not 0.0 <= number < 360.0:
        raise _FieldError(f"expected degrees in [0, 360), got {number}")
    return number


def _text(value: object) -> str:
    if not isinstance(value, str):
        raise _FieldError(f"expected a string, got {_describe(value)}")
    if len(value) > _MAX_STR:
        raise _FieldError(f"expected at most {_MAX_STR} characters, got {len(value)}")
    return value


def _flag(value: object) -> bool:
    if not isinstance(value, bool):
        raise _FieldError(f"expected true or false, got {_describe(value)}")
    return value


def _float32s(value: object) -> array.array:
    if not isinstance(value, (bytes, bytearray)):
        raise _FieldError(f"expected little-endian float32 bytes, got {_describe(value)}")
    if len(value) % 4:
        raise _FieldError(f"expected a multiple of 4 bytes (float32), got {len(value)}")
    out = array.array("f")
    out.frombytes(value)
    if _BIG_ENDIAN:
        out.byteswap()
    return out


MAX_FENCE_POLYGONS = 65
"""The survey area and up to 64 no-go zones."""


def _polygons(value: object) -> tuple[array.array, ...]:
    if not isinstance(value, (list, tuple)):
        raise _FieldError(f"expected a list of float32 x, y polygons, got {_describe(value)}")
    if not 1 <= len(value) <= MAX_FENCE_POLYGONS:
        raise _FieldError(f"expected 1 to {MAX_FENCE_POLYGONS} polygons, got {len(value)}")
    out = []
    for k, item in enumerate(value):
        try:
            points = _float32s(item)
        except _FieldError as exc:
            raise _FieldError(f"[{k}]: {exc}") from None
        if len(points) % 2 or len(points) < 6:
            raise _FieldError(f"[{k}]: expected at least 3 x, y pairs, got {len(points)} values")
        for v in points:
            if not math.isfinite(v) or abs(v) > MAX_COORDINATE_M:
                raise _FieldError(f"[{k}]: expected finite metres within +-1e+07, got {v}")
        out.append(points)
    return tuple(out)


def _bytes(value: object) -> bytes:
    if not isinstance(value, (bytes, bytearray)):
        raise _FieldError(f"expected bytes, got {_describe(value)}")
    return bytes(value)


def _mode(value: object) -> str:
    if value not in MODES:
        raise _FieldError(f"expected one of {', '.join(MODES)}, got {_describe(value)}")
    return str(value)


def _code(value: object) -> str:
    if value not in ERROR_CODES:
        raise _FieldError(f"expected one of {', '.join(ERROR_CODES)}, got {_describe(value)}")
    return str(value)


def _params(value: object) -> dict[str, float]:
    if not isinstance(value, dict):
        raise _FieldError(f"expected a map of names to numbers, got {_describe(value)}")
    if len(value) > _MAX_PARAMS:
        raise _FieldError(f"expected at most {_MAX_PARAMS} entries, got {len(value)}")
    out: dict[str, float] = {}
    for key, item in value.items():
        if not isinstance(key, str):
            raise _FieldError(f"expected string keys, got {_describe(key)}")
        try:
            out[key] = _finite(item)
        except _FieldError as exc:
            raise _FieldError(f"{key}: {exc}") from None
    return out


def _optional(check: Callable[[object], Any]) -> Callable[[object], Any]:
    def optional(value: object) -> Any:
        return None if value is None else check(value)

    return optional


_Check = Callable[[object], Any]

_SCHEMAS: dict[type, dict[str, _Check]] = {
    Hello: {
        "client": _text,
        "vehicle_radius_m": _positive,
        "safety_distance_m": _non_negative,
        "sonar_max_range_m": _positive,
        "sectors": _count,
        "max_yaw_rate_dps": _yaw_rate,
        "fence_margin_m": _optional(_non_negative),
        "fence_m": _optional(_polygons),
    },
    Welcome: {"answers": _uint32, "params": _params},
    Ranges: {
        "x_m": _coordinate,
        "y_m": _coordinate,
        "heading_deg": _angle,
        "max_range_m": _positive,
        "bearings_deg": _float32s,
        "ranges_m": _float32s,
    },
    Decide: {
        "x_m": _coordinate,
        "y_m": _coordinate,
        "heading_deg": _angle,
        "target_x_m": _coordinate,
        "target_y_m": _coordinate,
        "speed_mps": _non_negative,
        "histograms": _flag,
    },
    Heading: {
        "answers": _uint32,
        "heading_deg": _optional(_angle),
        "mode": _mode,
        "compute_us": _non_negative,
        "primary": _optional(_float32s),
        "binary": _optional(_bytes),
        "masked": _optional(_bytes),
    },
    Heartbeat: {},
    Error: {"answers": _optional(_uint32), "code": _code, "message": _text},
}

_BY_NAME: dict[str, type] = {name: cls for cls, name in TYPE_NAMES.items()}
_OPTIONAL: dict[type, frozenset[str]] = {
    cls: frozenset(f.name for f in fields(cls) if f.default is not MISSING) for cls in _SCHEMAS
}
_COMMON = ("v", "t", "seq", "stamp_ns")


# --- cross-field checks ---------------------------------------------------------------------------


def _first_bad(values: array.array, ok: Callable[[float], bool]) -> tuple[int, float]:
    for index, item in enumerate(values):
        if not ok(item):
            return index, item
    raise AssertionError("unreachable: a bad value was detected but not found")


def _check_bearings(bearings: array.array) -> None:
    # sum() flags NaN/inf and one sort gives min and max, all at C speed (min()/max() on an
    # array.array are slower than sorting it): this runs on every RANGES B2 receives.
    if not bearings:
        return
    ordered = sorted(bearings) if math.isfinite(sum(bearings)) else None
    if ordered is None or ordered[0] < 0.0 or ordered[-1] >= 360.0:
        index, bad = _first_bad(bearings, lambda b: math.isfinite(b) and 0.0 <= b < 360.0)
        raise _FieldError(f"[{index}]: expected degrees in [0, 360), got {bad}")


def _check_ranges(ranges: array.array, max_range_m: float) -> None:
    if not ranges:
        return
    no_echo = float32_value(no_echo_m(max_range_m))
    if math.isfinite(sum(ranges)):
        # One sort, then only binary searches: everything beyond the maximum must be exactly
        # the no-echo or the unknown value.
        ordered = sorted(ranges)
        beyond = len(ordered) - bisect.bisect_right(ordered, max_range_m)
        specials = sum(
            bisect.bisect_right(ordered, value) - bisect.bisect_left(ordered, value)
            for value in {no_echo, UNKNOWN_RANGE_M}
        )
        if ordered[0] >= 0.0 and beyond == specials:
            return

    def ok(r: float) -> bool:
        return (math.isfinite(r) and 0.0 <= r <= max_range_m) or r in (no_echo, UNKNOWN_RANGE_M)

    index, bad = _first_bad(ranges, ok)
    raise _FieldError(
        f"[{index}]: expected metres in [0, {max_range_m:g}], {no_echo:g} (no echo) or "
        f"{UNKNOWN_RANGE_M:g} (unknown), got {bad}"
    )


def float32_value(value: float) -> float:
    """``value`` rounded to float32, as it reads back from a wire array."""
    return array.array("f", [value])[0]


def _cross_check(name: str, cls: type, values: dict[str, Any]) -> None:
    if cls is Ranges:
        bearings, ranges = values["bearings_deg"], values["ranges_m"]
        if len(bearings) != len(ranges):
            raise ProtocolError(
                f"{name}.ranges_m: {len(ranges)} ranges for {len(bearings)} bearings",
                seq=values["seq"],
                field=f"{name}.ranges_m",
            )
        for field_name, check in (
            ("bearings_deg", lambda: _check_bearings(bearings)),
            ("ranges_m", lambda: _check_ranges(ranges, values["max_range_m"])),
        ):
            try:
                check()
            except _FieldError as exc:
                raise ProtocolError(
                    f"{name}.{field_name}{exc}", seq=values["seq"], field=f"{name}.{field_name}"
                ) from None
    elif cls is Hello and (values.get("fence_m") is None) != (
        values.get("fence_margin_m") is None
    ):
        raise ProtocolError(
            f"{name}.fence_m: fence_m and fence_margin_m come together",
            seq=values["seq"],
            field=f"{name}.fence_m",
        )
    elif cls is Heading:
        blocked = values["mode"] == "blocked"
        if blocked != (values["heading_deg"] is None):
            raise ProtocolError(
                f"{name}.heading_deg: must be nil exactly when mode is blocked",
                seq=values["seq"],
                field=f"{name}.heading_deg",
            )
        lengths = {
            key: len(values[key])
            for key in ("primary", "binary", "masked")
            if values.get(key) is not None
        }
        if len(set(lengths.values())) > 1:
            raise ProtocolError(
                f"{name}.masked: histogram lengths differ ({lengths})",
                seq=values["seq"],
                field=f"{name}.masked",
            )


# --- public API -----------------------------------------------------------------------------------


def _validate(raw: dict[Any, Any]) -> Message:
    """Turn a decoded msgpack map into a message, or raise ProtocolError naming the field."""
    seq = raw.get("seq")
    seq = seq if isinstance(seq, int) and not isinstance(seq, bool) and 0 <= seq < 2**32 else None
    if "v" not in raw:
        raise ProtocolError("v: missing", seq=seq, field="v")
    version = raw["v"]
    if isinstance(version, bool) or not isinstance(version, int):
        raise ProtocolError(
            f"v: expected an integer protocol version, got {_describe(version)}",
            seq=seq,
            field="v",
        )
    if version != PROTOCOL_VERSION:
        raise ProtocolError(
            f"v: protocol version {version}, this side speaks {PROTOCOL_VERSION}",
            code="bad_version",
            seq=seq,
            field="v",
        )
    if "t" not in raw:
        raise ProtocolError("t: missing", seq=seq, field="t")
    name = raw["t"]
    cls = _BY_NAME.get(name) if isinstance(name, str) else None
    if cls is None:
        raise ProtocolError(f"t: unknown message type {_describe(name)}", seq=seq, field="t")
    schema = _SCHEMAS[cls]
    unknown = sorted(str(k) for k in raw if k not in schema and k not in _COMMON)
    if unknown:
        raise ProtocolError(f"{name}: unknown field {unknown[0]!r}", seq=seq, field=name)
    values: dict[str, Any] = {}
    checks: list[tuple[str, _Check]] = [("seq", _uint32), ("stamp_ns", _uint64)]
    checks.extend(schema.items())
    for key, check in checks:
        if key not in raw:
            if key in _OPTIONAL[cls]:
                continue
            raise ProtocolError(f"{name}.{key}: missing", seq=seq, field=f"{name}.{key}")
        try:
            values[key] = check(raw[key])
        except _FieldError as exc:
            raise ProtocolError(f"{name}.{key}: {exc}", seq=seq, field=f"{name}.{key}") from None
    _cross_check(name, cls, values)
    return cls(**values)


def _wire_value(value: Any) -> Any:
    if isinstance(value, tuple):
        return [_wire_value(item) for item in value]
    if isinstance(value, array.array):
        if _BIG_ENDIAN:
            value = array.array(value.typecode, value)
            value.byteswap()
        return value.tobytes()
    return value


def encode(message: Message) -> bytes:
    """Encode a message as one msgpack map. Raises ProtocolError if any field is invalid."""
    name = TYPE_NAMES.get(type(message))
    if name is None:
        raise ProtocolError(f"t: cannot encode {type(message).__name__}, not a protocol message")
    raw: dict[str, Any] = {"v": PROTOCOL_VERSION, "t": name}
    optional = _OPTIONAL[type(message)]
    for f in fields(message):
        value = getattr(message, f.name)
        if value is None and f.name in optional:
            continue
        raw[f.name] = _wire_value(value)
    _validate(raw)
    frame = msgpack.packb(raw, use_bin_type=True)
    if len(frame) > MAX_FRAME_BYTES:
        raise ProtocolError(
            f"frame: {len(frame)} bytes, over the {MAX_FRAME_BYTES}-byte limit",
            seq=getattr(message, "seq", None),
        )
    return frame


def decode(frame: bytes | bytearray | memoryview) -> Message:
    """Decode and validate one frame. Raises ProtocolError, and nothing else, on any bad frame."""
    if not isinstance(frame, (bytes, bytearray, memoryview)):
        raise ProtocolError(f"frame: expected bytes, got {type(frame).__name__}")
    size = len(frame)
    if size > MAX_FRAME_BYTES:
        raise ProtocolError(f"frame: {size} bytes, over the {MAX_FRAME_BYTES}-byte limit")
    try:
        # Limits make a hostile length prefix fail before anything is allocated for it.
        raw = msgpack.unpackb(
            frame,
            raw=False,
            use_list=True,
            strict_map_key=True,
            max_str_len=MAX_FRAME_BYTES,
            max_bin_len=MAX_FRAME_BYTES,
            max_array_len=_MAX_PARAMS,
            max_map_len=_MAX_PARAMS,
            max_ext_len=0,
        )
    except Exception as exc:  # msgpack raises many types (ExtraData, ValueError, StackError...)
        raise ProtocolError(f"frame: not msgpack ({type(exc).__name__})") from None
    if not isinstance(raw, dict):
        raise ProtocolError(f"frame: expected a msgpack map, got {type(raw).__name__}")
    try:
        return _validate(raw)
    except ProtocolError:
        raise
    except Exception as exc:  # a bug here must still surface as a ProtocolError to the caller
        raise ProtocolError(f"frame: cannot validate ({type(exc).__name__}: {exc})") from None
