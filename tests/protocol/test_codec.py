"""protocol.codec: round trips, every malformed case with its exact message, and properties."""

from __future__ import annotations

import math
import random
import struct

import msgpack
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import protocol
from protocol import (
    Decide,
    Error,
    Heading,
    Heartbeat,
    Hello,
    ProtocolError,
    Ranges,
    Welcome,
    codec,
    decode,
    encode,
    float32_array,
    no_echo_m,
)
from protocol.messages import PROTOCOL_VERSION


def _ranges(**overrides: object) -> Ranges:
    values: dict[str, object] = {
        "seq": 7,
        "stamp_ns": 123_456_789,
        "x_m": 10.5,
        "y_m": -3.25,
        "heading_deg": 359.5,
        "max_range_m": 15.0,
        "bearings_deg": float32_array([0.0, 1.0, 2.0, 3.0]),
        "ranges_m": float32_array([0.0, 14.5, no_echo_m(15.0), protocol.UNKNOWN_RANGE_M]),
    }
    values.update(overrides)
    return Ranges(**values)  # type: ignore[arg-type]


EXAMPLES = [
    Hello(1, 10, "auh-b1", 1.0, 5.0, 15.0, 360, 30.0),
    Welcome(2, 11, 1, {"sectors": 360.0, "tau_low": 2.5}),
    _ranges(),
    Decide(3, 12, 1.0, 2.0, 90.0, 5.0, 6.0, 0.8),
    Decide(4, 13, 1.0, 2.0, 90.0, 5.0, 6.0, 0.0, histograms=True),
    Decide(5, 14, 1.0, 2.0, 90.0, 5.0, 6.0, 0.8, safety_distance_m=1.25),
    Heading(5, 14, 4, 267.5, "avoiding", 12.5),
    Heading(6, 15, 4, None, "blocked", 3.0),
    Heading(7, 16, 4, 0.0, "free", 1.0, float32_array([0.0, 2.5]), b"\x00\x01", b"\x01\x01"),
    Heartbeat(8, 17),
    Error(9, 18, 3, "bad_frame", "RANGES.x_m: expected a finite number, got nan"),
    Error(10, 19, None, "bad_frame", "frame: not msgpack (FormatError)"),
]


@pytest.mark.parametrize("message", EXAMPLES, ids=lambda m: type(m).__name__)
def test_round_trip_every_type(message: protocol.Message) -> None:
    """GIVEN a valid message WHEN encoded and decoded THEN the same message comes back."""
    assert decode(encode(message)) == message


def test_type_names_are_the_public_ones() -> None:
    """Tools outside the project speak to B2 with exactly these `t` values."""
    names = {msgpack.unpackb(encode(m))["t"] for m in EXAMPLES}
    assert names == {"HELLO", "WELCOME", "RANGES", "DECIDE", "HEADING", "HEARTBEAT", "ERROR"}


def test_ranges_travel_as_little_endian_float32_bytes() -> None:
    raw = msgpack.unpackb(encode(_ranges()))
    assert raw["ranges_m"] == struct.pack("<4f", 0.0, 14.5, 16.0, 65535.0)
    assert raw["bearings_deg"] == struct.pack("<4f", 0.0, 1.0, 2.0, 3.0)
    assert (raw["v"], raw["t"], raw["seq"], raw["stamp_ns"]) == (
        PROTOCOL_VERSION,
        "RANGES",
        7,
        123_456_789,
    )


def _frame(**raw: object) -> bytes:
    base: dict[str, object] = {
        "v": PROTOCOL_VERSION,
        "t": "DECIDE",
        "seq": 3,
        "stamp_ns": 1,
        "x_m": 0.0,
        "y_m": 0.0,
        "heading_deg": 0.0,
        "target_x_m": 0.0,
        "target_y_m": 10.0,
        "speed_mps": 0.5,
    }
    base.update(raw)
    return msgpack.packb({k: v for k, v in base.items() if v is not _DROP}, use_bin_type=True)


_DROP = object()


@pytest.mark.parametrize(
    ("frame", "message"),
    [
        (b"\xc1", "frame: not msgpack (FormatError)"),
        (b"\x93\x01\x02", "frame: not msgpack (ValueError)"),
        (msgpack.packb([1, 2]), "frame: expected a msgpack map, got list"),
        (b"\x00" * (64 * 1024 + 1), "frame: 65537 bytes, over the 65536-byte limit"),
        (_frame(v=1), "v: protocol version 1, this side speaks 2, 3 and 4"),
        (_frame(v=_DROP), "v: missing"),
        (_frame(v="1"), "v: expected an integer protocol version, got '1'"),
        (_frame(t="STEER"), "t: unknown message type 'STEER'"),
        (_frame(t=5), "t: unknown message type 5"),
        (_frame(x_m=math.nan), "DECIDE.x_m: expected a finite number, got nan"),
        (_frame(y_m=math.inf), "DECIDE.y_m: expected a finite number, got inf"),
        (_frame(x_m=4.6e18), "DECIDE.x_m: expected metres within +-1e+07, got 4.6e+18"),
        (
            _frame(target_y_m=-1e7 - 1),
            "DECIDE.target_y_m: expected metres within +-1e+07, got -10000001.0",
        ),
        (_frame(x_m="1.0"), "DECIDE.x_m: expected a finite number, got '1.0'"),
        (_frame(heading_deg=360.0), "DECIDE.heading_deg: expected degrees in [0, 360), got 360.0"),
        (_frame(speed_mps=-0.1), "DECIDE.speed_mps: expected a number >= 0, got -0.1"),
        (_frame(seq=-1), "DECIDE.seq: expected an unsigned 32-bit integer, got -1"),
        (_frame(seq=2**32), "DECIDE.seq: expected an unsigned 32-bit integer, got 4294967296"),
        (_frame(seq=True), "DECIDE.seq: expected an unsigned 32-bit integer, got True"),
        (_frame(target_x_m=_DROP), "DECIDE.target_x_m: missing"),
        (_frame(steer=1), "DECIDE: unknown field 'steer'"),
        (_frame(histograms=1), "DECIDE.histograms: expected true or false, got 1"),
    ],
)
def test_malformed_frames_name_the_field(frame: bytes, message: str) -> None:
    """GIVEN a bad frame WHEN decoded THEN ProtocolError with exactly this message."""
    with pytest.raises(ProtocolError) as caught:
        decode(frame)
    assert str(caught.value) == message


def test_bad_version_has_its_own_code_and_keeps_the_seq() -> None:
    with pytest.raises(ProtocolError) as caught:
        decode(_frame(v=1, seq=41))
    assert (caught.value.code, caught.value.seq, caught.value.field) == ("bad_version", 41, "v")


def _ranges_frame(bearings: list[float], ranges: list[float], max_range_m: float = 15.0) -> bytes:
    return msgpack.packb(
        {
            "v": PROTOCOL_VERSION,
            "t": "RANGES",
            "seq": 9,
            "stamp_ns": 1,
            "x_m": 0.0,
            "y_m": 0.0,
            "heading_deg": 0.0,
            "max_range_m": max_range_m,
            "bearings_deg": float32_array(bearings).tobytes(),
            "ranges_m": float32_array(ranges).tobytes(),
        },
        use_bin_type=True,
    )


@pytest.mark.parametrize(
    ("bearings", "ranges", "message"),
    [
        ([0.0, 1.0], [3.0], "RANGES.ranges_m: 1 ranges for 2 bearings"),
        (
            [0.0, 1.0],
            [3.0, math.nan],
            "RANGES.ranges_m[1]: expected metres in [0, 15], 16 (no echo) or 65535 (unknown), "
            "got nan",
        ),
        (
            [0.0],
            [-0.5],
            "RANGES.ranges_m[0]: expected metres in [0, 15], 16 (no echo) or 65535 (unknown), "
            "got -0.5",
        ),
        (
            [0.0, 1.0],
            [3.0, 15.5],
            "RANGES.ranges_m[1]: expected metres in [0, 15], 16 (no echo) or 65535 (unknown), "
            "got 15.5",
        ),
        (
            [0.0],
            [math.inf],
            "RANGES.ranges_m[0]: expected metres in [0, 15], 16 (no echo) or 65535 (unknown), "
            "got inf",
        ),
        (
            [0.0, 360.0],
            [3.0, 3.0],
            "RANGES.bearings_deg[1]: expected degrees in [0, 360), got 360.0",
        ),
        ([math.nan], [3.0], "RANGES.bearings_deg[0]: expected degrees in [0, 360), got nan"),
    ],
)
def test_bad_ranges_and_bearings(bearings: list[float], ranges: list[float], message: str) -> None:
    with pytest.raises(ProtocolError) as caught:
        decode(_ranges_frame(bearings, ranges))
    assert str(caught.value) == message
    assert caught.value.seq == 9


def test_a_vanishing_yaw_rate_is_refused_in_hello() -> None:
    frame = msgpack.packb(
        {
            "v": PROTOCOL_VERSION,
            "t": "HELLO",
            "seq": 1,
            "stamp_ns": 0,
            "client": "x",
            "vehicle_radius_m": 1.0,
            "safety_distance_m": 2.0,
            "sonar_max_range_m": 15.0,
            "sectors": 360,
            "max_yaw_rate_dps": 5e-324,
        }
    )
    with pytest.raises(ProtocolError) as caught:
        decode(frame)
    assert str(caught.value) == (
        "HELLO.max_yaw_rate_dps: expected degrees per second in [0.01, 3600], got 5e-324"
    )


def test_odd_byte_count_is_not_float32() -> None:
    frame = msgpack.packb(
        {**msgpack.unpackb(_ranges_frame([0.0], [1.0])), "ranges_m": b"\x00\x00\x00"},
        use_bin_type=True,
    )
    with pytest.raises(ProtocolError, match=r"^RANGES.ranges_m: expected a multiple of 4 bytes"):
        decode(frame)


def test_zero_is_touching_and_no_echo_is_not_zero() -> None:
    """MAVLink OBSTACLE_DISTANCE semantics: 0 = touching, max+1 = nothing within range."""
    message = decode(_ranges_frame([0.0, 90.0], [0.0, 16.0]))
    assert isinstance(message, Ranges)
    assert list(message.ranges_m) == [0.0, no_echo_m(15.0)]
    assert no_echo_m(15.0) == 16.0


def test_heading_must_be_nil_exactly_when_blocked() -> None:
    with pytest.raises(ProtocolError, match=r"^HEADING.heading_deg: must be nil exactly when"):
        encode(Heading(1, 1, 1, None, "avoiding", 1.0))
    with pytest.raises(ProtocolError, match=r"^HEADING.heading_deg: must be nil exactly when"):
        encode(Heading(1, 1, 1, 10.0, "blocked", 1.0))


def test_encode_refuses_what_decode_would_refuse() -> None:
    with pytest.raises(ProtocolError) as caught:
        encode(Decide(3, 1, math.nan, 0.0, 0.0, 0.0, 0.0, 0.0))
    assert str(caught.value) == "DECIDE.x_m: expected a finite number, got nan"


def test_deep_nesting_and_huge_declared_lengths_are_refused_cheaply() -> None:
    deep = b"\x91" * 5000 + b"\x00"
    with pytest.raises(ProtocolError, match=r"^frame: not msgpack"):
        decode(deep)
    huge_bin = b"\xc6\xff\xff\xff\xf0" + b"\x00" * 16  # bin32 claiming ~4 GiB
    with pytest.raises(ProtocolError, match=r"^frame: not msgpack"):
        decode(huge_bin)


finite = st.floats(min_value=-1e7, max_value=1e7, allow_nan=False)
angle = st.floats(min_value=0.0, max_value=359.99, allow_nan=False)
uint32 = st.integers(min_value=0, max_value=2**32 - 1)
uint64 = st.integers(min_value=0, max_value=2**64 - 1)


@st.composite
def ranges_messages(draw: st.DrawFn) -> Ranges:
    max_range = draw(st.floats(min_value=0.5, max_value=200.0, width=32))
    count = draw(st.integers(min_value=0, max_value=64))
    bearings = draw(st.lists(st.floats(0.0, 359.5, width=32), min_size=count, max_size=count))
    echo = st.floats(0.0, max_range, width=32)
    special = st.sampled_from([no_echo_m(max_range), protocol.UNKNOWN_RANGE_M])
    ranges = draw(st.lists(echo | special, min_size=count, max_size=count))
    return Ranges(
        draw(uint32),
        draw(uint64),
        draw(finite),
        draw(finite),
        draw(angle),
        max_range,
        float32_array(bearings),
        float32_array(ranges),
    )


messages = st.one_of(
    ranges_messages(),
    st.builds(
        Decide,
        uint32,
        uint64,
        finite,
        finite,
        angle,
        finite,
        finite,
        st.floats(0.0, 10.0),
        st.booleans(),
    ),
    st.builds(Heartbeat, uint32, uint64),
    st.builds(
        Heading,
        uint32,
        uint64,
        uint32,
        angle,
        st.sampled_from(["free", "avoiding"]),
        st.floats(0.0, 1e6),
    ),
    st.builds(
        Error,
        uint32,
        uint64,
        st.none() | uint32,
        st.sampled_from(protocol.ERROR_CODES),
        st.text(max_size=200),
    ),
    st.builds(
        Hello,
        uint32,
        uint64,
        st.text(max_size=50),
        st.floats(0.01, 10.0),
        st.floats(0.0, 20.0),
        st.floats(0.1, 500.0),
        st.integers(1, 3600),
        st.floats(0.1, 720.0),
    ),
)


@settings(max_examples=300, deadline=None)
@given(messages)
def test_property_encode_then_decode_is_identity(message: protocol.Message) -> None:
    assert decode(encode(message)) == message


@settings(max_examples=1000, deadline=None)
@given(st.binary(max_size=512))
def test_property_random_bytes_give_only_protocol_error(data: bytes) -> None:
    try:
        decode(data)
    except ProtocolError as exc:
        assert str(exc)


def test_the_geofence_travels_in_hello_and_a_broken_one_is_named() -> None:
    fence = (float32_array([0, 0, 50, 0, 50, 50]), float32_array([10, 10, 20, 10, 20, 20]))
    hello = Hello(1, 2, "b1", 1.0, 2.0, 15.0, 360, 30.0, 2.0, fence)
    back = decode(encode(hello))
    assert isinstance(back, Hello) and back.fence_margin_m == 2.0
    assert back.fence_m is not None and [list(p) for p in back.fence_m] == [list(p) for p in fence]
    with pytest.raises(ProtocolError) as caught:
        encode(Hello(1, 2, "b1", 1.0, 2.0, 15.0, 360, 30.0, None, fence))
    assert str(caught.value) == "HELLO.fence_m: fence_m and fence_margin_m come together"
    with pytest.raises(ProtocolError) as caught:
        encode(Hello(1, 2, "b1", 1.0, 2.0, 15.0, 360, 30.0, 2.0, (float32_array([0, 0, 1, 1]),)))
    assert str(caught.value) == "HELLO.fence_m: [0]: expected at least 3 x, y pairs, got 4 values"


# --- protocol v3: bearings as a fan, the beam width, v2 still read -----------------------------


def _fan(**overrides: object) -> Ranges:
    values: dict[str, object] = {
        "bearings_deg": float32_array(),
        "ranges_m": float32_array([4.0, no_echo_m(15.0), 0.5]),
        "bearing_start_deg": 358.0,
        "bearing_step_deg": 1.0,
    }
    values.update(overrides)
    return _ranges(**values)


def test_a_fan_travels_as_two_numbers_and_reads_back_as_its_bearings() -> None:
    """GIVEN three pings 1 deg apart from 358 deg WHEN encoded THEN the frame carries the start
    and the step, no bearing array, and the bearings read back wrapped into [0, 360)."""
    raw = msgpack.unpackb(encode(_fan()))
    assert "bearings_deg" not in raw
    assert (raw["bearing_start_deg"], raw["bearing_step_deg"]) == (358.0, 1.0)
    back = decode(encode(_fan()))
    assert back == _fan() and back.fan  # type: ignore[union-attr]
    assert list(protocol.ranges_bearings(back)) == [358.0, 359.0, 0.0]  # type: ignore[arg-type]


def test_the_fan_is_cheaper_than_its_array() -> None:
    """A 360-ping sweep as a fan is 1440 bytes smaller than with its float32 bearings."""
    sweep = [float(b) for b in range(360)]
    ranges = float32_array([5.0] * 360)
    array_form = encode(_ranges(bearings_deg=float32_array(sweep), ranges_m=ranges))
    fan_form = encode(_fan(ranges_m=ranges, bearing_start_deg=0.0))
    assert len(array_form) - len(fan_form) > 1400


@pytest.mark.parametrize(
    ("raw", "message"),
    [
        (
            {"bearing_start_deg": 1.0, "bearing_step_deg": 1.0},
            "RANGES.bearings_deg: give either bearings_deg or bearing_start_deg with "
            "bearing_step_deg, not both",
        ),
        (
            {"bearings_deg": _DROP, "bearing_start_deg": 1.0},
            "RANGES.bearing_step_deg: missing (bearing_start_deg and bearing_step_deg go together)",
        ),
        ({"bearings_deg": _DROP}, "RANGES.bearings_deg: missing"),
        (
            {"bearings_deg": _DROP, "bearing_start_deg": 360.0, "bearing_step_deg": 1.0},
            "RANGES.bearing_start_deg: expected degrees in [0, 360), got 360.0",
        ),
        (
            {"bearings_deg": _DROP, "bearing_start_deg": 0.0, "bearing_step_deg": -360.0},
            "RANGES.bearing_step_deg: expected degrees in (-360, 360), got -360.0",
        ),
        (
            {"bearings_deg": _DROP, "bearing_start_deg": 0.0, "bearing_step_deg": math.nan},
            "RANGES.bearing_step_deg: expected a finite number, got nan",
        ),
        (
            {"v": 2, "bearings_deg": _DROP, "bearing_start_deg": 0.0, "bearing_step_deg": 1.0},
            "RANGES: unknown field 'bearing_start_deg'",
        ),
    ],
)
def test_bad_fans_name_the_field(raw: dict[str, object], message: str) -> None:
    base = msgpack.unpackb(_ranges_frame([0.0, 1.0], [3.0, 4.0]))
    base["v"] = 3
    base.update(raw)
    frame = msgpack.packb({k: v for k, v in base.items() if v is not _DROP}, use_bin_type=True)
    with pytest.raises(ProtocolError) as caught:
        decode(frame)
    assert str(caught.value) == message and caught.value.seq == 9


def test_hello_carries_the_beam_width_and_v2_means_one_ray() -> None:
    """GIVEN a v3 HELLO with a 10 deg beam, and a v2 HELLO without the field THEN the first
    reads back 10 deg, the second 0 (one exact ray, the paper's sounder); a v2 HELLO may not
    carry it, and no beam is wider than 90 deg."""
    hello = Hello(1, 10, "auh-b1", 1.0, 2.0, 15.0, 360, 30.0, beam_width_deg=10.0)
    assert decode(encode(hello)) == hello
    raw = msgpack.unpackb(encode(hello))
    del raw["beam_width_deg"]
    raw["v"] = 2
    version, old = protocol.decode_versioned(msgpack.packb(raw))
    assert version == 2 and old == Hello(1, 10, "auh-b1", 1.0, 2.0, 15.0, 360, 30.0)
    assert old.beam_width_deg == 0.0  # type: ignore[union-attr]
    raw["beam_width_deg"] = 10.0
    with pytest.raises(ProtocolError, match=r"^HELLO: unknown field 'beam_width_deg'$"):
        decode(msgpack.packb(raw))
    raw["v"], raw["beam_width_deg"] = 3, 91.0
    with pytest.raises(ProtocolError) as caught:
        decode(msgpack.packb(raw))
    assert str(caught.value) == "HELLO.beam_width_deg: expected degrees in [0, 90], got 91.0"


def test_a_decide_may_carry_its_own_safety_distance_from_v4_on() -> None:
    """GIVEN a v4 DECIDE with d_s 1.25 m THEN it reads back with it, and one without reads back
    None (the session's); a v3 DECIDE may not carry it, and it must be a finite number >= 0."""
    decide = Decide(5, 14, 1.0, 2.0, 90.0, 5.0, 6.0, 0.8, safety_distance_m=1.25)
    assert protocol.decode_versioned(encode(decide)) == (4, decide)
    assert decode(encode(Decide(5, 14, 1.0, 2.0, 90.0, 5.0, 6.0, 0.8))).safety_distance_m is None  # type: ignore[union-attr]
    raw = msgpack.unpackb(encode(decide))
    for value, message in (
        (-0.5, "DECIDE.safety_distance_m: expected a number >= 0, got -0.5"),
        (math.inf, "DECIDE.safety_distance_m: expected a finite number, got inf"),
        ("1", "DECIDE.safety_distance_m: expected a finite number, got '1'"),
    ):
        with pytest.raises(ProtocolError) as caught:
            decode(msgpack.packb({**raw, "safety_distance_m": value}))
        assert str(caught.value) == message and caught.value.seq == 5
    with pytest.raises(ProtocolError, match=r"^DECIDE: unknown field 'safety_distance_m'$"):
        decode(msgpack.packb({**raw, "v": 3}))
    with pytest.raises(ProtocolError, match=r"^DECIDE: unknown field 'safety_distance_m'$"):
        encode(decide, version=3)


def test_v2_frames_still_decode_and_a_reply_can_be_v2() -> None:
    """A v2 RANGES (bearing array) reads as before; a reply encoded for a v2 peer says v 2."""
    raw = msgpack.unpackb(_ranges_frame([0.0, 1.0], [3.0, 4.0]))
    version, message = protocol.decode_versioned(msgpack.packb({**raw, "v": 2}))
    assert version == 2 and isinstance(message, Ranges) and not message.fan
    reply = encode(Heading(5, 14, 4, 267.5, "avoiding", 12.5), version=2)
    assert msgpack.unpackb(reply)["v"] == 2


@pytest.mark.parametrize("message", [*EXAMPLES, _fan()], ids=lambda m: type(m).__name__)
def test_unvalidated_encode_gives_the_same_bytes(message: protocol.Message) -> None:
    """B1's link skips the encode-side validation of what it built: same frame, byte for byte."""
    assert encode(message, validate=False) == encode(message)


def test_unvalidated_encode_still_keeps_the_frame_limit() -> None:
    big = _ranges(bearings_deg=float32_array([1.0] * 9000), ranges_m=float32_array([1.0] * 9000))
    with pytest.raises(ProtocolError, match=r"^frame: \d+ bytes, over the 65536-byte limit$"):
        encode(big, validate=False)


def _generic(raw: dict) -> tuple[int, protocol.Message] | str:
    try:
        return codec._validate_fully(raw)
    except ProtocolError as exc:
        return str(exc)


def _fast(raw: dict) -> tuple[int, protocol.Message] | str:
    try:
        return codec._validate(raw)
    except ProtocolError as exc:
        return str(exc)


def test_the_fast_path_answers_exactly_as_the_full_checks_on_mutated_frames() -> None:
    """GIVEN 20,000 seeded structural mutations of every seed message of the fuzzer (plus the
    valid ones, in both RANGES forms and both versions) WHEN validated with the straight-line
    checks of DECIDE, RANGES and HEADING first THEN every result, message or error text, is
    the one the field-by-field checks give: the fast path never accepts what they refuse, nor
    changes a value. (The failing raw map is printed; the seed is 14.)"""
    from bench.fuzz.mutator import fuzz_seeds, mutate_map

    rng = random.Random(14)
    seeds = [
        *fuzz_seeds(),
        msgpack.unpackb(encode(_fan())),
        msgpack.unpackb(_ranges_frame([0.0, 1.0], [3.0, 4.0])),
    ]
    fast_taken = 0
    for index in range(20_000):
        seed = rng.choice(seeds)
        raw = dict(seed) if index % 10 == 0 else mutate_map(seed, rng)
        want, got = _generic(raw), _fast(raw)
        assert got == want, raw
        if not isinstance(want, str) and raw.get("t") in ("DECIDE", "RANGES", "HEADING"):
            fast_taken += 1
    assert fast_taken > 1000  # the fast path was exercised, not only the refusals


def test_the_fast_path_takes_the_common_frames() -> None:
    """The straight-line checks take what B1 sends at the control rate: DECIDE, a one-ping fan
    and a sweep as a fan (v3), and a bearing array (v2 and v3)."""
    frames = [
        encode(Decide(3, 12, 1.0, 2.0, 90.0, 5.0, 6.0, 0.8)),
        encode(_fan()),
        encode(_fan(ranges_m=float32_array([3.0]), bearing_step_deg=0.0)),
        encode(_ranges()),
        _ranges_frame([0.0, 1.0], [3.0, 4.0]),
        msgpack.packb({**msgpack.unpackb(_ranges_frame([0.0], [3.0])), "v": 2}),
        encode(Heading(5, 14, 4, 267.5, "avoiding", 12.5)),
        encode(Heading(6, 15, 4, None, "blocked", 3.0)),
    ]
    for frame in frames:
        raw = msgpack.unpackb(frame)
        assert codec._FAST[raw["t"]](raw, raw["v"]) == decode(frame)
