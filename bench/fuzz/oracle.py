"""The oracle: the reply B2 must give to each fuzz message, derived from :func:`protocol.decode`
of the same frame, and the check of a reply against it (pure)."""

from __future__ import annotations

from dataclasses import dataclass

from protocol import (
    PROTOCOL_VERSION,
    TYPE_NAMES,
    Decide,
    Error,
    Heading,
    Heartbeat,
    Hello,
    ProtocolError,
    Ranges,
    Welcome,
    decode,
    decode_versioned,
)

REPLY_TIMEOUT_S = 5.0
"""Longest wait for an expected reply before B2 counts as hung."""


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
    version: int = PROTOCOL_VERSION
    """The protocol version of the reply: a valid request's own (B2 answers v2 in v2), else
    the version B2 sends."""


NO_REPLY = Expect(())


def expect(parts: tuple[bytes, ...], has_session: bool) -> Expect:
    """B2's reply to ``parts`` from a client that has (or has not) a session, by the protocol:
    a bad frame -> ERROR with the decoder's code and message answering its seq when readable;
    HELLO -> WELCOME or ERROR refused; DECIDE -> HEADING (or ERROR refused, with its own
    ``safety_distance_m``) and RANGES -> nothing (both ERROR
    no_session without a session); HEARTBEAT -> HEARTBEAT; ERROR -> nothing; B2's own types ->
    ERROR unexpected."""
    if len(parts) != 1:
        text = f"frame: expected one frame per message, got {len(parts)}"
        return Expect(("ERROR",), None, "bad_frame", text)
    try:
        v, message = decode_versioned(parts[0])
    except ProtocolError as exc:
        return Expect(("ERROR",), exc.seq, exc.code, exc.message[:1000])
    if isinstance(message, Hello):
        return Expect(("WELCOME", "ERROR"), message.seq, version=v)
    if isinstance(message, Decide):
        if has_session and message.safety_distance_m is not None:
            # Refused when above the session's d_s, which a fuzzed HELLO may have set to anything.
            return Expect(("HEADING", "ERROR"), message.seq, "refused", internal_ok=True, version=v)
        if has_session:
            return Expect(("HEADING",), message.seq, internal_ok=True, version=v)
        return Expect(("ERROR",), message.seq, "no_session", version=v)
    if isinstance(message, Heartbeat):
        return Expect(("HEARTBEAT",), version=v)
    if isinstance(message, Ranges):
        if has_session:
            return Expect(
                ("ERROR",), message.seq, "internal", internal_ok=True, optional=True, version=v
            )
        return Expect(("ERROR",), message.seq, "no_session", version=v)
    if isinstance(message, Error):
        return NO_REPLY
    return Expect(("ERROR",), message.seq, "unexpected", version=v)


def check_reply(wanted: Expect, frame: bytes) -> str | None:
    """None when ``frame`` is the reply ``wanted`` describes, else what is wrong with it."""
    try:
        version, reply = decode_versioned(frame)
    except ProtocolError as exc:
        return f"B2 sent a bad frame: {exc}"
    name = TYPE_NAMES[type(reply)]
    if version != wanted.version:
        return f"{name} in protocol v{version}, expected v{wanted.version}"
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
