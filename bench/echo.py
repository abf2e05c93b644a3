"""The two floor servers: a plain TCP socket and a pyzmq ROUTER that answer like B2 does.

Each cycle a client sends two frames, RANGES then DECIDE. Like B2, the servers take the RANGES
frame without answering and answer the DECIDE frame, here with the frame itself. So the floor moves
the same bytes in the same pattern as a decision, and does no work on them.

``python -m bench.echo raw|zmq [--host H]`` binds a free port, logs
``READY tcp://H:PORT`` on stderr and serves one client until it goes away (or SIGTERM).
"""

from __future__ import annotations

import argparse
import socket
import struct
import sys

import zmq

from protocol.transport import bound_endpoint, router

PREFIX = struct.Struct("<I")
"""The raw floor's framing: a little-endian uint32 byte count before each frame."""
FRAMES_PER_CYCLE = 2


def recv_exact(sock: socket.socket, view: memoryview) -> bool:
    """Fill ``view`` from ``sock``; False when the peer closed before it was full."""
    got = 0
    while got < len(view):
        n = sock.recv_into(view[got:])
        if n == 0:
            return False
        got += n
    return True


def recv_frame(sock: socket.socket, buffer: bytearray) -> int | None:
    """Read one length-prefixed frame, prefix included, to the start of ``buffer`` (grown as
    needed). Returns its length with the prefix; None at end of stream. No view of ``buffer``
    outlives the call, so it can grow next time."""
    if not recv_exact(sock, memoryview(buffer)[: PREFIX.size]):
        return None
    (size,) = PREFIX.unpack_from(buffer)
    end = PREFIX.size + size
    if len(buffer) < end:
        buffer.extend(bytes(end - len(buffer)))
    if not recv_exact(sock, memoryview(buffer)[PREFIX.size : end]):
        return None
    return end


def serve_raw(host: str) -> int:
    """Accept one TCP client (TCP_NODELAY) and answer every second frame with itself."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as listener:
        listener.bind((host, 0))
        listener.listen(1)
        print(f"READY tcp://{host}:{listener.getsockname()[1]}", file=sys.stderr, flush=True)
        conn, _ = listener.accept()
    with conn:
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        buffer = bytearray(64 * 1024)
        count = 0
        while True:
            length = recv_frame(conn, buffer)
            if length is None:
                return 0
            count += 1
            if count % FRAMES_PER_CYCLE == 0:
                conn.sendall(memoryview(buffer)[:length])


def serve_zmq(host: str) -> int:
    """A ROUTER (the link's options) answering every second frame of each peer with itself."""
    context = zmq.Context()
    sock = router(context, f"tcp://{host}:0")
    try:
        print(f"READY {bound_endpoint(sock)}", file=sys.stderr, flush=True)
        counts: dict[bytes, int] = {}
        while True:
            peer, frame = sock.recv_multipart(copy=False)
            key = peer.bytes
            counts[key] = counts.get(key, 0) + 1
            if counts[key] % FRAMES_PER_CYCLE == 0:
                sock.send_multipart([peer, frame], copy=False)
    finally:
        sock.close(0)
        context.term()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.echo", description=__doc__)
    parser.add_argument("kind", choices=("raw", "zmq"))
    parser.add_argument("--host", default="127.0.0.1")
    args = parser.parse_args(argv)
    return serve_raw(args.host) if args.kind == "raw" else serve_zmq(args.host)


if __name__ == "__main__":
    raise SystemExit(main())
