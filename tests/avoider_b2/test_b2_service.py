"""avoider_b2.service.B2Service: the protocol handling of auh-b2, frames in, frames out.

No sockets here; the real process over TCP is in test_b2_process.py.
"""

from __future__ import annotations

from dataclasses import replace

import msgpack
import pytest
from b2_world import Circle, decide, hello, sweep

from avoider_b2.config import B2Config
from avoider_b2.service import B2Service
from protocol import (
    Decide,
    Error,
    Heading,
    Heartbeat,
    Hello,
    Message,
    Welcome,
    decode,
    encode,
)
from protocol.messages import PROTOCOL_VERSION

ALICE, BOB = b"\x00alice", b"\x00bob"


def _ask(service: B2Service, client: bytes, message: Message, now_s: float = 0.0) -> Message | None:
    reply = service.handle(client, [encode(message)], now_s, 123)
    return None if reply is None else decode(reply)


def test_hello_ranges_decide_gets_a_heading_answering_the_decide() -> None:
    """GIVEN a new client
    WHEN it says HELLO (seq 1), sends a sweep with a post ahead (no reply) and DECIDE seq 9
    THEN WELCOME answers 1 with the VFH+ parameters, RANGES gets nothing back, and HEADING
    answers 9 avoiding the post."""
    service = B2Service(B2Config())
    welcome = _ask(service, ALICE, hello(seq=1))
    assert isinstance(welcome, Welcome) and welcome.answers == 1
    assert welcome.params["r_rs_m"] == 6.0 and welcome.params["tau_high"] == 200.0
    assert _ask(service, ALICE, sweep(0.0, 0.0, [Circle(0.0, 8.0, 1.0)], seq=2)) is None
    heading = _ask(service, ALICE, decide(0.0, 0.0, 0.0, 60.0, seq=9))
    assert isinstance(heading, Heading) and heading.answers == 9
    assert heading.mode == "avoiding" and heading.heading_deg not in (None, 0.0)
    assert heading.stamp_ns == 123


def test_each_client_has_its_own_session() -> None:
    """GIVEN two clients that both said HELLO, only one of which saw a post ahead
    WHEN both decide towards north THEN one avoids and the other goes free; a HELLO again
    starts that client afresh (its grid forgotten)."""
    service = B2Service(B2Config())
    for client in (ALICE, BOB):
        _ask(service, client, hello())
    _ask(service, ALICE, sweep(0.0, 0.0, [Circle(0.0, 8.0, 1.0)]))
    alice = _ask(service, ALICE, decide(0.0, 0.0, 0.0, 60.0))
    bob = _ask(service, BOB, decide(0.0, 0.0, 0.0, 60.0))
    assert isinstance(alice, Heading) and isinstance(bob, Heading)
    assert (alice.mode, bob.mode) == ("avoiding", "free")
    _ask(service, ALICE, hello())
    again = _ask(service, ALICE, decide(0.0, 0.0, 0.0, 60.0))
    assert isinstance(again, Heading) and again.mode == "free"


@pytest.mark.parametrize("kind", ["ranges", "decide"])
def test_ranges_or_decide_without_hello_is_no_session(kind: str) -> None:
    """GIVEN a client that never said HELLO WHEN it sends RANGES or DECIDE (seq 4)
    THEN ERROR no_session answers seq 4 and says what to do."""
    message = sweep(0.0, 0.0, [], seq=4) if kind == "ranges" else decide(0, 0, 0, 9, seq=4)
    error = _ask(B2Service(B2Config()), ALICE, message)
    assert isinstance(error, Error)
    assert (error.code, error.answers) == ("no_session", 4)
    assert error.message == f"{kind.upper()}: no session for this client; send HELLO first"


def test_an_impossible_hello_is_refused() -> None:
    """GIVEN a HELLO asking for 7 sectors (360 / 7 is not whole)
    WHEN served THEN ERROR refused names the field and why, and no session exists."""
    service = B2Service(B2Config())
    error = _ask(service, ALICE, hello(sectors=7, seq=3))
    assert isinstance(error, Error) and (error.code, error.answers) == ("refused", 3)
    assert error.message == (
        "HELLO.sectors: 7 does not divide 360 (VFH+ needs whole sectors of 360/n degrees)"
    )
    assert len(service.sessions) == 0


def test_a_decide_asking_for_more_than_the_sessions_safety_distance_is_refused() -> None:
    """GIVEN a session with d_s 5 m WHEN a v4 DECIDE (seq 9) asks for d_s 6 m THEN ERROR refused
    answers seq 9 and says why; the next DECIDE, asking for 1 m, gets its HEADING."""
    service = B2Service(B2Config())
    _ask(service, ALICE, hello())
    error = _ask(service, ALICE, replace(decide(0.0, 0.0, 0.0, 60.0, seq=9), safety_distance_m=6.0))
    assert isinstance(error, Error) and (error.code, error.answers) == ("refused", 9)
    assert error.message == (
        "DECIDE.safety_distance_m: 6 m is more than this session's 5 m "
        "(HELLO.safety_distance_m); a DECIDE may only lower it"
    )
    lower = replace(decide(0.0, 0.0, 0.0, 60.0, seq=10), safety_distance_m=1.0)
    heading = _ask(service, ALICE, lower)
    assert isinstance(heading, Heading) and heading.answers == 10


@pytest.mark.parametrize(
    ("frames", "code", "answers", "message"),
    [
        ([b"\xc1garbage"], "bad_frame", None, "frame: not msgpack (FormatError)"),
        (
            [msgpack.packb({"v": PROTOCOL_VERSION, "t": "DECIDE", "seq": 5, "stamp_ns": 0})],
            "bad_frame",
            5,
            "DECIDE.x_m: missing",
        ),
        (
            [msgpack.packb({"v": 1, "t": "HELLO", "seq": 6, "stamp_ns": 0})],
            "bad_version",
            6,
            "v: protocol version 1, this side speaks 2, 3 and 4",
        ),
        ([b"one", b"two"], "bad_frame", None, "frame: expected one frame per message, got 2"),
    ],
)
def test_bad_frames_get_an_error_and_the_next_request_is_served(
    frames: list[bytes], code: str, answers: int | None, message: str
) -> None:
    """GIVEN a client with a session
    WHEN it sends a frame that is not valid protocol v1
    THEN ERROR carries the decoder's code and exact message, answering the seq when readable,
    and the client's next DECIDE is answered as usual."""
    service = B2Service(B2Config())
    _ask(service, ALICE, hello())
    reply = service.handle(ALICE, frames, 0.0, 0)
    assert reply is not None
    error = decode(reply)
    assert isinstance(error, Error)
    assert (error.code, error.answers, error.message) == (code, answers, message)
    heading = _ask(service, ALICE, decide(0.0, 0.0, 0.0, 60.0, seq=8))
    assert isinstance(heading, Heading) and heading.answers == 8


def test_an_internal_fault_is_an_error_and_serving_goes_on(monkeypatch: pytest.MonkeyPatch) -> None:
    """GIVEN a session whose decision raises an unexpected exception once
    WHEN the client sends DECIDE seq 11, then seq 12
    THEN 11 gets ERROR internal naming the exception and 12 a HEADING."""
    service = B2Service(B2Config())
    _ask(service, ALICE, hello())
    session = service.sessions.get(ALICE, 0.0)
    assert session is not None
    real = session.avoider.decide
    calls = []

    def flaky(message: Decide, *, seq: int = 0, stamp_ns: int = 0) -> Heading:
        calls.append(1)
        if len(calls) == 1:
            raise RuntimeError("grid on fire")
        return real(message, seq=seq, stamp_ns=stamp_ns)

    monkeypatch.setattr(session.avoider, "decide", flaky)
    error = _ask(service, ALICE, decide(0.0, 0.0, 0.0, 60.0, seq=11))
    assert isinstance(error, Error) and (error.code, error.answers) == ("internal", 11)
    assert error.message == "DECIDE: RuntimeError: grid on fire"
    heading = _ask(service, ALICE, decide(0.0, 0.0, 0.0, 60.0, seq=12))
    assert isinstance(heading, Heading) and heading.answers == 12


def test_heartbeats_are_answered_and_messages_b2_sends_are_unexpected() -> None:
    """GIVEN any client WHEN it sends HEARTBEAT, then a HEADING (which only B2 sends), then an
    ERROR THEN HEARTBEAT comes back, the HEADING gets ERROR unexpected, and the ERROR gets no
    reply (two sides must never trade errors forever)."""
    service = B2Service(B2Config())
    assert isinstance(_ask(service, ALICE, Heartbeat(3, 0)), Heartbeat)
    error = _ask(service, ALICE, Heading(4, 0, 1, 0.0, "free", 1.0))
    assert isinstance(error, Error)
    assert (error.code, error.answers, error.message) == (
        "unexpected",
        4,
        "HEADING: B2 sends HEADING, it does not take it",
    )
    assert _ask(service, ALICE, Error(5, 0, None, "internal", "boom")) is None


def test_the_session_table_is_bounded_in_count_and_idle_time() -> None:
    """GIVEN max_sessions = 3 and session_idle_s = 10
    WHEN five clients say HELLO one second apart, client 4 keeps talking, and time passes
    THEN only the three most recent sessions are kept; after 10 s of silence the quiet ones
    expire while the talking one stays; the evicted client gets no_session."""
    service = B2Service(B2Config(max_sessions=3, session_idle_s=10.0))
    clients = [bytes([0, i]) for i in range(5)]
    for t, client in enumerate(clients):
        assert isinstance(_ask(service, client, hello(), now_s=float(t)), Welcome)
    assert len(service.sessions) == 3
    evicted = _ask(service, clients[0], decide(0, 0, 0, 9, seq=2), now_s=5.0)
    assert isinstance(evicted, Error) and evicted.code == "no_session"
    _ask(service, clients[3], Heartbeat(1, 0), now_s=12.0)
    service.expire(14.5)
    assert len(service.sessions) == 1
    assert isinstance(_ask(service, clients[3], decide(0, 0, 0, 9), now_s=15.0), Heading)


def test_hello_values_the_codec_rejects_never_reach_the_avoider() -> None:
    """GIVEN a HELLO frame with a negative vehicle radius
    WHEN served THEN the decoder's ERROR names the field and no session is opened."""
    raw = msgpack.unpackb(encode(Hello(1, 0, "b1", 1.0, 5.0, 15.0, 360, 30.0)))
    raw["vehicle_radius_m"] = -1.0
    service = B2Service(B2Config())
    reply = service.handle(ALICE, [msgpack.packb(raw)], 0.0, 0)
    assert reply is not None
    error = decode(reply)
    assert isinstance(error, Error) and error.code == "bad_frame"
    assert error.message == "HELLO.vehicle_radius_m: expected a number > 0, got -1.0"
    assert len(service.sessions) == 0
