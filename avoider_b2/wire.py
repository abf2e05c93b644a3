"""B2's compiled check of a RANGES frame's ranges, which the codec takes as its
:data:`protocol.codec.RangesCheck`.

The codec's own check is pure Python (B1 has no numpy), and on a 360-ping sweep it was two
thirds of B2's decode of the frame: a sum for NaN and infinities, a sort and binary searches.
This is the same rule as one compiled loop. On False the codec runs its own check, which names
the first bad range, so the ERROR a client gets is the same either way.

(A module of its own: numba's cache only notices changes to the file a kernel is in.)
"""

from __future__ import annotations

import array
from functools import lru_cache

import numba
import numpy as np

from protocol.fields import float32_value
from protocol.messages import UNKNOWN_RANGE_M, no_echo_m

__all__ = ["ranges_ok"]


@numba.njit(cache=True, error_model="numpy")
def _all_valid(ranges: np.ndarray, max_range_m: float, no_echo: float, unknown: float) -> bool:
    # NaN fails every comparison, and an infinity is neither in range nor a special value.
    # A loop, not all() over a generator, which numba does not compile.
    for r in ranges:  # noqa: SIM110
        if not (0.0 <= r <= max_range_m or r in (no_echo, unknown)):
            return False
    return True


@lru_cache(maxsize=8)
def _no_echo(max_range_m: float) -> float:
    # The no-echo value as it reads back from a float32 array, as the codec compares it.
    return float32_value(no_echo_m(max_range_m))


def ranges_ok(ranges: array.array, max_range_m: float) -> bool:
    """Whether every range of ``ranges`` (float32) is metres in [0, ``max_range_m``], the
    no-echo value or the unknown value: the codec's rule for RANGES.ranges_m."""
    if not ranges:
        return True
    return bool(
        _all_valid(
            np.frombuffer(ranges, np.float32),
            max_range_m,
            _no_echo(max_range_m),
            float(UNKNOWN_RANGE_M),
        )
    )
