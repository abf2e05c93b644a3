"""The B2 avoider service: a ROUTER loop that speaks protocol v4, and v2 or v3 to a client that
does (the command line is :mod:`avoider_b2.main`).

* The link is CURVE by default (:mod:`protocol.security`): B2's ZAP handler lets through only
  the B1 public keys in ``security.authorized_dir`` and logs each refused key; a refused client
  gets no reply. ``--plaintext`` (or ``security.mode = "plaintext"``) is for loopback only.
* Start-up compiles (or loads from numba's cache, ``$NUMBA_CACHE_DIR`` when set) every kernel
  and runs a warm-up decision (:func:`warm_up`), binds, then logs ``READY bind=<endpoint>`` (the
  real port when the config says port 0) and sends ``READY=1`` to systemd.
* Per client (keyed by ZeroMQ routing id): HELLO opens a fresh session (grid, hysteresis,
  previous direction) answered by WELCOME with its VFH+ parameters, or ERROR "refused"; RANGES
  fuses into that session's grid (no reply); DECIDE is answered with HEADING in the same loop
  turn; HEARTBEAT with HEARTBEAT. RANGES or DECIDE without a session get ERROR "no_session".
  A bad frame gets ERROR with the decoder's code and message; an unexpected fault while serving
  one request gets ERROR "internal" and is logged. The loop serves on either way.
* Sessions idle for ``session_idle_s`` expire, and at most ``max_sessions`` are kept (a new
  HELLO evicts the longest idle), so memory stays flat whatever the clients do
  (:mod:`avoider_b2.session`).
* With ``$WATCHDOG_USEC`` set, the loop itself sends WATCHDOG=1 at half that interval (the poll
  timeout makes an idle loop ping too), so a wedged loop stops pinging and systemd restarts it.
* A stop request (:class:`Stop`, set by SIGTERM or SIGINT) closes the socket and ends the loop.
"""

from __future__ import annotations

import logging
import math
import os
import signal
import sys
import time
import traceback
from collections.abc import Callable
from types import FrameType
from typing import cast

import zmq

from avoider_b2.config import B2Config
from avoider_b2.session import RefusalLog, Session, SessionTable
from protocol import (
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
    decode_versioned,
    encode,
)
from protocol.sdnotify import Notifier
from protocol.security import ServerCurve, ZapAuthenticator
from protocol.transport import bound_endpoint, router

LOG = logging.getLogger("auh-b2")
POLL_MS = 100
"""Longest a loop turn waits for a frame: bounds how late a stop signal or an expiry is seen."""
EXPIRE_EVERY_S = 1.0
DRAIN_MAX = 64
"""Frames handled per wake-up before the loop looks at its timers again."""


def _hex_id(routing_id: bytes) -> str:
    return routing_id.hex()[:16] or "-"


class B2Service:
    """The protocol handling of ``auh-b2`` without sockets or clocks: frames in, frames out.

    :meth:`handle` takes one client message (the ROUTER's frames minus the routing id) and the
    time, and returns the reply frame or None. It never raises for anything a client sends.
    """

    def __init__(self, config: B2Config) -> None:
        # Imported here, not at module level, so that a config error is reported before numba
        # is loaded.
        from avoider_b2.avoider import Avoider, Refused
        from avoider_b2.wire import ranges_ok

        self._avoider = Avoider
        self._ranges_ok = ranges_ok
        self._refused = Refused
        self.config = config
        self.sessions = SessionTable(config.max_sessions, config.session_idle_s)
        self.refusals = RefusalLog()
        self._seq = 0

    def _next_seq(self) -> int:
        seq = self._seq
        self._seq = (self._seq + 1) % (2**32)
        return seq

    def handle(
        self, routing_id: bytes, frames: list[bytes], now_s: float, stamp_ns: int
    ) -> bytes | None:
        """Serve one message from ``routing_id``; returns the encoded reply, if any."""
        if len(frames) != 1:
            self.refusals.warning(
                now_s, "client=%s bad_frame: %d frames", _hex_id(routing_id), len(frames)
            )
            text = f"frame: expected one frame per message, got {len(frames)}"
            return encode(Error(self._next_seq(), stamp_ns, None, "bad_frame", text))
        try:
            version, message = decode_versioned(frames[0], ranges_ok=self._ranges_ok)
        except ProtocolError as exc:
            self.refusals.warning(
                now_s, "client=%s %s: %s", _hex_id(routing_id), exc.code, exc.message
            )
            text = exc.message[:1000]
            return encode(Error(self._next_seq(), stamp_ns, exc.seq, exc.code, text))
        try:
            reply = self._serve(routing_id, message, now_s, stamp_ns)
            if reply is None:
                return None
            # A reply speaks the request's version: v2, v3 and v4 replies are the same but for v.
            # A HEADING is built from the kernels' output alone (a sector's direction, a mode,
            # a time), so it is not validated again here; B1 validates every frame it decodes.
            return encode(reply, version=version, validate=not isinstance(reply, Heading))
        except Exception as exc:
            where = traceback.extract_tb(exc.__traceback__)[-1]
            LOG.error(
                "client=%s internal error serving %s seq=%d: %s: %s (%s:%d in %s)",
                _hex_id(routing_id),
                type(message).__name__.upper(),
                message.seq,
                type(exc).__name__,
                exc,
                os.path.basename(where.filename),
                where.lineno,
                where.name,
            )
            text = f"{type(message).__name__.upper()}: {type(exc).__name__}: {exc}"[:1000]
            return encode(
                Error(self._next_seq(), stamp_ns, message.seq, "internal", text), version=version
            )

    def _serve(
        self, routing_id: bytes, message: Message, now_s: float, stamp_ns: int
    ) -> Message | None:
        client = _hex_id(routing_id)
        if isinstance(message, Hello):
            try:
                avoider = self._avoider.from_hello(message, self.config)
            except self._refused as exc:
                LOG.warning("client=%s HELLO refused: %s", client, exc)
                return Error(self._next_seq(), stamp_ns, message.seq, "refused", str(exc))
            evicted = self.sessions.put(routing_id, Session(avoider, message.client, now_s))
            for old in evicted:
                LOG.info(
                    "client=%s session evicted (max_sessions=%d)",
                    _hex_id(old),
                    self.config.max_sessions,
                )
            params = avoider.welcome_params()
            LOG.info(
                "client=%s HELLO name=%r sectors=%d r_rs_m=%g sessions=%d",
                client,
                message.client,
                message.sectors,
                params["r_rs_m"],
                len(self.sessions),
            )
            return Welcome(self._next_seq(), stamp_ns, message.seq, params)
        if isinstance(message, Heartbeat):
            self.sessions.get(routing_id, now_s)
            return Heartbeat(self._next_seq(), stamp_ns)
        if isinstance(message, (Ranges, Decide)):
            session = self.sessions.get(routing_id, now_s)
            kind = "RANGES" if isinstance(message, Ranges) else "DECIDE"
            if session is None:
                LOG.warning("client=%s %s seq=%d without a session", client, kind, message.seq)
                return Error(
                    self._next_seq(),
                    stamp_ns,
                    message.seq,
                    "no_session",
                    f"{kind}: no session for this client; send HELLO first",
                )
            if isinstance(message, Ranges):
                session.avoider.fuse(message)
                return None
            try:
                heading = session.avoider.decide(message, seq=self._next_seq(), stamp_ns=stamp_ns)
            except self._refused as exc:
                self.refusals.warning(now_s, "client=%s DECIDE refused: %s", client, exc)
                return Error(self._next_seq(), stamp_ns, message.seq, "refused", str(exc))
            if LOG.isEnabledFor(logging.DEBUG):
                LOG.debug(
                    "client=%s DECIDE seq=%d heading=%s mode=%s compute_us=%.1f",
                    client,
                    message.seq,
                    "none" if heading.heading_deg is None else f"{heading.heading_deg:.1f}",
                    heading.mode,
                    heading.compute_us,
                )
            return heading
        if isinstance(message, Error):
            LOG.warning(
                "client=%s sent ERROR %s answering %s: %s",
                client,
                message.code,
                message.answers,
                message.message,
            )
            return None
        name = type(message).__name__.upper()
        return Error(
            self._next_seq(),
            stamp_ns,
            message.seq,
            "unexpected",
            f"{name}: B2 sends {name}, it does not take it",
        )

    def expire(self, now_s: float) -> None:
        """Drop idle sessions (see :class:`SessionTable`)."""
        for routing_id in self.sessions.expire(now_s):
            LOG.info(
                "client=%s session expired after %gs idle",
                _hex_id(routing_id),
                self.config.session_idle_s,
            )


def warm_up(config: B2Config) -> float:
    """Compile (or load from the cache) every kernel the loop uses by serving one synthetic
    client: HELLO, a full sweep near a wall, DECIDE at speed with histograms, then the same at
    a second pose, hovering. Returns the seconds it took."""
    from protocol import float32_array, no_echo_m

    start = time.perf_counter()
    quiet = LOG.level
    LOG.setLevel(logging.WARNING)
    service = B2Service(config)
    wall_m = 6.0
    bearings = [float(b) for b in range(360)]
    ranges = []
    for bearing in bearings:
        ahead = math.cos(math.radians(bearing))
        reach = wall_m / ahead if ahead > 1e-6 else math.inf
        ranges.append(reach if reach <= 15.0 else no_echo_m(15.0))
    # The area's west edge 1 m behind the first pose puts the fence's direction limit to work,
    # and a no-go zone inside the window its cells.
    area = float32_array([-1.0, -1.0, 40.0, -1.0, 40.0, 60.0, -1.0, 60.0])
    nogo = float32_array([8.0, 8.0, 10.0, 8.0, 10.0, 10.0, 8.0, 10.0])
    frames: list[Message] = [
        # A wide beam, so that the kernel placing its echoes (place_echoes) is ready too.
        Hello(0, 0, "warm-up", 1.0, 5.0, 15.0, 360, 30.0, 2.0, (area, nogo), beam_width_deg=10.0),
        Ranges(1, 0, 0.0, 0.0, 0.0, 15.0, float32_array(bearings), float32_array(ranges)),
        Decide(2, 0, 0.0, 0.0, 0.0, 0.0, 50.0, 0.8, True),
        # A second pose makes the grid roll, which compiles that kernel too.
        Ranges(3, 0, 3.0, 4.0, 0.0, 15.0, float32_array(bearings), float32_array(ranges)),
        Decide(4, 0, 3.0, 4.0, 0.0, 0.0, 50.0, 0.0, False),
    ]
    for message in frames:
        reply = service.handle(b"warm-up", [encode(message)], 0.0, 0)
        if reply is not None:
            answer = decode(reply)
            if isinstance(answer, Error):
                raise RuntimeError(f"warm-up failed: {answer}")
    LOG.setLevel(quiet)
    loaded, compiled = _kernel_cache_use()
    LOG.info("kernels: %d loaded from the numba cache, %d compiled", loaded, compiled)
    return time.perf_counter() - start


def _kernel_cache_use() -> tuple[int, int]:
    """(signatures loaded from numba's cache, signatures compiled) over our kernels so far: what
    tells an operator whether ``$NUMBA_CACHE_DIR`` held a usable cache."""
    kernels = {
        id(value): value
        for name, module in list(sys.modules.items())
        if name.startswith("avoider_b2")
        for value in vars(module).values()
        if hasattr(value, "py_func") and hasattr(value, "stats")
    }
    loaded = sum(sum(k.stats.cache_hits.values()) for k in kernels.values())
    compiled = sum(sum(k.stats.cache_misses.values()) for k in kernels.values())
    return loaded, compiled


class Stop:
    """Set by SIGTERM/SIGINT; the loop checks it every turn."""

    def __init__(self) -> None:
        self.requested = False
        self.signal_name = ""

    def __call__(self, signum: int, frame: FrameType | None) -> None:
        self.requested = True
        self.signal_name = signal.Signals(signum).name


def serve(
    config: B2Config,
    stop: Stop,
    clock: Callable[[], float] = time.monotonic,
    curve: ServerCurve | None = None,
) -> int:
    """Bind, announce READY and serve until ``stop`` is requested; returns the exit status.

    With ``curve`` the ZAP handler starts before the ROUTER binds, so no client ever reaches the
    service unauthenticated; without it the link is plaintext (loopback only)."""
    notifier = Notifier()
    context = zmq.Context()
    authenticator = None
    try:
        if curve is not None:
            authenticator = ZapAuthenticator(context, curve.allowed, LOG)
            authenticator.start()
        try:
            sock = router(context, config.bind, curve=curve)
        except (zmq.ZMQError, ValueError) as exc:
            LOG.error("cannot bind %s: %s", config.bind, exc)
            return 1
        try:
            service = B2Service(config)
            endpoint = bound_endpoint(sock)
            if curve is None:
                security = "plaintext"
            else:
                names = ",".join(sorted(curve.allowed.values()))
                security = f"curve key={curve.public_key.decode()} allowed={names}"
            LOG.info("READY bind=%s security=%s", endpoint, security)
            notifier.ready(f"serving on {endpoint}")
            _loop(sock, service, notifier, stop, clock)
        finally:
            sock.close(0)
        LOG.info("stopped on %s", stop.signal_name or "request")
        notifier.stopping()
        return 0
    finally:
        if authenticator is not None:
            authenticator.stop()
        context.term()
        notifier.close()


def _loop(
    sock: zmq.Socket,
    service: B2Service,
    notifier: Notifier,
    stop: Stop,
    clock: Callable[[], float],
) -> None:
    poller = zmq.Poller()
    poller.register(sock, zmq.POLLIN)
    ping_every_s = notifier.watchdog_s / 2.0 if notifier.watchdog_s else None
    timeout_ms = POLL_MS if ping_every_s is None else min(POLL_MS, max(1, int(ping_every_s * 1000)))
    next_ping_s = clock()
    next_expiry_s = clock() + EXPIRE_EVERY_S
    while not stop.requested:
        now_s = clock()
        if ping_every_s is not None and now_s >= next_ping_s:
            notifier.watchdog()
            next_ping_s = now_s + ping_every_s
        if now_s >= next_expiry_s:
            service.expire(now_s)
            next_expiry_s = now_s + EXPIRE_EVERY_S
        if not poller.poll(timeout_ms):
            continue
        for _ in range(DRAIN_MAX):
            # Only while a message is queued: ending each drain on recv's Again exception
            # cost more than a DECIDE's decode.
            if not cast(int, sock.getsockopt(zmq.EVENTS)) & zmq.POLLIN:
                break
            try:
                frames = sock.recv_multipart(zmq.NOBLOCK)
            except zmq.Again:
                break
            routing_id, body = frames[0], frames[1:]
            reply = service.handle(routing_id, body, clock(), time.monotonic_ns())
            if reply is not None:
                try:
                    sock.send_multipart([routing_id, reply], zmq.NOBLOCK)
                except zmq.Again:
                    LOG.warning("client=%s reply dropped: send queue full", _hex_id(routing_id))
            if stop.requested:
                break
