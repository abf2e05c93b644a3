"""Encode and decode protocol frames (v4, and the v3 and v2 it extends): one msgpack map per
ZeroMQ frame.

``decode`` validates every field and raises :class:`ProtocolError` (and nothing else) naming the
field at fault; it always does, whoever sent the frame. ``encode`` runs the same validation on
what it is about to send, so a frame that ``encode`` produces always decodes, unless the caller
says ``validate=False``: B1's link does, for the messages it builds itself from values it has
already checked (its pose, wrapped headings and bearings, ranges that passed
:func:`controller_b1.sounding.valid_range`), because validating a 360-ping sweep a second time
on the sending side was a third of B1's cost of a decision. Range and bearing arrays travel as
little-endian float32 ``bin`` fields, never as msgpack lists.
"""

from __future__ import annotations

import array
import sys
from collections.abc import Callable
from dataclasses import MISSING, fields
from typing import Any

import msgpack

from protocol.fields import (  # the codec's own checks, split out for size
    _MAX_PARAMS,
    MAX_COORDINATE_M,
    ProtocolError,
    _angle,
    _beam_width,
    _bytes,
    _Check,
    _check_bearings,
    _check_ranges,
    _code,
    _coordinate,
    _count,
    _cross_check,
    _describe,
    _FieldError,
    _flag,
    _float32s,
    _mode,
    _non_negative,
    _optional,
    _params,
    _polygons,
    _positive,
    _step,
    _text,
    _uint32,
    _uint64,
    _yaw_rate,
)
from protocol.messages import (
    MAX_FRAME_BYTES,
    PROTOCOL_VERSION,
    SUPPORTED_VERSIONS,
    TYPE_NAMES,
    Decide,
    Error,
    Heading,
    Heartbeat,
    Hello,
    Message,
    Ranges,
    Welcome,
)

_BIG_ENDIAN = sys.byteorder == "big"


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
        "beam_width_deg": _beam_width,
    },
    Welcome: {"answers": _uint32, "params": _params},
    Ranges: {
        "x_m": _coordinate,
        "y_m": _coordinate,
        "heading_deg": _angle,
        "max_range_m": _positive,
        "bearings_deg": _float32s,
        "ranges_m": _float32s,
        "bearing_start_deg": _angle,
        "bearing_step_deg": _step,
    },
    Decide: {
        "x_m": _coordinate,
        "y_m": _coordinate,
        "heading_deg": _angle,
        "target_x_m": _coordinate,
        "target_y_m": _coordinate,
        "speed_mps": _non_negative,
        "histograms": _flag,
        "safety_distance_m": _non_negative,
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

_ADDED_IN: dict[int, dict[type, frozenset[str]]] = {
    3: {
        Hello: frozenset({"beam_width_deg"}),
        Ranges: frozenset({"bearing_start_deg", "bearing_step_deg"}),
    },
    4: {Decide: frozenset({"safety_distance_m"})},
}
"""The fields each version added; an older frame that carries one is refused as an unknown
field."""


def _added_after(version: int, cls: type) -> frozenset[str]:
    """The fields of ``cls`` that versions after ``version`` added."""
    later = (added.get(cls, frozenset()) for v, added in _ADDED_IN.items() if v > version)
    return frozenset().union(*later)


_BY_NAME: dict[str, type] = {name: cls for cls, name in TYPE_NAMES.items()}
_OPTIONAL: dict[type, frozenset[str]] = {
    cls: frozenset(f.name for f in fields(cls) if f.default is not MISSING) for cls in _SCHEMAS
}
_COMMON = ("v", "t", "seq", "stamp_ns")
_FIELD_NAMES: dict[type, tuple[str, ...]] = {
    cls: tuple(f.name for f in fields(cls)) for cls in _SCHEMAS
}
_CHECKS: dict[type, tuple[tuple[str, _Check], ...]] = {
    cls: (("seq", _uint32), ("stamp_ns", _uint64), *schema.items())
    for cls, schema in _SCHEMAS.items()
}
_KNOWN: dict[tuple[int, type], frozenset[str]] = {
    (version, cls): frozenset(_COMMON) | (frozenset(schema) - _added_after(version, cls))
    for version in SUPPORTED_VERSIONS
    for cls, schema in _SCHEMAS.items()
}


# --- cross-field checks ---------------------------------------------------------------------------


# --- public API -----------------------------------------------------------------------------------


def _spoken(versions: tuple[int, ...]) -> str:
    """``2, 3 and 4``."""
    names = [str(v) for v in versions]
    return names[0] if len(names) == 1 else f"{', '.join(names[:-1])} and {names[-1]}"


def _version(raw: dict[Any, Any], seq: int | None) -> int:
    if "v" not in raw:
        raise ProtocolError("v: missing", seq=seq, field="v")
    version = raw["v"]
    if isinstance(version, bool) or not isinstance(version, int):
        raise ProtocolError(
            f"v: expected an integer protocol version, got {_describe(version)}",
            seq=seq,
            field="v",
        )
    if version not in SUPPORTED_VERSIONS:
        raise ProtocolError(
            f"v: protocol version {version}, this side speaks {_spoken(SUPPORTED_VERSIONS)}",
            code="bad_version",
            seq=seq,
            field="v",
        )
    return version


_U32 = 2**32
_U64 = 2**64
_INF = float("inf")
_DECIDE_KEYS = frozenset(_COMMON) | frozenset(_SCHEMAS[Decide]) - {
    "histograms",
    "safety_distance_m",
}
_DECIDE_KEYS_H = _DECIDE_KEYS | {"histograms"}
_RANGES_ARRAY_KEYS = _KNOWN[(2, Ranges)]
_RANGES_FAN_KEYS = _KNOWN[(3, Ranges)] - {"bearings_deg"}


RangesCheck = Callable[[array.array, float], bool]
"""A faster test of a RANGES frame's ranges (float32, against its ``max_range_m``) than the
codec's own, for a decoder that can afford one: B2 passes a compiled loop. It may return True
only when every range is valid. On False the codec's own check runs and names the fault, so a
check that is too strict costs time, never a different answer."""


def _float32_array(data: bytes) -> array.array:
    out = array.array("f")
    out.frombytes(data)
    if _BIG_ENDIAN:
        out.byteswap()
    return out


def _fast_decide(
    raw: dict[Any, Any], version: int, ranges_ok: RangesCheck | None = None
) -> Message | None:
    keys = raw.keys()
    if keys != _DECIDE_KEYS and keys != _DECIDE_KEYS_H:
        return None
    seq, stamp = raw["seq"], raw["stamp_ns"]
    x, y, heading = raw["x_m"], raw["y_m"], raw["heading_deg"]
    tx, ty, speed = raw["target_x_m"], raw["target_y_m"], raw["speed_mps"]
    histograms = raw.get("histograms", False)
    if not (
        type(seq) is int
        and 0 <= seq < _U32
        and type(stamp) is int
        and 0 <= stamp < _U64
        and type(x) is float
        and -MAX_COORDINATE_M <= x <= MAX_COORDINATE_M
        and type(y) is float
        and -MAX_COORDINATE_M <= y <= MAX_COORDINATE_M
        and type(tx) is float
        and -MAX_COORDINATE_M <= tx <= MAX_COORDINATE_M
        and type(ty) is float
        and -MAX_COORDINATE_M <= ty <= MAX_COORDINATE_M
        and type(heading) is float
        and 0.0 <= heading < 360.0
        and type(speed) is float
        and 0.0 <= speed < _INF
        and type(histograms) is bool
    ):
        return None
    return Decide(seq, stamp, x, y, heading, tx, ty, speed, histograms)


def _fast_ranges(
    raw: dict[Any, Any], version: int, ranges_ok: RangesCheck | None = None
) -> Message | None:
    keys = raw.keys()
    fan = keys == _RANGES_FAN_KEYS and version >= 3
    if not fan and keys != _RANGES_ARRAY_KEYS:
        return None
    seq, stamp = raw["seq"], raw["stamp_ns"]
    x, y, heading, max_range = raw["x_m"], raw["y_m"], raw["heading_deg"], raw["max_range_m"]
    data = raw["ranges_m"]
    if not (
        type(seq) is int
        and 0 <= seq < _U32
        and type(stamp) is int
        and 0 <= stamp < _U64
        and type(x) is float
        and -MAX_COORDINATE_M <= x <= MAX_COORDINATE_M
        and type(y) is float
        and -MAX_COORDINATE_M <= y <= MAX_COORDINATE_M
        and type(heading) is float
        and 0.0 <= heading < 360.0
        and type(max_range) is float
        and 0.0 < max_range < _INF
        and type(data) is bytes
        and len(data) % 4 == 0
    ):
        return None
    ranges = _float32_array(data)
    if fan:
        start, step = raw["bearing_start_deg"], raw["bearing_step_deg"]
        if not (
            type(start) is float
            and 0.0 <= start < 360.0
            and type(step) is float
            and -360.0 < step < 360.0
        ):
            return None
        bearings = _NO_BEARINGS
    else:
        encoded = raw["bearings_deg"]
        if type(encoded) is not bytes or len(encoded) != len(data):
            return None
        bearings = _float32_array(encoded)
        start = step = None
    try:
        if not fan:
            _check_bearings(bearings)
        if ranges_ok is None or not ranges_ok(ranges, max_range):
            _check_ranges(ranges, max_range)
    except _FieldError:
        return None
    if fan:
        bearings = array.array("f")  # a message of its own, never a shared array
    return Ranges(seq, stamp, x, y, heading, max_range, bearings, ranges, start, step)


_HEADING_KEYS = frozenset(_COMMON) | {"answers", "heading_deg", "mode", "compute_us"}


def _fast_heading(
    raw: dict[Any, Any], version: int, ranges_ok: RangesCheck | None = None
) -> Message | None:
    if raw.keys() != _HEADING_KEYS:
        return None  # with histograms: the generic path
    seq, stamp, answers = raw["seq"], raw["stamp_ns"], raw["answers"]
    heading, mode, compute = raw["heading_deg"], raw["mode"], raw["compute_us"]
    if not (
        type(seq) is int
        and 0 <= seq < _U32
        and type(stamp) is int
        and 0 <= stamp < _U64
        and type(answers) is int
        and 0 <= answers < _U32
        and type(compute) is float
        and 0.0 <= compute < _INF
        and (
            (mode == "blocked" and heading is None)
            or (
                (mode == "free" or mode == "avoiding")
                and type(heading) is float
                and 0.0 <= heading < 360.0
            )
        )
    ):
        return None
    return Heading(seq, stamp, answers, heading, mode, compute)


_NO_BEARINGS = array.array("f")

_FAST = {"DECIDE": _fast_decide, "RANGES": _fast_ranges, "HEADING": _fast_heading}
"""Straight-line checks of the messages read at the control rate (DECIDE and RANGES by B2,
HEADING by B1). Each takes the map, its version and the decoder's :data:`RangesCheck` (which
only RANGES uses), and returns the
message only for a frame that the generic checks would accept and turn into the same message,
and None for anything else (which the generic checks then name): a frame that is not exactly
of the common shape (an int where a float is usual, an unknown or missing field) takes the
generic path, never a different answer."""


def _validate(raw: dict[Any, Any], ranges_ok: RangesCheck | None = None) -> tuple[int, Message]:
    """Turn a decoded msgpack map into (its version, the message), or raise ProtocolError
    naming the field. ``ranges_ok``: see :data:`RangesCheck`."""
    version, name = raw.get("v"), raw.get("t")
    fast = _FAST.get(name) if type(name) is str else None
    if fast is not None and type(version) is int and version in SUPPORTED_VERSIONS:
        message = fast(raw, version, ranges_ok)
        if message is not None:
            return version, message
    return _validate_fully(raw)


def _validate_fully(raw: dict[Any, Any]) -> tuple[int, Message]:
    """:func:`_validate` by the generic, field-by-field checks."""
    seq = raw.get("seq")
    seq = seq if isinstance(seq, int) and not isinstance(seq, bool) and 0 <= seq < 2**32 else None
    version = _version(raw, seq)
    if "t" not in raw:
        raise ProtocolError("t: missing", seq=seq, field="t")
    name = raw["t"]
    cls = _BY_NAME.get(name) if isinstance(name, str) else None
    if cls is None:
        raise ProtocolError(f"t: unknown message type {_describe(name)}", seq=seq, field="t")
    known = _KNOWN[(version, cls)]
    if not raw.keys() <= known:
        unknown = sorted(str(k) for k in raw if k not in known)
        raise ProtocolError(f"{name}: unknown field {unknown[0]!r}", seq=seq, field=name)
    values: dict[str, Any] = {}
    optional = _OPTIONAL[cls]
    for key, check in _CHECKS[cls]:
        if key not in raw:
            if key in optional:
                continue
            if cls is Ranges and key == "bearings_deg":
                values[key] = None  # or a fan: _cross_check decides
                continue
            raise ProtocolError(f"{name}.{key}: missing", seq=seq, field=f"{name}.{key}")
        try:
            values[key] = check(raw[key])
        except _FieldError as exc:
            raise ProtocolError(f"{name}.{key}: {exc}", seq=seq, field=f"{name}.{key}") from None
    _cross_check(name, cls, values)
    return version, cls(**values)


def _wire_value(value: Any) -> Any:
    if isinstance(value, tuple):
        return [_wire_value(item) for item in value]
    if isinstance(value, array.array):
        if _BIG_ENDIAN:
            value = array.array(value.typecode, value)
            value.byteswap()
        return value.tobytes()
    return value


def encode(message: Message, *, validate: bool = True, version: int = PROTOCOL_VERSION) -> bytes:
    """Encode a message as one msgpack map of protocol ``version`` (a reply goes out in the
    version of the request it answers). Raises ProtocolError if any field is invalid; with
    ``validate=False`` the fields are trusted (see the module docstring), and only the frame
    size is still checked. The frame is the same either way."""
    cls = type(message)
    name = TYPE_NAMES.get(cls)
    if name is None:
        raise ProtocolError(f"t: cannot encode {cls.__name__}, not a protocol message")
    raw: dict[str, Any] = {"v": version, "t": name}
    optional = _OPTIONAL[cls]
    fan = cls is Ranges and message.bearing_start_deg is not None  # type: ignore[union-attr]
    for key in _FIELD_NAMES[cls]:
        value = getattr(message, key)
        if value is None and key in optional:
            continue
        if fan and key == "bearings_deg" and not value:
            continue  # the fan form carries no array
        raw[key] = _wire_value(value)
    if validate:
        if version not in SUPPORTED_VERSIONS:
            raise ProtocolError(f"v: cannot encode protocol version {version}")
        _validate(raw)
    frame = msgpack.packb(raw, use_bin_type=True)
    if len(frame) > MAX_FRAME_BYTES:
        raise ProtocolError(
            f"frame: {len(frame)} bytes, over the {MAX_FRAME_BYTES}-byte limit",
            seq=getattr(message, "seq", None),
        )
    return frame


def decode_versioned(
    frame: bytes | bytearray | memoryview, *, ranges_ok: RangesCheck | None = None
) -> tuple[int, Message]:
    """Decode and validate one frame: (its protocol version, the message). Raises
    ProtocolError, and nothing else, on any bad frame. ``ranges_ok`` speeds up the check of a
    RANGES' ranges without changing its outcome (:data:`RangesCheck`)."""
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
        return _validate(raw, ranges_ok)
    except ProtocolError:
        raise
    except Exception as exc:  # a bug here must still surface as a ProtocolError to the caller
        raise ProtocolError(f"frame: cannot validate ({type(exc).__name__}: {exc})") from None


def decode(frame: bytes | bytearray | memoryview) -> Message:
    """Decode and validate one frame. Raises ProtocolError, and nothing else, on any bad frame."""
    return decode_versioned(frame)[1]
