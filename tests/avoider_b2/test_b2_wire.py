"""avoider_b2.wire: B2's compiled check of RANGES ranges agrees with the codec's own rule."""

from __future__ import annotations

import array
import math
import random

import msgpack
import numpy as np
import pytest

from avoider_b2.config import B2Config
from avoider_b2.service import B2Service
from avoider_b2.wire import ranges_ok
from protocol import Error, ProtocolError, Ranges, decode, decode_versioned, encode
from protocol.fields import _check_ranges, float32_value
from protocol.messages import UNKNOWN_RANGE_M, no_echo_m


def _codec_accepts(ranges: array.array, max_range_m: float) -> bool:
    try:
        _check_ranges(ranges, max_range_m)
    except Exception:
        return False
    return True


def _edge_values(max_range_m: float) -> list[float]:
    top = float(np.float32(max_range_m))
    no_echo = float32_value(no_echo_m(max_range_m))
    return [
        0.0,
        -0.0,
        top,
        float(np.nextafter(np.float32(top), np.float32(math.inf))),
        float(np.nextafter(np.float32(0.0), np.float32(-1.0))),
        no_echo,
        float(np.nextafter(np.float32(no_echo), np.float32(math.inf))),
        float(np.nextafter(np.float32(no_echo), np.float32(0.0))),
        UNKNOWN_RANGE_M,
        math.nan,
        math.inf,
        -math.inf,
        -1.0,
        1e30,
    ]


@pytest.mark.parametrize("max_range_m", [15.0, 30.0, 7.3, 100.0])
def test_the_compiled_check_accepts_exactly_what_the_codec_accepts(max_range_m: float) -> None:
    """GIVEN 4,000 random sweeps of float32 ranges, most valid, some with one edge value (the
    maximum and the float32 just above it, -0.0, the float32 just below 0, the no-echo value
    and its neighbours, unknown, NaN, infinities)
    WHEN B2's check and the codec's own check judge each
    THEN they agree on every sweep, and both reject some and accept some."""
    rng = random.Random(7)
    edges = _edge_values(max_range_m)
    no_echo = no_echo_m(max_range_m)
    verdicts = {True: 0, False: 0}
    for _ in range(4000):
        n = rng.choice([1, 2, 29, 360])
        values = [
            rng.choice([rng.uniform(0.0, max_range_m), no_echo, UNKNOWN_RANGE_M]) for _ in range(n)
        ]
        for _ in range(rng.choice([0, 0, 1, 2])):
            values[rng.randrange(n)] = rng.choice(edges)
        ranges = array.array("f", values)
        expected = _codec_accepts(ranges, max_range_m)
        assert ranges_ok(ranges, max_range_m) is expected, (values, max_range_m)
        verdicts[expected] += 1
    assert verdicts[True] > 1000 and verdicts[False] > 500
    assert ranges_ok(array.array("f"), max_range_m) is True


def _ranges_frame(values: list[float], seq: int = 4) -> bytes:
    message = Ranges(
        seq, 0, 0.0, 0.0, 0.0, 15.0, array.array("f"), array.array("f", values), 0.0, 1.0
    )
    return encode(message, validate=False)


def test_a_bad_range_gets_the_codecs_own_error_through_b2() -> None:
    """GIVEN a RANGES whose ping 3 is NaN and one whose ping 1 is -2 m
    WHEN B2's service decodes each (with its compiled check)
    THEN the ERROR names the same field, index and value as the codec alone does."""
    service = B2Service(B2Config())
    for values, index in (([1.0, 2.0, 3.0, math.nan, 16.0], 3), ([16.0, -2.0, 65535.0], 1)):
        frame = _ranges_frame(values)
        with pytest.raises(ProtocolError) as plain:
            decode_versioned(frame)
        with pytest.raises(ProtocolError) as checked:
            decode_versioned(frame, ranges_ok=ranges_ok)
        assert checked.value.message == plain.value.message
        assert plain.value.message.startswith(f"RANGES.ranges_m[{index}]: expected metres")
        reply = service.handle(b"\x00alice", [frame], 0.0, 0)
        assert reply is not None
        error = decode(reply)
        assert isinstance(error, Error)
        assert (error.code, error.answers, error.message) == ("bad_frame", 4, plain.value.message)


def test_a_valid_sweep_decodes_to_the_same_message_with_either_check() -> None:
    """GIVEN a 360-ping fan of valid ranges, no-echo and unknown values
    WHEN it is decoded with and without B2's check
    THEN both give the same RANGES, field for field."""
    values = [0.25 * (k % 60) if k % 7 else 16.0 for k in range(360)]
    values[5] = UNKNOWN_RANGE_M
    frame = _ranges_frame(values)
    assert decode_versioned(frame, ranges_ok=ranges_ok) == decode_versioned(frame)
    assert msgpack.unpackb(frame)["t"] == "RANGES"
