"""controller_b1.link: what B1 puts on the wire, checked on a real ROUTER."""

from __future__ import annotations

import logging
import os
import time
from pathlib import Path

import pytest
import zmq

import protocol
from controller_b1.link import B2Link, HelloParams, wire_bearings
from protocol import transport
from protocol.security import ClientCurve


def test_bearings_are_wrapped_into_the_wire_range() -> None:
    assert list(wire_bearings([-1.0, 359.99999, 10.0, 360.0])) == [359.0, 0.0, 10.0, 0.0]
    assert list(wire_bearings([0.0, 90.5])) == [0.0, 90.5]


def test_a_sweep_reaches_b2_as_one_ranges_frame_and_a_decide_names_its_seq() -> None:
    """GIVEN a B1 link to a real ROUTER WHEN it says HELLO, streams a 360-ping sweep and asks
    for a decision THEN the ROUTER decodes exactly those values, in that order, from one routing
    id that B1 chose itself; a DECIDE given its own d_s carries it (v4), one without does not."""
    context = zmq.Context()
    server = transport.router(context, "tcp://127.0.0.1:0")  # plaintext: loopback only
    link = B2Link(
        transport.bound_endpoint(server), HelloParams(1.0, 2.0, 15.0, 360, 30.0), context=context
    )
    try:
        link.hello()
        bearings = [float(i) for i in range(360)]
        ranges = [6.0 if i < 20 else protocol.no_echo_m(15.0) for i in range(360)]
        assert link.ranges(1.0, 2.0, 359.9999999, 15.0, bearings, ranges)
        seq, _ = link.decide(1.0, 2.0, 10.0, (1.0, 30.0), 0.3)
        passage, _ = link.decide(1.0, 2.0, 10.0, (1.0, 30.0), 0.3, safety_distance_m=1.25)
        got = []
        for _ in range(4):
            assert server.poll(5000)
            routing_id, frame = server.recv_multipart()
            got.append((routing_id, protocol.decode(frame)))
        ids = {routing_id for routing_id, _ in got}
        assert len(ids) == 1 and next(iter(ids)).startswith(b"auh-b1-")
        hello, sweep, decide, lowered = (message for _, message in got)
        assert isinstance(hello, protocol.Hello) and hello.seq == link.hello_seq
        assert isinstance(sweep, protocol.Ranges)
        assert list(sweep.bearings_deg) == bearings and list(sweep.ranges_m) == ranges
        assert sweep.heading_deg == 0.0
        assert isinstance(decide, protocol.Decide) and decide.seq == seq
        assert decide.safety_distance_m is None  # the session's d_s
        assert isinstance(lowered, protocol.Decide) and lowered.seq == passage
        assert lowered.safety_distance_m == 1.25
        assert (decide.target_x_m, decide.target_y_m, decide.speed_mps) == pytest.approx(
            (1.0, 30.0, 0.3)
        )
    finally:
        link.close()
        server.close()
        context.term()


def test_held_ranges_reach_b2_in_order_before_the_next_other_message_or_wait() -> None:
    """GIVEN a lockstep link that holds up to 3 RANGES WHEN it streams 5 pings, asks for a
    decision and streams one more THEN B2 gets the first 3 at once, the other 2 just before the
    DECIDE, all in order and counted as sent, and the last one when B1 waits for an answer; the
    link's I/O thread runs as a batch thread."""
    context = zmq.Context()
    server = transport.router(context, "tcp://127.0.0.1:0")
    params = HelloParams(1.0, 2.0, 15.0, 360, 30.0)
    link = B2Link(transport.bound_endpoint(server), params, hold_ranges=3, batch_io=True)

    def frames() -> list[protocol.Message]:
        got = []
        while server.poll(300):
            got.append(protocol.decode(server.recv_multipart()[1]))
        return got

    def xs(messages: list[protocol.Message]) -> list[float]:
        return [m.x_m for m in messages if isinstance(m, protocol.Ranges)]

    try:
        link.hello()
        assert [type(m) for m in frames()] == [protocol.Hello]
        pings = [link.ranges(float(i), 0.0, 0.0, 15.0, (0.0,), (5.0,)) for i in range(2)]
        assert pings == [True, True] and frames() == []
        link.ranges(2.0, 0.0, 0.0, 15.0, (0.0,), (5.0,))
        assert xs(frames()) == [0.0, 1.0, 2.0]
        for i in (3, 4):
            link.ranges(float(i), 0.0, 0.0, 15.0, (0.0,), (5.0,))
        seq, _ = link.decide(5.0, 0.0, 0.0, (5.0, 10.0), 0.5)
        got = frames()
        assert [type(m) for m in got] == [protocol.Ranges, protocol.Ranges, protocol.Decide]
        assert xs(got) == [3.0, 4.0] and got[2].seq == seq
        link.ranges(6.0, 0.0, 0.0, 15.0, (0.0,), (5.0,))
        assert link.receive(0.0) == [] and frames() == []
        assert link.receive(0.01) == []
        assert xs(frames()) == [6.0]
        assert link.counters.sent == 8 and link.counters.unsent == 0
        if hasattr(os, "SCHED_BATCH"):
            # The link's own context's I/O thread (the ROUTER's context has one too).
            threads = Path(f"/proc/{os.getpid()}/task")
            policies = [
                os.sched_getscheduler(int(task.name))
                for task in threads.iterdir()
                if (task / "comm").read_text().strip().startswith("ZMQbg/IO")
            ]
            assert os.SCHED_BATCH in policies
    finally:
        link.close()
        server.close()
        context.term()


def test_the_beam_width_rides_in_hello_and_pings_travel_as_fans() -> None:
    """GIVEN a B1 link whose sounder is 10 deg wide WHEN it says HELLO, streams one ping at a
    bearing just under 360 deg and a 5-ping sweep 2 deg apart from 358 deg THEN B2 reads the
    width in HELLO, the ping as a fan of one at its float32 bearing wrapped into [0, 360)
    (exactly the bearing a v1 array would have carried), and the sweep as a start and a step
    whose bearings wrap past north."""
    context = zmq.Context()
    server = transport.router(context, "tcp://127.0.0.1:0")
    params = HelloParams(1.0, 2.0, 15.0, 360, 30.0, beam_width_deg=10.0)
    link = B2Link(transport.bound_endpoint(server), params, context=context)
    try:
        link.hello()
        assert link.ranges(1.0, 2.0, 0.0, 15.0, (-0.5,), (4.0,))
        assert link.sweep(1.0, 2.0, 0.0, 15.0, 358.0, 2.0, [5.0] * 5)
        got = []
        for _ in range(3):
            assert server.poll(5000)
            got.append(protocol.decode(server.recv_multipart()[1]))
        hello, one, fan = got
        assert isinstance(hello, protocol.Hello) and hello.beam_width_deg == 10.0
        assert isinstance(one, protocol.Ranges) and one.fan
        assert (one.bearing_start_deg, one.bearing_step_deg) == (359.5, 0.0)
        assert list(protocol.ranges_bearings(one)) == list(wire_bearings([-0.5]))
        assert isinstance(fan, protocol.Ranges) and fan.fan
        assert list(protocol.ranges_bearings(fan)) == [358.0, 0.0, 2.0, 4.0, 6.0]
    finally:
        link.close()
        server.close()
        context.term()


def test_a_curve_handshake_that_never_completes_is_explained_and_retried_on_a_new_socket(
    caplog: pytest.LogCaptureFixture,
) -> None:
    """GIVEN a CURVE link pinned to a key that is not B2's (so every handshake fails) WHEN HELLOs
    go unanswered THEN check_handshake says nothing below ``after_hellos``, then explains once
    (endpoint, counts, the pinned key's file and our public key), keeps quiet for ``repeat_ns``
    and explains again after it; having seen a failed handshake it reopens the socket (libzmq
    never retries a refused one)."""
    context = zmq.Context()
    server = context.socket(zmq.ROUTER)
    server.setsockopt(zmq.LINGER, 0)
    b2_public, b2_secret = zmq.curve_keypair()
    server.curve_server = True
    server.curve_publickey, server.curve_secretkey = b2_public, b2_secret
    endpoint = f"tcp://127.0.0.1:{server.bind_to_random_port('tcp://127.0.0.1')}"
    public, secret = zmq.curve_keypair()
    wrong_public, _ = zmq.curve_keypair()
    link = B2Link(
        endpoint,
        HelloParams(1.0, 2.0, 15.0, 360, 30.0),
        context=context,
        curve=ClientCurve(public, secret, wrong_public),
    )
    try:
        link.hello()
        with caplog.at_level(logging.ERROR, logger="auh-b1"):
            assert not link.check_handshake(1_000, 2, 10_000, "/keys/b2.key")
            link.hello()
            until = time.monotonic() + 10.0
            while link.poll_handshake().failed == 0 and time.monotonic() < until:
                time.sleep(0.02)
            assert link.handshake.failed >= 1
            socket = link._sock
            assert link.check_handshake(2_000, 2, 10_000, "/keys/b2.key")
            assert link._sock is not socket  # a fresh socket after the failed handshake
            assert not link.check_handshake(11_999, 2, 10_000, "/keys/b2.key")
            assert link.check_handshake(12_000, 2, 10_000, "/keys/b2.key")
        lines = [r.getMessage() for r in caplog.records if "CURVE handshake" in r.getMessage()]
        assert len(lines) == 2
        assert lines[0].startswith(f"CURVE handshake with B2 at {endpoint} not completing: ")
        assert "2 HELLOs unanswered" in lines[0]
        assert "check security.server_key (/keys/b2.key)" in lines[0]
        assert f"allows our key {public.decode()}; refusing to proceed: holding" in lines[0]
    finally:
        link.close()
        server.close()
        context.term()


def test_a_plaintext_link_has_no_handshake_to_explain() -> None:
    context = zmq.Context()
    link = B2Link("tcp://127.0.0.1:9", HelloParams(1.0, 2.0, 15.0, 360, 30.0), context=context)
    try:
        for _ in range(3):
            link.hello()
        assert not link.check_handshake(1_000, 1, 0, "unused")
    finally:
        link.close()
        context.term()
