"""protocol.transport: a real DEALER <-> ROUTER exchange on a random loopback port."""

from __future__ import annotations

import contextlib

import zmq

import protocol
from protocol import transport


def test_dealer_router_exchange_on_a_random_port_leaves_no_socket_open() -> None:
    """GIVEN a ROUTER on port 0 and a DEALER connected to it
    WHEN the dealer sends a DECIDE and the router answers a HEADING naming its seq
    THEN the dealer gets that HEADING, and closing the context leaves no socket open."""
    context = zmq.Context()
    server = transport.router(context, "tcp://127.0.0.1:0")
    endpoint = transport.bound_endpoint(server)
    client = transport.dealer(context, endpoint)
    try:
        assert endpoint.startswith("tcp://127.0.0.1:") and not endpoint.endswith(":0")
        request = protocol.Decide(41, 1, 0.0, 0.0, 0.0, 0.0, 10.0, 0.8)
        client.send(protocol.encode(request))
        assert server.poll(5000), "router got nothing"
        routing_id, frame = server.recv_multipart()
        received = protocol.decode(frame)
        assert received == request
        reply = protocol.Heading(1, 2, received.seq, 0.0, "free", 1.5)
        server.send_multipart([routing_id, protocol.encode(reply)])
        assert client.poll(5000), "dealer got nothing"
        assert protocol.decode(client.recv()) == reply
        for sock in (server, client):
            assert sock.getsockopt(zmq.LINGER) == 0
            assert sock.getsockopt(zmq.HEARTBEAT_IVL) == transport.LinkOptions().heartbeat_ivl_ms
    finally:
        client.close()
        server.close()
        context.term()  # blocks if any socket were left open
    assert client.closed and server.closed


def test_a_dealer_with_no_router_never_blocks_on_send() -> None:
    """A lost B2 must never wedge B1: a NOBLOCK send with nobody there returns or raises Again."""
    context = zmq.Context()
    port = transport.free_tcp_port()
    client = transport.dealer(context, f"tcp://127.0.0.1:{port}")
    try:
        with contextlib.suppress(zmq.Again):
            client.send(protocol.encode(protocol.Heartbeat(1, 1)), zmq.NOBLOCK)
        assert client.poll(50) == 0
    finally:
        client.close()
        context.term()
