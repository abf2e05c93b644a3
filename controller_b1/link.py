"""B1's end of the link to B2: a DEALER that sends HELLO, RANGES, DECIDE and HEARTBEAT and hands
back whatever valid messages arrive. The shell around the failsafe: it owns the socket, never
blocks on a send (a full queue is counted, not waited on), and never raises on a bad frame from
the peer (it is counted and logged).
"""

from __future__ import annotations

import array
import logging
import math
import os
import struct
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol, TypeGuard, cast

import zmq

from protocol import (
    SEQ_MODULO,
    Decide,
    Heartbeat,
    Hello,
    Message,
    ProtocolError,
    Ranges,
    Welcome,
    decode,
    encode,
    float32_array,
    float32_value,
)
from protocol.security import ClientCurve
from protocol.transport import LinkOptions, dealer

log = logging.getLogger("auh-b1")


@dataclass(frozen=True)
class HelloParams:
    """What B1 tells B2 about the vehicle in HELLO."""

    vehicle_radius_m: float
    safety_distance_m: float
    sonar_max_range_m: float
    sectors: int
    max_yaw_rate_dps: float
    client: str = "auh-b1"
    fence_margin_m: float | None = None
    fence_m: tuple[tuple[tuple[float, float], ...], ...] = ()
    """The geofence: the survey area, then the no-go zones (world metres); () for none."""
    beam_width_deg: float = 0.0
    """The sounder's full beam width (0: one exact ray, the paper's); B2 spreads each echo over
    the beam's arc."""


@dataclass
class LinkCounters:
    sent: int = 0
    unsent: int = 0  # the send queue was full (B2 away): dropped, never waited on
    received: int = 0
    bad_frames: int = 0
    errors: int = 0  # ERROR messages from B2
    disconnects: int = 0  # established connections to B2 that dropped (the socket monitor)
    extra: dict[str, int] = field(default_factory=dict)


@dataclass
class HandshakeCounters:
    """What the DEALER's socket monitor saw: TCP connections to B2, and CURVE handshakes that
    completed or failed on them (a wrong pinned server key shows as connections whose handshake
    never completes)."""

    connected: int = 0
    succeeded: int = 0
    failed: int = 0


_MONITORED = (
    zmq.EVENT_CONNECTED
    | zmq.EVENT_DISCONNECTED
    | zmq.EVENT_HANDSHAKE_SUCCEEDED
    | zmq.EVENT_HANDSHAKE_FAILED_NO_DETAIL
    | zmq.EVENT_HANDSHAKE_FAILED_PROTOCOL
    | zmq.EVENT_HANDSHAKE_FAILED_AUTH
)
_FAILED = (
    zmq.EVENT_HANDSHAKE_FAILED_NO_DETAIL
    | zmq.EVENT_HANDSHAKE_FAILED_PROTOCOL
    | zmq.EVENT_HANDSHAKE_FAILED_AUTH
)


_MONITOR_EVENT = struct.Struct("=HI")
"""The first frame of a libzmq socket-monitor message: uint16 event, uint32 value."""


def monitor_event(frames: list[bytes]) -> int:
    """The event number of one socket-monitor message (0 for a malformed one).

    Parsed here rather than with ``zmq.utils.monitor``, which imports ``zmq.asyncio`` and with
    it asyncio and ssl: about 8 MB of B1's resident memory for six bytes of struct."""
    if len(frames) != 2 or len(frames[0]) != _MONITOR_EVENT.size:
        return 0
    return int(_MONITOR_EVENT.unpack(frames[0])[0])


_ROUNDS_UP_FROM = 359.9999
"""Below this a float64 bearing stays below 360 as float32 (float32 steps are 3e-5 there)."""


def wire_bearing(bearing_deg: float) -> float:
    """A bearing that stays inside [0, 360) once rounded to float32 (359.99999 would round up)."""
    value = bearing_deg % 360.0
    if value < _ROUNDS_UP_FROM:
        return value
    return 0.0 if float32_value(value) >= 360.0 else value


def wire_step(step_deg: float) -> float:
    """A fan's step inside (-360, 360): the same bearings, whatever multiple of 360 it had."""
    return math.fmod(step_deg, 360.0)


def _is_float32(values: object) -> TypeGuard[array.array]:
    return isinstance(values, array.array) and values.typecode == "f"


def _float32s(values: Sequence[float]) -> array.array:
    return values if _is_float32(values) else float32_array(values)


_NO_BEARINGS = float32_array()
"""The empty bearing array of a fan (shared: RANGES never changes it)."""


def wire_bearings(bearings_deg: Sequence[float]) -> array.array:
    """Bearings as a float32 array inside [0, 360); wraps them one by one only when needed (a
    360-ping sweep is converted at C speed, not a Python call per ping)."""
    values = bearings_deg if _is_float32(bearings_deg) else float32_array(bearings_deg)
    if values:
        ordered = sorted(values)
        if ordered[0] < 0.0 or ordered[-1] >= 360.0:
            values = float32_array(map(wire_bearing, bearings_deg))
    return values


class Link(Protocol):
    """What B1's control loop uses of its link to B2: :class:`B2Link`, or a test's fake."""

    endpoint: str
    hello_seq: int | None
    welcome: Welcome | None
    counters: LinkCounters

    @property
    def welcomed(self) -> bool: ...

    def hello(self) -> int: ...

    def ranges(
        self,
        x_m: float,
        y_m: float,
        heading_deg: float,
        max_range_m: float,
        bearings_deg: Sequence[float],
        ranges_m: Sequence[float],
    ) -> bool: ...

    def decide(
        self,
        x_m: float,
        y_m: float,
        heading_deg: float,
        target: tuple[float, float],
        speed_mps: float,
        histograms: bool = False,
        safety_distance_m: float | None = None,
    ) -> tuple[int, int]: ...

    def heartbeat(self) -> bool: ...

    def receive(self, timeout_s: float) -> list[Message]: ...

    def check_handshake(
        self, now_ns: int, after_hellos: int, repeat_ns: int, server_key: str
    ) -> bool: ...


class B2Link:
    """The DEALER to B2 plus the session bookkeeping (our seq, the latest HELLO, the WELCOME)."""

    def __init__(
        self,
        endpoint: str,
        hello: HelloParams,
        context: zmq.Context | None = None,
        options: LinkOptions = LinkOptions(),
        clock_ns: Callable[[], int] = time.monotonic_ns,
        curve: ClientCurve | None = None,
        hold_ranges: int = 0,
        batch_io: bool = False,
    ) -> None:
        self.endpoint = endpoint
        self.hold_ranges = hold_ranges
        """RANGES frames held back and sent together (0: each is sent at once). Lockstep SIL
        only, where B2's answers do not depend on when a ping arrives, only on the order: every
        other message, and any wait for B2, first sends what is held, so B2 still fuses every
        ping before the DECIDE that follows it. Each send wakes the link's I/O thread, a
        context switch that a loaded host makes B1 pay for with its time slice; a burst
        wakes it once."""
        self._held: list[bytes] = []
        self._own_context = context is None
        self._context = context or zmq.Context()
        if batch_io and self._own_context and hasattr(os, "SCHED_BATCH"):
            # Lockstep SIL: the link's I/O thread as a batch thread, which the kernel does not
            # let preempt B1's loop when a send wakes it: it runs on the other core, or when
            # the loop waits for B2. Before the first socket, which starts the thread.
            self._context.set(zmq.THREAD_SCHED_POLICY, os.SCHED_BATCH)
            self._context.set(zmq.THREAD_PRIORITY, 0)
        self.curve = curve
        self.hello_params = hello
        # A routing id of our own (not libzmq's per-connection one) keeps our B2 session when
        # the TCP connection drops and comes back, e.g. after ZMTP heartbeats timed out.
        self._identity = f"{hello.client}-{os.getpid()}-{os.urandom(4).hex()}".encode()
        self._options = options
        self._monitor: zmq.Socket | None = None
        self.handshake = HandshakeCounters()
        self.counters = LinkCounters()
        self._open()
        self.unanswered_hellos = 0
        self._handshake_logged_ns = 0
        self._handshake_failed_seen = 0
        self._clock_ns = clock_ns
        self._seq = 0
        self.hello_seq: int | None = None
        self.welcome: Welcome | None = None

    @property
    def welcomed(self) -> bool:
        return self.welcome is not None

    def _next_seq(self) -> int:
        self._seq = (self._seq + 1) % SEQ_MODULO
        return self._seq

    def _send(self, message: Message) -> bool:
        # B1 built every field itself from checked values (wrapped headings and bearings,
        # ranges that passed sounding.valid_range), so encode does not validate them again;
        # B2 validates every frame it decodes.
        frame = encode(message, validate=False)
        if self.hold_ranges and isinstance(message, Ranges):
            # Counted as sent when held; a frame the full queue refuses later is recounted.
            self._held.append(frame)
            self.counters.sent += 1
            if len(self._held) >= self.hold_ranges:
                self.flush()
            return True
        if self._held:
            self.flush()
        try:
            self._sock.send(frame, zmq.NOBLOCK)
        except zmq.Again:  # the queue is full: drop and count, never wait
            self.counters.unsent += 1
            return False
        self.counters.sent += 1
        return True

    def flush(self) -> None:
        """Send the RANGES frames held back (:attr:`hold_ranges`), in order."""
        held, self._held = self._held, []
        sock = self._sock
        for frame in held:
            try:
                sock.send(frame, zmq.NOBLOCK)
            except zmq.Again:
                self.counters.sent -= 1
                self.counters.unsent += 1

    def hello(self) -> int:
        """(Re)open the session; B2 answers WELCOME. Forgets any previous WELCOME."""
        p = self.hello_params
        seq = self._next_seq()
        self.hello_seq = seq
        self.welcome = None
        self.unanswered_hellos += 1
        self._send(
            Hello(
                seq,
                self._clock_ns(),
                p.client,
                p.vehicle_radius_m,
                p.safety_distance_m,
                p.sonar_max_range_m,
                p.sectors,
                p.max_yaw_rate_dps,
                p.fence_margin_m if p.fence_m else None,
                tuple(float32_array(c for xy in polygon for c in xy) for polygon in p.fence_m)
                or None,
                p.beam_width_deg,
            )
        )
        return seq

    def ranges(
        self,
        x_m: float,
        y_m: float,
        heading_deg: float,
        max_range_m: float,
        bearings_deg: Sequence[float],
        ranges_m: Sequence[float],
    ) -> bool:
        """Stream pings taken at one pose. No reply is expected. One ping (what the control
        loop sends) travels as a fan of one: its bearing as a number, nothing per ping."""
        if len(bearings_deg) == 1:
            return self.sweep(x_m, y_m, heading_deg, max_range_m, bearings_deg[0], 0.0, ranges_m)
        return self._send(
            Ranges(
                self._next_seq(),
                self._clock_ns(),
                x_m,
                y_m,
                wire_bearing(heading_deg),
                max_range_m,
                wire_bearings(bearings_deg),
                _float32s(ranges_m),
            )
        )

    def sweep(
        self,
        x_m: float,
        y_m: float,
        heading_deg: float,
        max_range_m: float,
        start_deg: float,
        step_deg: float,
        ranges_m: Sequence[float],
    ) -> bool:
        """Stream pings taken at one pose ``step_deg`` apart from ``start_deg`` (ping i at
        ``start_deg + i * step_deg``): RANGES with the bearings as a start and a step."""
        return self._send(
            Ranges(
                self._next_seq(),
                self._clock_ns(),
                x_m,
                y_m,
                wire_bearing(heading_deg),
                max_range_m,
                _NO_BEARINGS,
                _float32s(ranges_m),
                # Rounded to float32 as a bearing array would be: B2 then fuses exactly the
                # beam it fused when every bearing travelled in an array.
                float32_value(wire_bearing(start_deg)) % 360.0,
                wire_step(step_deg),
            )
        )

    def decide(
        self,
        x_m: float,
        y_m: float,
        heading_deg: float,
        target: tuple[float, float],
        speed_mps: float,
        histograms: bool = False,
        safety_distance_m: float | None = None,
    ) -> tuple[int, int]:
        """Ask for a heading (with ``safety_distance_m``: at that d_s, for this decision alone).
        Returns (seq, sent_ns) for the failsafe."""
        seq = self._next_seq()
        sent_ns = self._clock_ns()
        self._send(
            Decide(
                seq,
                sent_ns,
                x_m,
                y_m,
                wire_bearing(heading_deg),
                target[0],
                target[1],
                max(0.0, speed_mps),
                histograms,
                safety_distance_m,
            )
        )
        return seq, sent_ns

    def heartbeat(self) -> bool:
        return self._send(Heartbeat(self._next_seq(), self._clock_ns()))

    def receive(self, timeout_s: float) -> list[Message]:
        """Every valid message that arrives within ``timeout_s`` (0: only those already here).
        Returns as soon as at least one frame has been read, or the socket monitor reported an
        event (a dropped connection shows in ``counters.disconnects`` at once)."""
        out: list[Message] = []
        if self._held and timeout_s > 0.0:
            self.flush()  # B2 must have every ping before B1 waits for it
        ready = dict(self._poller.poll(max(0, int(timeout_s * 1000))))
        if self._monitor in ready:
            self.poll_handshake()
        if self._sock not in ready:
            return out
        sock = self._sock
        # Read while the socket says a frame is queued rather than until recv raises Again:
        # the exception cost B1 more than decoding the HEADING did.
        while cast(int, sock.getsockopt(zmq.EVENTS)) & zmq.POLLIN:
            try:
                frame = sock.recv(zmq.NOBLOCK)
            except zmq.Again:
                return out
            self.counters.received += 1
            try:
                message = decode(frame)
            except ProtocolError as exc:
                self.counters.bad_frames += 1
                log.warning("bad frame from B2 refused: %s", exc)
                continue
            if isinstance(message, Welcome) and message.answers == self.hello_seq:
                self.welcome = message
                self.unanswered_hellos = 0
            out.append(message)
        return out

    def poll_handshake(self) -> HandshakeCounters:
        """Count the socket monitor's events so far (never blocks): connections and dropped
        connections on every link, handshakes (that matter) on CURVE links."""
        while self._monitor is not None:
            try:
                frames = self._monitor.recv_multipart(zmq.NOBLOCK)
            except zmq.Again:
                break
            event = monitor_event(frames)
            if event == zmq.EVENT_CONNECTED:
                self.handshake.connected += 1
            elif event == zmq.EVENT_HANDSHAKE_SUCCEEDED:
                self.handshake.succeeded += 1
            elif event & _FAILED:
                self.handshake.failed += 1
            elif event == zmq.EVENT_DISCONNECTED:
                self.counters.disconnects += 1
        return self.handshake

    def check_handshake(
        self, now_ns: int, after_hellos: int, repeat_ns: int, server_key: str
    ) -> bool:
        """After ``after_hellos`` unanswered HELLOs on a CURVE link, say why B1 keeps holding
        (at most once per ``repeat_ns``; returns whether it did): TCP reaches B2 but the
        handshake fails (a wrong pinned server key, ``server_key`` names its file, or B2 does not
        allow our key), or B2 is not reachable at all. B1 never falls back to anything else; it
        holds and keeps trying, on a fresh socket after a failed handshake (libzmq does not
        retry a connection whose key B2 refused)."""
        if self.curve is None or self.unanswered_hellos < after_hellos:
            return False
        if self._handshake_logged_ns and now_ns - self._handshake_logged_ns < repeat_ns:
            return False
        self._handshake_logged_ns = now_ns
        seen = self.poll_handshake()
        log.error(
            "CURVE handshake with B2 at %s not completing: %d HELLOs unanswered, %d connections, "
            "%d handshakes failed, %d succeeded; check security.server_key (%s) is B2's public "
            "key and that B2 allows our key %s; refusing to proceed: holding",
            self.endpoint,
            self.unanswered_hellos,
            seen.connected,
            seen.failed,
            seen.succeeded,
            server_key,
            self.curve.public_key.decode(),
        )
        if seen.failed > self._handshake_failed_seen:
            self._handshake_failed_seen = seen.failed
            self.reopen()
        return True

    def _open(self) -> None:
        self._sock = dealer(
            self._context, self.endpoint, self._options, identity=self._identity, curve=self.curve
        )
        # Every link is monitored: a dropped connection tells lockstep B1 at once that B2
        # died (its DECIDE is lost), and CURVE links diagnose their handshakes from it. The
        # monitor costs nothing per step: one poll covers both sockets.
        monitor = self._sock.get_monitor_socket(_MONITORED)
        self._monitor = monitor
        self._poller = zmq.Poller()
        self._poller.register(self._sock, zmq.POLLIN)
        self._poller.register(monitor, zmq.POLLIN)

    def _close_socket(self) -> None:
        if self._monitor is not None:
            self._sock.disable_monitor()
            self._monitor.close(0)
            self._monitor = None
        self._sock.close(0)

    def reopen(self) -> None:
        """A fresh DEALER to the same endpoint (same routing id). libzmq never reconnects after
        B2's ZAP handler refused our key, so only a new socket tries again, e.g. once B2 has
        been given our new public key. Unsent frames are dropped."""
        self._close_socket()
        self._open()

    def close(self) -> None:
        if self._held:
            self.flush()
        self._close_socket()
        if self._own_context:
            self._context.term()
