"""controller_b1.link: what B1 puts on the wire, checked on a real ROUTER."""

from __future__ import annotations

import pytest
import zmq

import protocol
from controller_b1.link import B2Link, HelloParams, wire_bearings
from protocol import transport


def test_bearings_are_wrapped_into_the_wire_range() -> None:
    assert list(wire_bearings([-1.0, 359.99999, 10.0, 360.0])) == [359.0, 0.0, 10.0, 0.0]
    assert list(wire_bearings([0.0, 90.5])) == [0.0, 90.5]


def test_a_sweep_reaches_b2_as_one_ranges_frame_and_a_decide_names_its_seq() -> None:
    """GIVEN a B1 link to a real ROUTER WHEN it says HELLO, streams a 360-ping sweep and asks
    for a decision THEN the ROUTER decodes exactly those values, in that order, from one routing
    id that B1 chose itself."""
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
        got = []
        for _ in range(3):
            assert server.poll(5000)
            routing_id, frame = server.recv_multipart()
            got.append((routing_id, protocol.decode(frame)))
        ids = {routing_id for routing_id, _ in got}
        assert len(ids) == 1 and next(iter(ids)).startswith(b"auh-b1-")
        hello, sweep, decide = (message for _, message in got)
        assert isinstance(hello, protocol.Hello) and hello.seq == link.hello_seq
        assert isinstance(sweep, protocol.Ranges)
        assert list(sweep.bearings_deg) == bearings and list(sweep.ranges_m) == ranges
        assert sweep.heading_deg == 0.0
        assert isinstance(decide, protocol.Decide) and decide.seq == seq
        assert (decide.target_x_m, decide.target_y_m, decide.speed_mps) == pytest.approx(
            (1.0, 30.0, 0.3)
        )
    finally:
        link.close()
        server.close()
        context.term()
