"""``auh-bench fuzz``: random and mutated frames against a live ``auh-b2``, with a good client.

``python -m bench.fuzz --frames 100000 --seed 1 --json FILE`` (or ``auh-bench fuzz``)
starts one ``auh-b2`` on a free loopback port and then:

1. starts the good client in its own process: B1's real link, HELLO then RANGES + DECIDE at
   ``--rate`` Hz, each latency taken from its intended send time, for the whole run;
2. after a quiet lead (``--quiet-seconds``) the fuzzer sends ``--frames`` frames from one
   DEALER in bursts of ``--burst-seconds`` with pauses as long: mutated valid frames (bit
   flips, truncation, type swaps, huge integers, NaN/inf, wrong array lengths, unknown keys,
   nested maps...), random bytes and multi-part messages, and checks every reply against what
   :func:`protocol.decode` says of the same frame (an attributable frame must get an ERROR
   answering its seq, with the decoder's code and message). The good client's cycles due
   inside a burst are its "under fuzz" figures, the others its "quiet" ones: both come from
   the same minutes of a shared machine;
3. sends the malicious sizes (:func:`malicious_frames`, and frames over libzmq's 1 MiB
   MAXMSGSIZE, which disconnect the sender) and reads B2's VmRSS / VmHWM from
   ``/proc/PID/status`` before and after;
4. checks B2 is alive and still answers HELLO and DECIDE on a fresh connection.

The fuzzer keeps at most :data:`WINDOW` replies outstanding, below the link's send high-water
mark, so a reply is never dropped by B2's ROUTER for want of room: a missing reply is B2's.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import random
import select
import struct
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import msgpack
import zmq

from bench import payload, procs, stats
from bench.b2proc import start_loopback_b2
from bench.memory import memory_kib
from bench.table import render
from protocol import (
    MAX_FRAME_BYTES,
    Decide,
    Error,
    Heading,
    Heartbeat,
    Hello,
    Message,
    ProtocolError,
    Ranges,
    Welcome,
    decode,
    encode,
    float32_array,
)
from protocol.transport import dealer

WINDOW = 32
"""Most replies the fuzzer leaves unread: under the link's SNDHWM of 100, so B2 never has to
drop one of our replies for a full queue."""
REPLY_TIMEOUT_S = 5.0
"""Longest wait for an expected reply before B2 counts as hung."""
LIBZMQ_MAX_MSG_BYTES = 1024 * 1024
"""The link's MAXMSGSIZE (protocol.transport.LinkOptions): a bigger frame drops the connection."""
P99_FACTOR = 2.0
"""Goal: the good client's p99 under fuzz is at most this many times its quiet p99."""


# --- seed frames and the mutator (pure: the random generator is an argument) -------------------


def seed_messages() -> list[Message]:
    """One valid message of every type B2 may see, as the mutator's starting points."""
    sweep = payload.wall_sweep(7, 1)
    return [
        payload.hello(1, 1, "fuzz"),
        sweep,
        Ranges(
            8, 1, 1.0, -2.0, 90.0, 15.0, float32_array([0.0, 1.0, 2.0]), float32_array([3.0] * 3)
        ),
        Ranges(9, 1, 0.0, 0.0, 0.0, 15.0, float32_array(), float32_array()),
        payload.decide(10, 1),
        Decide(11, 1, 3.0, 4.0, 359.5, 0.0, 0.0, 0.0, True),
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
    """The seed messages as the msgpack maps that go on the wire."""
    return [msgpack.unpackb(encode(m), raw=False) for m in seed_messages()]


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
    return _pack(mutate_map(rng.choice(seed_maps()), rng))


def _pack(raw: object) -> bytes:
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
        other = _pack(rng.choice(seed_maps()))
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
            yield Shot((_pack(mutate_map(raw, rng)),), "map")
        elif roll < 0.80:
            yield Shot((mutate_bytes(_pack(raw), rng),), "bytes")
        elif roll < 0.88:
            yield Shot((_pack(raw),), "valid")
        elif roll < 0.96:
            yield Shot((rng.randbytes(rng.randrange(0, 300)),), "random")
        else:
            yield Shot((_pack(raw), rng.randbytes(rng.randrange(0, 20))), "multipart")


# --- the oracle: what B2 must answer (pure) -----------------------------------------------------


@dataclass(frozen=True)
class Expect:
    """The reply a message must get: ``types`` it may have (by wire name), the seq it must answer
    (None: none or not attributable), and for ERROR the exact code and text when they are known.
    ``types`` empty: no reply.

    A valid RANGES or DECIDE may instead get ERROR ``internal`` answering its seq: the service
    contract for a fault while serving a valid request, which the fuzzer counts and lists
    apart (``internal_ok``). ``optional``: a valid RANGES, which gets no reply unless it hit such
    a fault, so the fuzzer sends a HEARTBEAT behind it as a fence."""

    types: tuple[str, ...]
    answers: int | None = None
    code: str | None = None
    text: str | None = None
    internal_ok: bool = False
    optional: bool = False


NO_REPLY = Expect(())


def expect(parts: tuple[bytes, ...], has_session: bool) -> Expect:
    """B2's reply to ``parts`` from a client that has (or has not) a session, by protocol v1:
    a bad frame -> ERROR with the decoder's code and message answering its seq when readable;
    HELLO -> WELCOME or ERROR refused; DECIDE -> HEADING and RANGES -> nothing (both ERROR
    no_session without a session); HEARTBEAT -> HEARTBEAT; ERROR -> nothing; B2's own types ->
    ERROR unexpected."""
    if len(parts) != 1:
        text = f"frame: expected one frame per message, got {len(parts)}"
        return Expect(("ERROR",), None, "bad_frame", text)
    try:
        message = decode(parts[0])
    except ProtocolError as exc:
        return Expect(("ERROR",), exc.seq, exc.code, exc.message[:1000])
    if isinstance(message, Hello):
        return Expect(("WELCOME", "ERROR"), message.seq)
    if isinstance(message, Decide):
        if has_session:
            return Expect(("HEADING",), message.seq, internal_ok=True)
        return Expect(("ERROR",), message.seq, "no_session")
    if isinstance(message, Heartbeat):
        return Expect(("HEARTBEAT",))
    if isinstance(message, Ranges):
        if has_session:
            return Expect(("ERROR",), message.seq, "internal", internal_ok=True, optional=True)
        return Expect(("ERROR",), message.seq, "no_session")
    if isinstance(message, Error):
        return NO_REPLY
    return Expect(("ERROR",), message.seq, "unexpected")


_WIRE_NAME = {
    Welcome: "WELCOME",
    Heading: "HEADING",
    Heartbeat: "HEARTBEAT",
    Error: "ERROR",
}


def check_reply(wanted: Expect, frame: bytes) -> str | None:
    """None when ``frame`` is the reply ``wanted`` describes, else what is wrong with it."""
    try:
        reply = decode(frame)
    except ProtocolError as exc:
        return f"B2 sent a bad frame: {exc}"
    name = _WIRE_NAME.get(type(reply), type(reply).__name__.upper())
    if isinstance(reply, Error) and reply.code == "internal" and wanted.internal_ok:
        return None if reply.answers == wanted.answers else f"internal answers {reply.answers}"
    if name not in wanted.types:
        return f"got {name} ({reply}), expected {'/'.join(wanted.types)}"
    if isinstance(reply, Error):
        if reply.code == "refused" and "WELCOME" in wanted.types:
            return None if reply.answers == wanted.answers else f"refusal answers {reply.answers}"
        if reply.answers != wanted.answers:
            return f"ERROR answers {reply.answers}, expected {wanted.answers}"
        if wanted.code is not None and reply.code != wanted.code:
            return f"ERROR code {reply.code}, expected {wanted.code}: {reply.message}"
        if wanted.text is not None and reply.message != wanted.text:
            return f"ERROR text {reply.message!r}, expected {wanted.text!r}"
        return None
    if isinstance(reply, (Welcome, Heading)) and reply.answers != wanted.answers:
        return f"{name} answers {reply.answers}, expected {wanted.answers}"
    return None


def error_code(frame: bytes) -> str | None:
    """The code of an ERROR frame, None for anything else."""
    try:
        reply = decode(frame)
    except ProtocolError:
        return None
    return reply.code if isinstance(reply, Error) else None


def error_text(frame: bytes) -> str:
    """The message of an ERROR frame ("" for anything else)."""
    try:
        reply = decode(frame)
    except ProtocolError:
        return ""
    return reply.message if isinstance(reply, Error) else ""


def opens_session(frame: bytes) -> bool:
    """True when ``frame`` is a WELCOME (the fuzzer's HELLO opened a session)."""
    try:
        return isinstance(decode(frame), Welcome)
    except ProtocolError:
        return False


# --- malicious sizes (pure) ---------------------------------------------------------------------


def _declared(prefix: int, length: int, body: bytes = b"") -> bytes:
    return bytes([prefix]) + struct.pack(">I", length) + body


def malicious_frames() -> list[tuple[str, bytes]]:
    """Frames under libzmq's 1 MiB limit that must be refused cheaply: over 64 KiB, deep
    nesting, and str/bin/array/map headers declaring up to 4 GiB that is not there (alone and
    inside an otherwise valid RANGES)."""
    ranges = _pack(seed_maps()[1])
    head = ranges[:1]
    cut = ranges.index(b"bearings_deg") + len(b"bearings_deg") + 1
    return [
        ("over_64k", b"\x00" * (MAX_FRAME_BYTES + 1)),
        ("over_64k_valid_prefix", ranges + b"\x00" * MAX_FRAME_BYTES),
        ("512k", b"\xc0" * (512 * 1024)),
        ("deep_arrays", b"\x91" * 60_000 + b"\xc0"),
        ("deep_maps", b"\x81\xa1k" * 20_000 + b"\xc0"),
        ("str32_4g", _declared(0xDB, 0xFFFFFFFF, b"abc")),
        ("bin32_4g", _declared(0xC6, 0xFFFFFFFF, b"abc")),
        ("array32_4g", _declared(0xDD, 0xFFFFFFFF, b"\xc0")),
        ("map32_4g", _declared(0xDF, 0xFFFFFFFF, b"\xa1k\xc0")),
        ("ext32_4g", _declared(0xC9, 0xFFFFFFFF, b"\x01")),
        ("ranges_bin32_4g", head + ranges[1:cut] + _declared(0xC6, 0xFFFFFFFF, b"\x00" * 16)),
        ("array_1m_nils", b"\xdd" + struct.pack(">I", 60_000) + b"\xc0" * 60_000),
    ]


# --- the shell: the campaign, the good client, the whole run -----------------------------------


@dataclass
class CampaignResult:
    """What the fuzzer saw: frames sent by kind, replies checked, and every mismatch (first 20)."""

    frames: int = 0
    by_kind: dict[str, int] = field(default_factory=dict)
    replies: int = 0
    errors: int = 0
    expected_silent: int = 0
    mismatches: list[str] = field(default_factory=list)
    mismatch_count: int = 0
    internal: int = 0
    internal_frames: list[str] = field(default_factory=list)
    lost: int = 0
    seconds: float = 0.0
    """Wall time of the campaign, pauses excluded."""
    windows_ns: list[tuple[int, int]] = field(default_factory=list)


class Fuzzer:
    """One DEALER that sends shots and checks each reply, in order, against :func:`expect`."""

    def __init__(self, context: zmq.Context, endpoint: str) -> None:
        self._sock = dealer(context, endpoint, identity=b"fuzzer-" + os.urandom(4).hex().encode())
        self._pending: list[tuple[int, Expect]] = []
        self.has_session = False
        self.result = CampaignResult()

    def _take_reply(self, timeout_s: float) -> bool:
        if not self._sock.poll(int(timeout_s * 1000), zmq.POLLIN):
            return False
        frame = self._sock.recv()
        self.result.replies += 1
        while True:
            index, wanted = self._pending.pop(0)
            problem = check_reply(wanted, frame)
            # An optional reply that did not come: this frame answers the next expectation.
            if problem is None or not wanted.optional:
                break
        if problem is not None:
            self.result.mismatch_count += 1
            if len(self.result.mismatches) < 20:
                self.result.mismatches.append(f"frame {index}: {problem}")
        code = error_code(frame)
        if code is not None:
            self.result.errors += 1
        if code == "internal":
            self.result.internal += 1
            if len(self.result.internal_frames) < 20:
                self.result.internal_frames.append(f"frame {index}: {error_text(frame)}")
        if "WELCOME" in wanted.types and opens_session(frame):
            self.has_session = True
        return True

    def send(self, shot: Shot) -> None:
        """Send one shot, first reading replies until fewer than WINDOW are outstanding. Every
        expectation is taken before the send, from the session state all earlier replies set."""
        while len(self._pending) >= WINDOW:
            self._settle_one()
        # A HELLO's answer decides has_session for what follows, so nothing is sent behind an
        # unanswered HELLO.
        while self._pending and "WELCOME" in self._pending[-1][1].types:
            self._settle_one()
        wanted = expect(shot.parts, self.has_session)
        index = self.result.frames
        self._sock.send_multipart(list(shot.parts))
        self.result.frames += 1
        self.result.by_kind[shot.kind] = self.result.by_kind.get(shot.kind, 0) + 1
        if wanted.types:
            self._pending.append((index, wanted))
        else:
            self.result.expected_silent += 1
        if wanted.optional:
            self.result.expected_silent += 1
            self._sock.send(encode(Heartbeat(0, 0)))
            self._pending.append((index, Expect(("HEARTBEAT",))))

    def _settle_one(self) -> None:
        if not self._take_reply(REPLY_TIMEOUT_S):
            self.result.lost += len(self._pending)
            raise TimeoutError(
                f"no reply within {REPLY_TIMEOUT_S:g} s to frame {self._pending[0][0]}"
            )

    def drain(self) -> None:
        """Read every outstanding reply."""
        while self._pending:
            self._settle_one()

    def close(self) -> None:
        self._sock.close(0)


def run_campaign(
    endpoint: str,
    frames: int,
    seed: int,
    alive: Callable[[int], bool],
    rate_hz: float = 0.0,
    burst_s: float = 0.0,
) -> CampaignResult:
    """Send ``frames`` fuzz messages seeded with ``seed`` and check every reply; stops early if
    ``alive(frames_sent)`` turns False (asked every 1000 frames) or a reply never comes.
    ``rate_hz`` > 0 paces the sends at that many frames per second; 0 sends as fast as the
    window allows.
    ``burst_s`` > 0: send for that long, read every reply, pause as long, and so on; the
    windows (``time.monotonic_ns``, from the first send to the last reply) go into the result."""
    rng = random.Random(seed)
    seeds = seed_maps()
    context = zmq.Context()
    fuzzer = Fuzzer(context, endpoint)
    start = time.perf_counter()
    window_start_ns = time.monotonic_ns()
    paused_s = 0.0
    try:
        for count, shot in enumerate(shots(rng, seeds)):
            if count >= frames:
                break
            if count % 1000 == 0 and not alive(count):
                break
            if rate_hz > 0.0:
                ahead_s = start + paused_s + count / rate_hz - time.perf_counter()
                if ahead_s > 0.0:
                    time.sleep(ahead_s)
            if burst_s > 0.0 and time.monotonic_ns() - window_start_ns >= burst_s * 1e9:
                fuzzer.drain()
                fuzzer.result.windows_ns.append((window_start_ns, time.monotonic_ns()))
                time.sleep(burst_s)
                paused_s += burst_s
                window_start_ns = time.monotonic_ns()
            fuzzer.send(shot)
        fuzzer.drain()
        fuzzer.result.windows_ns.append((window_start_ns, time.monotonic_ns()))
    except TimeoutError as exc:
        fuzzer.result.mismatches.append(str(exc))
    finally:
        fuzzer.result.seconds = time.perf_counter() - start - paused_s
        fuzzer.close()
        context.term()
    return fuzzer.result


def send_malicious(endpoint: str, rounds: int, oversized: int) -> dict[str, object]:
    """``rounds`` times every :func:`malicious_frames` frame from one DEALER, each answered by
    ERROR bad_frame (counted), then ``oversized`` frames over 1 MiB, each from a fresh DEALER
    that libzmq disconnects. Returns the counts and what the replies said."""
    frames = malicious_frames()
    context = zmq.Context()
    codes: dict[str, int] = {}
    texts: dict[str, str] = {}
    unanswered = 0
    try:
        sock = dealer(context, endpoint)
        try:
            for _ in range(rounds):
                for name, frame in frames:
                    sock.send(frame)
                    if not sock.poll(int(REPLY_TIMEOUT_S * 1000), zmq.POLLIN):
                        unanswered += 1
                        continue
                    reply = decode(sock.recv())
                    key = f"{name}:{getattr(reply, 'code', type(reply).__name__)}"
                    codes[key] = codes.get(key, 0) + 1
                    texts[name] = getattr(reply, "message", "")
        finally:
            sock.close(0)
        answered_oversized = 0
        for _ in range(oversized):
            big = dealer(context, endpoint)
            try:
                big.send(b"\x00" * (LIBZMQ_MAX_MSG_BYTES + 1))
                if big.poll(200, zmq.POLLIN):
                    answered_oversized += 1
            finally:
                big.close(0)
    finally:
        context.term()
    return {
        "rounds": rounds,
        "frames": rounds * len(frames),
        "unanswered": unanswered,
        "replies": codes,
        "messages": texts,
        "oversized_sent": oversized,
        "oversized_answered": answered_oversized,
    }


def probe(endpoint: str, timeout_s: float = 5.0) -> dict[str, object]:
    """A fresh client's HELLO, then RANGES + DECIDE near the wall: what came back."""
    context = zmq.Context()
    sock = dealer(context, endpoint)
    out: dict[str, object] = {"welcome": False, "heading": None, "mode": None}
    try:
        sock.send(encode(payload.hello(1, 1, "probe")))
        if sock.poll(int(timeout_s * 1000), zmq.POLLIN):
            out["welcome"] = isinstance(decode(sock.recv()), Welcome)
        sock.send(encode(payload.wall_sweep(2, 1)))
        sock.send(encode(payload.decide(3, 1)))
        if sock.poll(int(timeout_s * 1000), zmq.POLLIN):
            reply = decode(sock.recv())
            if isinstance(reply, Heading) and reply.answers == 3:
                out["heading"] = reply.heading_deg
                out["mode"] = reply.mode
    finally:
        sock.close(0)
        context.term()
    return out


def good_client(endpoint: str, rate_hz: float, seconds: float | None) -> dict[str, object]:
    """The well-behaved client: B1's link, HELLO, 50 warm-up cycles, then RANGES + DECIDE at
    ``rate_hz`` for ``seconds`` (None: until stdin closes). Each cycle's latency is taken from
    its intended send time t0 + i / rate (``time.monotonic_ns``, the clock every process on the
    host shares, so the parent can tell which cycles ran while the fuzzer was sending)."""
    from bench.client import SPIN_NS, DecisionClient

    client = DecisionClient(endpoint, timeout_s=1.0)
    intended: list[int] = []
    latencies: list[int | None] = []
    period_ns = round(1e9 / rate_hz)
    try:
        for _ in range(50):
            client.cycle()
        start_ns = time.monotonic_ns()
        deadline_ns = None if seconds is None else start_ns + round(seconds * 1e9)
        index = 0
        while True:
            due_ns = start_ns + index * period_ns
            index += 1
            wait_ns = due_ns - time.monotonic_ns()
            if wait_ns > SPIN_NS:
                time.sleep((wait_ns - SPIN_NS) / 1e9)
            while time.monotonic_ns() < due_ns:
                pass
            answered = client.cycle()
            intended.append(due_ns)
            latencies.append(time.monotonic_ns() - due_ns if answered else None)
            if deadline_ns is not None and due_ns >= deadline_ns:
                break
            if deadline_ns is None and index % 10 == 0 and select.select([sys.stdin], [], [], 0)[0]:
                break
    finally:
        client.close()
    return {"intended_ns": intended, "latencies_ns": latencies}


def split_by_windows(
    intended_ns: list[int], latencies_ns: list[int | None], windows_ns: list[tuple[int, int]]
) -> tuple[list[int | None], list[int | None]]:
    """The good client's cycles (latency, None when unanswered) split by whether their intended
    send time fell inside a fuzz window [start, end): (quiet, under fuzz)."""
    quiet: list[int | None] = []
    loud: list[int | None] = []
    for due_ns, latency_ns in zip(intended_ns, latencies_ns, strict=True):
        inside = any(start <= due_ns < end for start, end in windows_ns)
        (loud if inside else quiet).append(latency_ns)
    return quiet, loud


@dataclass(frozen=True)
class FuzzOptions:
    """Size of the campaign and of the good client's runs."""

    frames: int = 100_000
    seed: int = 1
    rate_hz: float = 100.0
    quiet_seconds: float = 2.0
    """The good client's quiet lead before the first burst."""
    malicious_rounds: int = 300
    oversized: int = 20
    fuzz_rate_hz: float = 0.0
    """Fuzz frames per second; 0: as fast as the reply window allows (B2 saturated)."""
    burst_s: float = 1.0
    """The fuzzer sends for this long, then pauses as long, so the good client's quiet and
    fuzzed cycles interleave over the same minutes of a shared machine."""
    ready_timeout_s: float = 300.0


def _good_summary(latencies_ns: list[int | None]) -> dict[str, object]:
    out: dict[str, object] = dict(stats.latency_stats([x for x in latencies_ns if x is not None]))
    out["cycles"] = len(latencies_ns)
    out["timeouts"] = sum(1 for x in latencies_ns if x is None)
    return out


def _run_good(
    endpoint: str, options: FuzzOptions, log: Path, seconds: float | None
) -> subprocess.Popen[bytes]:
    argv = procs.python_module(
        "bench.fuzz", "good", endpoint, "--rate", repr(options.rate_hz)
    )
    if seconds is not None:
        argv += ["--seconds", repr(seconds)]
    with open(log, "wb") as err:
        return subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=err)


def _finish_good(child: subprocess.Popen[bytes], log: Path, timeout_s: float) -> dict[str, Any]:
    try:
        out, _ = child.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        child.kill()
        child.communicate()
        raise procs.ChildError(f"good client ran over {timeout_s:g} s") from None
    if child.returncode != 0:
        raise procs.ChildError(f"good client exited {child.returncode}:\n{procs.log_tail(log)}")
    return json.loads(out)


def run(options: FuzzOptions) -> dict:
    """The whole campaign against one fresh ``auh-b2``: the ``auh-bench fuzz`` JSON."""
    with tempfile.TemporaryDirectory(prefix="auh-fuzz-") as tmp:
        b2_log = Path(tmp) / "b2.log"
        b2, endpoint = start_loopback_b2(b2_log, options.ready_timeout_s)
        try:
            memory_start = memory_kib(b2.pid)
            good_log = Path(tmp) / "good.log"
            good = _run_good(endpoint, options, good_log, None)
            try:
                # HELLO, warm-up, then a quiet lead before the first burst.
                time.sleep(1.0 + options.quiet_seconds)
                memory_before_fuzz = memory_kib(b2.pid)
                load_before = os.getloadavg()
                rss_trace: list[tuple[int, int]] = []

                def alive(sent: int) -> bool:
                    if procs.exited(b2):
                        return False
                    if sent % 10_000 == 0:
                        rss_trace.append((sent, memory_kib(b2.pid)["VmRSS"]))
                    return True

                campaign = run_campaign(
                    endpoint,
                    options.frames,
                    options.seed,
                    alive,
                    options.fuzz_rate_hz,
                    options.burst_s,
                )
                load_after = os.getloadavg()
            except BaseException:
                good.kill()
                good.communicate()
                raise
            # communicate() closes the client's stdin, which is its signal to stop.
            raw = _finish_good(good, good_log, 120.0)
            memory_after_fuzz = memory_kib(b2.pid)
            sizes = send_malicious(endpoint, options.malicious_rounds, options.oversized)
            memory_after_sizes = memory_kib(b2.pid)
            alive = not procs.exited(b2)
            final = probe(endpoint) if alive else {"welcome": False, "heading": None}
        finally:
            usage = procs.stop(b2)
        with b2_log.open(encoding="utf-8", errors="replace") as lines:
            log_lines = sum(1 for _ in lines)
    quiet, loud = split_by_windows(raw["intended_ns"], raw["latencies_ns"], campaign.windows_ns)
    quiet_s, loud_s = _good_summary(quiet), _good_summary(loud)
    return {
        "frames": campaign.frames,
        "by_kind": campaign.by_kind,
        "replies": campaign.replies,
        "errors": campaign.errors,
        "expected_silent": campaign.expected_silent,
        "mismatch_count": campaign.mismatch_count,
        "mismatches": campaign.mismatches,
        "internal": campaign.internal,
        "internal_frames": campaign.internal_frames,
        "lost": campaign.lost,
        "seconds": campaign.seconds,
        "frames_per_s": campaign.frames / campaign.seconds if campaign.seconds else math.nan,
        "seed": options.seed,
        "fuzz_rate_hz": options.fuzz_rate_hz,
        "loadavg_before": load_before,
        "loadavg_after": load_after,
        "cpus": os.cpu_count(),
        "b2_alive": alive,
        "b2_exit": usage.returncode,
        "b2_log_lines": log_lines,
        "final_probe": final,
        "good_quiet": quiet_s,
        "good_fuzzed": loud_s,
        "p99_ratio": stats.ratio(float(loud_s["p99_us"]), float(quiet_s["p99_us"])),
        "rate_hz": options.rate_hz,
        "bursts": len(campaign.windows_ns),
        "burst_s": options.burst_s,
        "malicious": sizes,
        "rss_kib": {
            "start": memory_start,
            "before_fuzz": memory_before_fuzz,
            "after_fuzz": memory_after_fuzz,
            "after_sizes": memory_after_sizes,
            "during_fuzz": rss_trace,
        },
    }


RSS_TOTAL_KIB = 5 * 1024
"""Goal: B2's VmRSS from before the fuzz to after the malicious sizes grows less than this
(it includes the allocator warming up to the new code paths in the first ~30k frames)."""
RSS_HALF_KIB = 1024
"""Goal: VmRSS growth over the second half of the fuzz (flat once warm)."""
RSS_SIZES_KIB = 2048
"""Goal: VmRSS growth over the malicious sizes."""


def rss_growth_kib(result: dict) -> dict[str, int]:
    """B2's VmRSS growth in KiB: over everything, over the second half of the fuzz (from the
    sample nearest half way to the end of the fuzz), and over the malicious sizes."""
    rss = result["rss_kib"]
    trace = rss["during_fuzz"]
    half = min(trace, key=lambda sample: abs(sample[0] - result["frames"] / 2))[1] if trace else 0
    after_fuzz = rss["after_fuzz"]["VmRSS"]
    return {
        "total": rss["after_sizes"]["VmRSS"] - rss["before_fuzz"]["VmRSS"],
        "second_half": after_fuzz - half if trace else 0,
        "sizes": rss["after_sizes"]["VmRSS"] - after_fuzz,
    }


def goals(result: dict) -> list[tuple[str, object, object, bool]]:
    """(goal, measured, limit, met) for the campaign."""
    growth = rss_growth_kib(result)
    quiet, loud = result["good_quiet"], result["good_fuzzed"]
    answered = bool(result["b2_alive"] and result["final_probe"]["heading"] is not None)
    lost = loud["timeouts"] + quiet["timeouts"]
    return [
        ("B2 alive and answering afterwards", answered, True, answered),
        ("replies that differ from the oracle", result["mismatch_count"], 0,
         result["mismatch_count"] == 0 and result["lost"] == 0),
        ("good client replies lost", lost, 0, lost == 0),
        ("good client p99 fuzzed / quiet", result["p99_ratio"], P99_FACTOR,
         result["p99_ratio"] <= P99_FACTOR),
        ("B2 VmRSS growth, fuzz + sizes, KiB", growth["total"], RSS_TOTAL_KIB,
         growth["total"] < RSS_TOTAL_KIB),
        ("B2 VmRSS growth, 2nd half of fuzz, KiB", growth["second_half"], RSS_HALF_KIB,
         growth["second_half"] < RSS_HALF_KIB),
        ("B2 VmRSS growth, malicious sizes, KiB", growth["sizes"], RSS_SIZES_KIB,
         growth["sizes"] < RSS_SIZES_KIB),
    ]  # fmt: skip


def report(result: dict) -> str:
    """The human table of a fuzz result."""
    quiet, loud = result["good_quiet"], result["good_fuzzed"]
    rss = result["rss_kib"]
    bad = result["malicious"]
    rows = [
        [name, s["n"], s["timeouts"], s["p50_us"], s["p99_us"], s["max_us"]]
        for name, s in (("quiet", quiet), ("under fuzz", loud))
    ]
    mem_rows = [[k, v.get("VmRSS"), v.get("VmHWM")] for k, v in rss.items() if isinstance(v, dict)]
    lines = [
        f"fuzz: {result['frames']} frames (seed {result['seed']}) in {result['seconds']:.1f} s "
        f"= {result['frames_per_s']:.0f} frames/s; {result['replies']} replies checked, "
        f"{result['errors']} ERROR, {result['expected_silent']} needing no reply, "
        f"{result['mismatch_count']} mismatches, {result['internal']} ERROR internal, "
        f"{result['lost']} lost",
        f"kinds: {result['by_kind']}; fuzz rate "
        f"{result['fuzz_rate_hz'] or 'unlimited'}; load average {result['loadavg_before'][0]:.2f}"
        f" before, {result['loadavg_after'][0]:.2f} after ({result['cpus']} CPUs)",
        f"B2 alive: {result['b2_alive']}, final probe {result['final_probe']}, "
        f"{result['b2_log_lines']} log lines",
        "",
        f"good client at {result['rate_hz']:g} Hz, one run: its cycles due while the fuzzer "
        f"sent ({result['bursts']} bursts of {result['burst_s']:g} s) against the others",
        render(["", "n", "lost", "p50 us", "p99 us", "max us"], rows),
        "",
        f"malicious sizes: {bad['frames']} frames, {bad['unanswered']} unanswered, "
        f"replies {bad['replies']}; {bad['oversized_sent']} frames over 1 MiB, "
        f"{bad['oversized_answered']} answered",
        render(["B2 memory", "VmRSS KiB", "VmHWM KiB"], mem_rows),
        "VmRSS KiB during the fuzz (frames sent: KiB): "
        + ", ".join(f"{sent}: {kib}" for sent, kib in rss["during_fuzz"]),
        "",
        render(["goal", "measured", "limit", "met"], [list(g) for g in goals(result)], digits=2),
    ]
    for problem in result["mismatches"]:
        lines.append(f"mismatch: {problem}")
    for problem in result["internal_frames"]:
        lines.append(f"internal: {problem}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.fuzz", description=__doc__)
    sub = parser.add_subparsers(dest="mode")
    good = sub.add_parser("good", help="(internal) the well-behaved client")
    good.add_argument("endpoint")
    good.add_argument("--rate", type=float, default=100.0)
    good.add_argument("--seconds", type=float)
    parser.add_argument("--frames", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--rate", type=float, default=100.0, help="good client's rate, Hz")
    parser.add_argument("--quiet-seconds", type=float, default=2.0)
    parser.add_argument("--burst-seconds", type=float, default=1.0)
    parser.add_argument("--fuzz-rate", type=float, default=0.0, help="frames/s, 0: unlimited")
    parser.add_argument("--json", type=Path, metavar="FILE")
    args = parser.parse_args(argv)
    if args.mode == "good":
        json.dump(good_client(args.endpoint, args.rate, args.seconds), sys.stdout)
        sys.stdout.write("\n")
        return 0
    from bench import cli as bench

    forwarded = ["fuzz", "--frames", str(args.frames), "--seed", str(args.seed)]
    forwarded += ["--rate", repr(args.rate), "--quiet-seconds", repr(args.quiet_seconds)]
    forwarded += ["--fuzz-rate", repr(args.fuzz_rate), "--burst-seconds", repr(args.burst_seconds)]
    if args.json is not None:
        forwarded += ["--json", str(args.json)]
    return bench.main(forwarded)


if __name__ == "__main__":
    raise SystemExit(main())
