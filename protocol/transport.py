"""ZeroMQ socket setup for the B1-B2 link: B2 binds a ROUTER, B1 connects a DEALER.

Why these patterns: a DEALER never waits for a reply before it may send again, so a lost HEADING
cannot wedge B1 (REQ/REP lock-step would), and a ROUTER serves many B1 sessions, each keyed by its
routing id. Every option that matters is set explicitly here, so both boards agree and the README's
table is the truth:

====================  =========  =======================================================
option                default    why
====================  =========  =======================================================
LINGER                0 ms       close never blocks on unsent frames; stale commands are
                                 worse than none
SNDHWM / RCVHWM       100        bounded queues: a stalled peer costs memory only to here;
                                 beyond it ROUTER drops and DEALER send would block, so B1
                                 sends with NOBLOCK and counts what it could not send
RECONNECT_IVL         100 ms     B1 finds a restarted B2 quickly...
RECONNECT_IVL_MAX     500 ms     ...and backs off no further than this, so a B2 that restarts
                                 in half a second is found within about a second
HEARTBEAT_IVL         500 ms     ZMTP PINGs detect a dead TCP peer (a powered-off board
HEARTBEAT_TIMEOUT     1500 ms    leaves no FIN) and drop the connection after this
HEARTBEAT_TTL         1500 ms    the peer drops us too if our PINGs stop
MAXMSGSIZE            1 MiB      a peer sending more is disconnected by libzmq before the
                                 frame is allocated; frames up to this size reach decode,
                                 which answers anything over 64 KiB with an ERROR
ROUTER_HANDOVER       1          a B1 that reconnects with the same routing id takes over
                                 its session instead of being refused
====================  =========  =======================================================
"""

from __future__ import annotations

import socket
from dataclasses import dataclass

import zmq

from protocol.security import (
    ClientCurve,
    ServerCurve,
    apply_client,
    apply_server,
    plaintext_problem,
)

DEFAULT_ENDPOINT = "tcp://127.0.0.1:5555"


@dataclass(frozen=True)
class LinkOptions:
    """Socket options of both ends of the link (see the module docstring for the reasons)."""

    linger_ms: int = 0
    sndhwm: int = 100
    rcvhwm: int = 100
    reconnect_ivl_ms: int = 100
    reconnect_ivl_max_ms: int = 500
    heartbeat_ivl_ms: int = 500
    heartbeat_timeout_ms: int = 1500
    heartbeat_ttl_ms: int = 1500
    max_msg_bytes: int = 1024 * 1024


def _apply(sock: zmq.Socket, options: LinkOptions) -> None:
    sock.setsockopt(zmq.LINGER, options.linger_ms)
    sock.setsockopt(zmq.SNDHWM, options.sndhwm)
    sock.setsockopt(zmq.RCVHWM, options.rcvhwm)
    sock.setsockopt(zmq.RECONNECT_IVL, options.reconnect_ivl_ms)
    sock.setsockopt(zmq.RECONNECT_IVL_MAX, options.reconnect_ivl_max_ms)
    sock.setsockopt(zmq.HEARTBEAT_IVL, options.heartbeat_ivl_ms)
    sock.setsockopt(zmq.HEARTBEAT_TIMEOUT, options.heartbeat_timeout_ms)
    sock.setsockopt(zmq.HEARTBEAT_TTL, options.heartbeat_ttl_ms)
    sock.setsockopt(zmq.MAXMSGSIZE, options.max_msg_bytes)


def router(
    context: zmq.Context,
    endpoint: str = DEFAULT_ENDPOINT,
    options: LinkOptions = LinkOptions(),
    curve: ServerCurve | None = None,
) -> zmq.Socket:
    """B2's end: a ROUTER bound to ``endpoint`` (``tcp://HOST:PORT``; port 0 picks a free one,
    read it back with :func:`bound_endpoint`). ``curve`` makes it a CURVE server (start the ZAP
    handler first); without it the link is plaintext, which only a loopback endpoint may be
    (ValueError otherwise, before anything binds)."""
    if curve is None and plaintext_problem(endpoint, "bind"):
        raise ValueError(plaintext_problem(endpoint, "bind"))
    sock = context.socket(zmq.ROUTER)
    try:
        _apply(sock, options)
        sock.setsockopt(zmq.ROUTER_HANDOVER, 1)
        if curve is not None:
            apply_server(sock, curve)
        sock.bind(_bindable(endpoint))
    except BaseException:
        sock.close(0)
        raise
    return sock


def dealer(
    context: zmq.Context,
    endpoint: str = DEFAULT_ENDPOINT,
    options: LinkOptions = LinkOptions(),
    identity: bytes | None = None,
    curve: ClientCurve | None = None,
) -> zmq.Socket:
    """B1's end: a DEALER connected to B2's ``endpoint``. Connecting never blocks; frames queue
    (up to SNDHWM) until B2 is there. ``curve`` makes it a CURVE client pinned to B2's key;
    without it the link is plaintext, which only a loopback endpoint may be (ValueError)."""
    if curve is None and plaintext_problem(endpoint, "connect"):
        raise ValueError(plaintext_problem(endpoint, "connect"))
    sock = context.socket(zmq.DEALER)
    try:
        _apply(sock, options)
        if curve is not None:
            apply_client(sock, curve)
        if identity is not None:
            sock.setsockopt(zmq.ROUTING_ID, identity)
        sock.connect(endpoint)
    except BaseException:
        sock.close(0)
        raise
    return sock


def _bindable(endpoint: str) -> str:
    # libzmq spells "any free port" as tcp://HOST:*; accept the more familiar :0 as well.
    if endpoint.startswith("tcp://") and endpoint.endswith(":0"):
        return endpoint[:-2] + ":*"
    return endpoint


def bound_endpoint(sock: zmq.Socket) -> str:
    """The endpoint a bound socket actually listens on (after binding port 0 or ``*``)."""
    value = sock.getsockopt(zmq.LAST_ENDPOINT)
    return value.decode() if isinstance(value, bytes) else str(value)


def free_tcp_port(host: str = "127.0.0.1") -> int:
    """A TCP port that was free a moment ago on ``host``: somewhere to connect to where nothing
    listens. Not for a child to bind: any process's outgoing connection can take the port before
    the child binds it. A child binds port 0 and names its port (B2's READY line) instead."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind((host, 0))
        return int(probe.getsockname()[1])
