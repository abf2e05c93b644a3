"""Malicious sizes: frames built to make a decoder allocate, recurse or wait, and the sender that
fires them at B2 and counts what comes back."""

from __future__ import annotations

import struct

import zmq

from bench.fuzz.mutator import pack, seed_maps
from bench.fuzz.oracle import REPLY_TIMEOUT_S
from protocol import MAX_FRAME_BYTES, decode
from protocol.transport import dealer

LIBZMQ_MAX_MSG_BYTES = 1024 * 1024
"""The link's MAXMSGSIZE (protocol.transport.LinkOptions): a bigger frame drops the connection."""


def _declared(prefix: int, length: int, body: bytes = b"") -> bytes:
    return bytes([prefix]) + struct.pack(">I", length) + body


def malicious_frames() -> list[tuple[str, bytes]]:
    """Frames under libzmq's 1 MiB limit that must be refused cheaply: over 64 KiB, deep
    nesting, and str/bin/array/map headers declaring up to 4 GiB that is not there (alone and
    inside an otherwise valid RANGES)."""
    ranges = pack(seed_maps()[1])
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
