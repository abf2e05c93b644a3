"""The fuzzer's frames: seed messages of every type and seeded mutations of them (pure: the
random generator is an argument, so a seed reproduces a campaign frame for frame)."""

from __future__ import annotations

import math
import random
import struct
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import msgpack

from bench import payload
from protocol import (
    Decide,
    Error,
    Heading,
    Heartbeat,
    Hello,
    Message,
    Ranges,
    Welcome,
    encode,
    float32_array,
)


def seed_messages() -> list[Message]:
    """One valid message of every type B2 may see, as the mutator's starting points: RANGES in
    both forms (a fan and a bearing array), HELLO with and without a beam width."""
    sweep = payload.wall_sweep(7, 1)
    return [
        payload.hello(1, 1, "fuzz"),
        payload.wall_sweep(7, 1, as_array=True),
        sweep,
        Hello(2, 1, "fuzz-wide", 1.0, 2.0, 15.0, 360, 30.0, beam_width_deg=10.0),
        Ranges(8, 1, 1.0, -2.0, 90.0, 15.0, float32_array(), float32_array([4.0]), 359.5, 0.0),
        Ranges(
            8, 1, 1.0, -2.0, 90.0, 15.0, float32_array([0.0, 1.0, 2.0]), float32_array([3.0] * 3)
        ),
        Ranges(9, 1, 0.0, 0.0, 0.0, 15.0, float32_array(), float32_array()),
        payload.decide(10, 1),
        Decide(11, 1, 3.0, 4.0, 359.5, 0.0, 0.0, 0.0, True),
        Decide(11, 1, 3.0, 4.0, 359.5, 0.0, 0.0, 0.8, safety_distance_m=1.25),
        Heartbeat(12, 1),
        Error(13, 1, 4, "bad_frame", "from a client"),
        Error(14, 1, None, "internal", ""),
        Heading(15, 1, 3, 12.5, "avoiding", 40.0),
        Heading(
            16, 1, 3, None, "blocked", 40.0, float32_array([1.0, 2.0]), b"\x01\x00", b"\x01\x01"
        ),
        Welcome(17, 1, 2, {"r_rs_m": 3.0}),
    ]


def seed_maps() -> list[dict[str, Any]]:
    """The seed messages as the msgpack maps that go on the wire (protocol v4)."""
    return [msgpack.unpackb(encode(m), raw=False) for m in seed_messages()]


LATER_FIELDS = frozenset(
    {"beam_width_deg", "bearing_start_deg", "bearing_step_deg", "safety_distance_m"}
)
"""The fields protocol v3 and v4 added: a seed with one has no v2 twin."""


def fuzz_seeds() -> list[dict[str, Any]]:
    """What the campaign mutates: the seed maps, and each again as protocol v2 where v2 has
    its fields (B2 still reads v2, and answers it in v2)."""
    maps = seed_maps()
    return maps + [{**raw, "v": 2} for raw in maps if not LATER_FIELDS & raw.keys()]


_HUGE_INTS = (2**32, 2**32 - 1, 2**63 - 1, 2**64 - 1, -1, -(2**31), -(2**63), 0)
_ODD_FLOATS = (math.nan, math.inf, -math.inf, -0.0, 1e308, -1e308, 5e-324, 360.0, -1e-9)
_ODD_FLOAT32S = (math.nan, math.inf, -math.inf, -0.0, 3.4e38, -1.0, 360.0, 65535.0, 16.0)
_TYPE_NAMES = (
    "HELLO",
    "RANGES",
    "DECIDE",
    "HEARTBEAT",
    "HEADING",
    "WELCOME",
    "ERROR",
    "hello",
    "",
    5,
    None,
)


def _nested(rng: random.Random, depth: int) -> object:
    value: object = rng.choice([None, 1, "x", b"\x00"])
    for _ in range(depth):
        value = {"k": value} if rng.random() < 0.5 else [value]
    return value


def _odd_value(rng: random.Random) -> object:
    """A value of a random type and an awkward size or content."""
    kind = rng.randrange(12)
    if kind == 0:
        return rng.choice(_HUGE_INTS)
    if kind == 1:
        return rng.choice(_ODD_FLOATS)
    if kind == 2:
        return rng.choice([True, False, None])
    if kind == 3:
        return "".join(chr(rng.randrange(32, 0x2FFF)) for _ in range(rng.randrange(0, 40)))
    if kind == 4:
        return "a" * rng.choice([1025, 4000])
    if kind == 5:
        return rng.randbytes(rng.choice([0, 1, 3, 5, 7, 1441]))
    if kind == 6:
        return struct.pack("<f", rng.choice(_ODD_FLOAT32S)) * rng.randrange(1, 400)
    if kind == 7:
        return [rng.randrange(-5, 5) for _ in range(rng.randrange(0, 70))]
    if kind == 8:
        return {str(i): rng.random() for i in range(rng.randrange(0, 70))}
    if kind == 9:
        return _nested(rng, rng.randrange(1, 60))
    if kind == 10:
        return rng.uniform(-1e6, 1e6)
    return rng.randrange(-(2**40), 2**40)


def mutate_map(raw: dict[str, Any], rng: random.Random) -> dict[Any, Any]:
    """A structurally mutated copy of a wire map: 1-3 edits among dropping a key, adding an
    unknown or non-string key, swapping a value for one of another type or an extreme, changing
    ``t`` or ``v``, and cutting a float32 array to a wrong length."""
    out: dict[Any, Any] = dict(raw)
    for _ in range(rng.randrange(1, 4)):
        edit = rng.randrange(8)
        keys = list(out)
        if edit == 0 and keys:
            del out[rng.choice(keys)]
        elif edit == 1:
            out[rng.choice(["extra", "V", "seq ", "", "x" * 300])] = _odd_value(rng)
        elif edit == 2 and keys:
            out[rng.choice(keys)] = _odd_value(rng)
        elif edit == 3:
            out["t"] = rng.choice(_TYPE_NAMES)
        elif edit == 4:
            out["v"] = rng.choice([0, 2, 1.0, True, "1", -1, 2**64 - 1])
        elif edit == 5:
            arrays = [k for k, v in out.items() if isinstance(v, bytes) and len(v) >= 4]
            if arrays:
                key = rng.choice(arrays)
                out[key] = out[key][: rng.randrange(0, len(out[key]))]
        elif edit == 6:
            out[rng.choice(["seq", "stamp_ns", "answers"])] = rng.choice(_HUGE_INTS)
        elif keys:
            key = rng.choice(keys)
            out[key] = _nested(rng, rng.randrange(1, 8))
    return out


def mutate_map_packed(seed: int) -> bytes:
    """One structural mutation of a seed map, drawn with a generator seeded with ``seed``."""
    rng = random.Random(seed)
    return pack(mutate_map(rng.choice(seed_maps()), rng))


def pack(raw: object) -> bytes:
    # Non-string keys and odd values must still pack: that is the point of the exercise.
    return msgpack.packb(raw, use_bin_type=True, strict_types=False)


def mutate_bytes(frame: bytes, rng: random.Random) -> bytes:
    """A byte-level mutation of an encoded frame: bit flips, truncation, insertion, deletion,
    a run of 0xFF, trailing garbage, or two frames spliced."""
    data = bytearray(frame)
    edit = rng.randrange(7)
    if edit == 0 and data:
        for _ in range(rng.randrange(1, 9)):
            data[rng.randrange(len(data))] ^= 1 << rng.randrange(8)
    elif edit == 1 and data:
        del data[rng.randrange(len(data)) :]
    elif edit == 2:
        at = rng.randrange(len(data) + 1)
        data[at:at] = rng.randbytes(rng.randrange(1, 9))
    elif edit == 3 and data:
        at = rng.randrange(len(data))
        del data[at : at + rng.randrange(1, 9)]
    elif edit == 4 and data:
        at = rng.randrange(len(data))
        data[at : at + 4] = b"\xff\xff\xff\xff"
    elif edit == 5:
        data += rng.randbytes(rng.randrange(1, 5))
    else:
        other = pack(rng.choice(seed_maps()))
        data = data[: rng.randrange(len(data) + 1)] + other[rng.randrange(len(other)) :]
    return bytes(data)


@dataclass(frozen=True)
class Shot:
    """One message the fuzzer sends: its ZeroMQ frames and the kind of mutation."""

    parts: tuple[bytes, ...]
    kind: str


def shots(rng: random.Random, seeds: list[dict[str, Any]]) -> Iterator[Shot]:
    """An endless stream of fuzz messages drawn with ``rng`` from the seed maps: mostly
    structural mutations, then byte mutations, some valid seeds, random bytes and multi-part
    messages."""
    while True:
        raw = rng.choice(seeds)
        roll = rng.random()
        if roll < 0.45:
            yield Shot((pack(mutate_map(raw, rng)),), "map")
        elif roll < 0.80:
            yield Shot((mutate_bytes(pack(raw), rng),), "bytes")
        elif roll < 0.88:
            yield Shot((pack(raw),), "valid")
        elif roll < 0.96:
            yield Shot((rng.randbytes(rng.randrange(0, 300)),), "random")
        else:
            yield Shot((pack(raw), rng.randbytes(rng.randrange(0, 20))), "multipart")
