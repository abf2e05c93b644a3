"""The checks of :mod:`protocol.codec`: one function per kind of field, each returning the
decoded value or raising :class:`_FieldError` saying what is wrong (the codec adds the field's
name), then the checks across the fields of one message, which raise :class:`ProtocolError`.
The checks of whole range and bearing arrays run at C speed where they can: they run on every
RANGES B2 receives.
"""

from __future__ import annotations

import array
import bisect
import math
import sys
from collections.abc import Callable
from typing import Any

from protocol.messages import (
    ERROR_CODES,
    MODES,
    UNKNOWN_RANGE_M,
    Heading,
    Hello,
    Ranges,
    no_echo_m,
)

_BIG_ENDIAN = sys.byteorder == "big"
_MAX_STR = 1024
_MAX_PARAMS = 64


class ProtocolError(ValueError):
    """A frame that is not valid protocol (v4, or the v3 and v2 it extends).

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


def _step(value: object) -> float:
    number = _finite(value)
    if not -360.0 < number < 360.0:
        raise _FieldError(f"expected degrees in (-360, 360), got {number}")
    return number


MAX_BEAM_WIDTH_DEG = 90.0
"""The widest beam B2 spreads an echo over: single-beam sounders are 3-30 deg wide."""


def _beam_width(value: object) -> float:
    number = _finite(value)
    if not 0.0 <= number <= MAX_BEAM_WIDTH_DEG:
        raise _FieldError(f"expected degrees in [0, {MAX_BEAM_WIDTH_DEG:g}], got {number}")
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
        fan = "bearing_start_deg" in values or "bearing_step_deg" in values
        if fan and not ("bearing_start_deg" in values and "bearing_step_deg" in values):
            missing = "bearing_step_deg" if "bearing_start_deg" in values else "bearing_start_deg"
            raise ProtocolError(
                f"{name}.{missing}: missing (bearing_start_deg and bearing_step_deg go together)",
                seq=values["seq"],
                field=f"{name}.{missing}",
            )
        if fan and bearings is not None:
            raise ProtocolError(
                f"{name}.bearings_deg: give either bearings_deg or bearing_start_deg with "
                "bearing_step_deg, not both",
                seq=values["seq"],
                field=f"{name}.bearings_deg",
            )
        if fan:
            values["bearings_deg"] = array.array("f")
        elif bearings is None:
            raise ProtocolError(
                f"{name}.bearings_deg: missing", seq=values["seq"], field=f"{name}.bearings_deg"
            )
        elif len(bearings) != len(ranges):
            raise ProtocolError(
                f"{name}.ranges_m: {len(ranges)} ranges for {len(bearings)} bearings",
                seq=values["seq"],
                field=f"{name}.ranges_m",
            )
        for field_name, check in (
            ("bearings_deg", lambda: _check_bearings(values["bearings_deg"])),
            ("ranges_m", lambda: _check_ranges(ranges, values["max_range_m"])),
        ):
            try:
                check()
            except _FieldError as exc:
                raise ProtocolError(
                    f"{name}.{field_name}{exc}", seq=values["seq"], field=f"{name}.{field_name}"
                ) from None
    elif cls is Hello and (values.get("fence_m") is None) != (values.get("fence_margin_m") is None):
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
