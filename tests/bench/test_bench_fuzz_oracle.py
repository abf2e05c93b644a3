"""bench.fuzz.oracle: the reply each frame must get, and the check of a reply against it."""

from __future__ import annotations

import dataclasses

import msgpack

from bench import payload
from bench.fuzz import oracle
from protocol import Error, Heading, Heartbeat, Welcome, encode


def test_a_multipart_message_must_get_bad_frame_naming_its_parts() -> None:
    """GIVEN a message of two frames WHEN the oracle is asked THEN the reply must be ERROR
    bad_frame, not attributable, with the decoder's text."""
    wanted = oracle.expect((b"\x80", b"x"), has_session=False)
    assert wanted == oracle.Expect(
        ("ERROR",), None, "bad_frame", "frame: expected one frame per message, got 2"
    )


def test_each_valid_type_gets_the_reply_protocol_v1_gives_it() -> None:
    """GIVEN one valid frame of each type a client may send, with and without a session
    WHEN the oracle is asked
    THEN HELLO -> WELCOME or refusal; DECIDE -> HEADING (ERROR no_session without a session);
    RANGES -> nothing, optionally ERROR internal; HEARTBEAT -> HEARTBEAT; ERROR -> nothing;
    B2's own HEADING -> ERROR unexpected."""
    hello = encode(payload.hello(4, 0))
    decide = encode(payload.decide(5, 0))
    ranges = encode(payload.wall_sweep(6, 0))
    assert oracle.expect((hello,), False) == oracle.Expect(("WELCOME", "ERROR"), 4)
    assert oracle.expect((decide,), True) == oracle.Expect(("HEADING",), 5, internal_ok=True)
    assert oracle.expect((decide,), False) == oracle.Expect(("ERROR",), 5, "no_session")
    with_session = oracle.expect((ranges,), True)
    assert (with_session.optional, with_session.internal_ok, with_session.answers) == (
        True,
        True,
        6,
    )
    assert oracle.expect((encode(Heartbeat(7, 0)),), True) == oracle.Expect(("HEARTBEAT",))
    assert oracle.expect((encode(Error(8, 0, None, "internal", "")),), True) == oracle.NO_REPLY
    heading = encode(Heading(9, 0, 1, 10.0, "avoiding", 1.0))
    assert oracle.expect((heading,), True) == oracle.Expect(("ERROR",), 9, "unexpected")


def test_check_reply_says_what_is_wrong_with_a_reply() -> None:
    """GIVEN the expectation of a DECIDE seq 5 with a session
    WHEN replies arrive: the right HEADING, one answering seq 4, a WELCOME, ERROR internal for 5
    THEN the first and the internal error pass and the others are named."""
    wanted = oracle.expect((encode(payload.decide(5, 0)),), True)
    assert oracle.check_reply(wanted, encode(Heading(1, 0, 5, 10.0, "avoiding", 1.0))) is None
    wrong_seq = oracle.check_reply(wanted, encode(Heading(1, 0, 4, 10.0, "avoiding", 1.0)))
    assert wrong_seq == "HEADING answers 4, expected 5"
    welcome = oracle.check_reply(wanted, encode(Welcome(1, 0, 5, {})))
    assert (
        welcome is not None and welcome.startswith("got WELCOME") and "expected HEADING" in welcome
    )
    assert oracle.check_reply(wanted, encode(Error(1, 0, 5, "internal", "boom"))) is None
    assert oracle.check_reply(wanted, b"\xc1") is not None


def test_error_frames_give_their_code_and_text_and_welcome_opens_a_session() -> None:
    """GIVEN an ERROR, a WELCOME and a non-frame WHEN read THEN only the ERROR has a code and a
    text, and only the WELCOME opens a session."""
    error = encode(Error(1, 0, 3, "bad_frame", "frame: not msgpack"))
    welcome = encode(Welcome(2, 0, 1, {}))
    assert (oracle.error_code(error), oracle.error_text(error)) == (
        "bad_frame",
        "frame: not msgpack",
    )
    assert (oracle.error_code(welcome), oracle.error_text(welcome)) == (None, "")
    assert (oracle.error_code(b"\xc1"), oracle.error_text(b"\xc1")) == (None, "")
    assert oracle.opens_session(welcome)
    assert not oracle.opens_session(error)
    assert not oracle.opens_session(b"\xc1")


def test_a_v2_request_must_be_answered_in_v2_and_an_unreadable_one_in_v4() -> None:
    """GIVEN a valid v2 DECIDE and a frame of version 1 WHEN the oracle is asked THEN the HEADING
    must say v 2 (a v4 one is named), and the ERROR bad_version v 4, the version B2 sends."""
    v2_decide = msgpack.packb({**msgpack.unpackb(encode(payload.decide(5, 0))), "v": 2})
    wanted = oracle.expect((v2_decide,), True)
    assert wanted.version == 2
    heading = Heading(1, 0, 5, 10.0, "avoiding", 1.0)
    assert oracle.check_reply(wanted, encode(heading, version=2)) is None
    assert oracle.check_reply(wanted, encode(heading)) == "HEADING in protocol v4, expected v2"
    v1 = msgpack.packb({**msgpack.unpackb(encode(payload.decide(6, 0))), "v": 1})
    refusal = oracle.expect((v1,), True)
    assert (refusal.code, refusal.version) == ("bad_version", 4)


def test_a_decide_with_its_own_safety_distance_may_be_refused_but_nothing_else() -> None:
    """GIVEN a v4 DECIDE seq 5 with its own d_s, from a client with a session (whose HELLO the
    fuzzer may have given any d_s) THEN a HEADING answering 5 or ERROR refused answering 5
    passes, and ERROR bad_frame is named."""
    lowered = dataclasses.replace(payload.decide(5, 0), safety_distance_m=1.25)
    wanted = oracle.expect((encode(lowered),), True)
    assert oracle.check_reply(wanted, encode(Heading(1, 0, 5, 10.0, "avoiding", 1.0))) is None
    assert oracle.check_reply(wanted, encode(Error(1, 0, 5, "refused", "above d_s"))) is None
    wrong = oracle.check_reply(wanted, encode(Error(1, 0, 5, "bad_frame", "no")))
    assert wrong == "ERROR code bad_frame, expected refused: no"
