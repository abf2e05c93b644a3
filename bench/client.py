"""The client half of each latency pair: paces cycles against one server and reports raw samples.

``python -m bench.client raw|zmq|decision ENDPOINT [options]`` warms up, runs the open
loop at ``--rate`` for ``--seconds``, then the closed loop for ``--closed-seconds``, and prints one
JSON object on stdout: the latencies in ns and the counts. The parent turns it into statistics.

* ``raw``: a TCP socket with TCP_NODELAY sends the pre-encoded RANGES and DECIDE frames, each
  after a 4-byte length, and waits for the DECIDE frame to come back.
* ``zmq``: a DEALER with the link's options does the same against a ROUTER.
* ``decision``: B1's own link client against a real B2: HELLO once, then each cycle encodes a
  fresh RANGES (the sweep through ``B2Link.sweep``, bearings as a start and a step) and DECIDE,
  sends both and waits for the HEADING that answers that DECIDE.
* ``decision_curve``: the same over CURVE, with B1's keys from ``--keys DIR`` (the layout of
  ``auh-deploy keys``: ``DIR/b1/b1.key_secret`` and ``DIR/b1/b2.key``).
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import sys
import time
from pathlib import Path
from urllib.parse import urlsplit

import zmq

from bench.echo import PREFIX, recv_exact
from bench.pacing import closed_loop, open_loop
from bench.payload import (
    MAX_RANGE_M,
    SWEEP_START_DEG,
    SWEEP_STEP_DEG,
    cycle_frames,
    decide,
    hello_params,
    wall_sweep,
)
from controller_b1.link import B2Link
from protocol import Heading
from protocol.security import ClientCurve, client_curve
from protocol.transport import dealer

SPIN_NS = 300_000
"""The last 0.3 ms before a send is spun, not slept: Linux wakes a sleeper up to ~0.1 ms late
(timer slack), and that lateness would count against the server."""


def wait_until_ns(target_ns: int) -> None:
    """Sleep, then spin, until ``time.perf_counter_ns() >= target_ns``."""
    remaining_ns = target_ns - time.perf_counter_ns()
    if remaining_ns > SPIN_NS:
        time.sleep((remaining_ns - SPIN_NS) / 1e9)
    while time.perf_counter_ns() < target_ns:
        pass


class RawClient:
    """The physical floor: a length-prefixed ping-pong on a plain TCP socket."""

    def __init__(self, endpoint: str, timeout_s: float) -> None:
        url = urlsplit(endpoint)
        self._sock = socket.create_connection((url.hostname, url.port), timeout=timeout_s)
        self._sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        frames = cycle_frames()
        self._out = b"".join(PREFIX.pack(len(f)) + f for f in (frames.ranges, frames.decide))
        self._reply = memoryview(bytearray(PREFIX.size + len(frames.decide)))
        self.payload_bytes = frames.size_bytes

    def cycle(self) -> bool:
        self._sock.sendall(self._out)
        if not recv_exact(self._sock, self._reply):
            raise ConnectionError("raw echo server closed the connection")
        return True

    def close(self) -> None:
        self._sock.close()


class ZmqClient:
    """The stack's floor: the same two frames through a DEALER, the DECIDE echoed back."""

    def __init__(self, endpoint: str, timeout_s: float) -> None:
        self._context = zmq.Context()
        self._sock = dealer(self._context, endpoint)
        self._timeout_ms = round(timeout_s * 1000)
        frames = cycle_frames()
        self._frames = (frames.ranges, frames.decide)
        self.payload_bytes = frames.size_bytes

    def cycle(self) -> bool:
        self._sock.send(self._frames[0], copy=False)
        self._sock.send(self._frames[1], copy=False)
        if not self._sock.poll(self._timeout_ms, zmq.POLLIN):
            return False
        self._sock.recv(copy=False)
        return True

    def close(self) -> None:
        self._sock.close(0)
        self._context.term()


class DecisionClient:
    """B1's real protocol client (:class:`controller_b1.link.B2Link`) against a real B2: HELLO
    until WELCOME, then each cycle RANGES + DECIDE and the HEADING that answers that DECIDE.

    A late answer to an earlier, timed-out DECIDE is read and dropped, as B1 drops stale
    headings.
    """

    def __init__(self, endpoint: str, timeout_s: float, curve: ClientCurve | None = None) -> None:
        self._link = B2Link(
            endpoint,
            hello_params("auh-bench"),
            curve=curve,
        )
        self._timeout_ns = round(timeout_s * 1e9)
        sweep = wall_sweep(0, 0)
        self._ranges = list(sweep.ranges_m)
        self._decide = decide(0, 0)
        self.payload_bytes = cycle_frames().size_bytes
        self.modes: dict[str, int] = {}
        self.send_ns: list[int] = []
        """Per cycle: B1's time to build, encode and queue RANGES and DECIDE."""
        self.compute_us: list[float] = []
        """Per answered cycle: B2's own stages 1-4 time, from the HEADING."""
        self._handshake()

    def _handshake(self) -> None:
        self._link.hello()
        deadline_ns = time.perf_counter_ns() + self._timeout_ns
        while not self._link.welcomed:
            left_s = (deadline_ns - time.perf_counter_ns()) / 1e9
            if left_s < 0:
                raise ConnectionError(f"B2 at {self._link.endpoint} sent no WELCOME")
            self._link.receive(left_s)

    def cycle(self) -> bool:
        d = self._decide
        start_ns = time.perf_counter_ns()
        self._link.sweep(
            d.x_m,
            d.y_m,
            d.heading_deg,
            MAX_RANGE_M,
            SWEEP_START_DEG,
            SWEEP_STEP_DEG,
            self._ranges,
        )
        seq, _ = self._link.decide(
            d.x_m, d.y_m, d.heading_deg, (d.target_x_m, d.target_y_m), d.speed_mps
        )
        sent_ns = time.perf_counter_ns()
        self.send_ns.append(sent_ns - start_ns)
        deadline_ns = sent_ns + self._timeout_ns
        while True:
            left_s = (deadline_ns - time.perf_counter_ns()) / 1e9
            if left_s < 0:
                return False
            for message in self._link.receive(left_s):
                if isinstance(message, Heading) and message.answers == seq:
                    self.modes[message.mode] = self.modes.get(message.mode, 0) + 1
                    self.compute_us.append(message.compute_us)
                    return True

    def close(self) -> None:
        self._link.close()


CLIENTS = {
    "raw": RawClient,
    "zmq": ZmqClient,
    "decision": DecisionClient,
    "decision_curve": DecisionClient,
}


def make_client(
    kind: str, endpoint: str, timeout_s: float, keys: Path | None
) -> RawClient | ZmqClient | DecisionClient:
    """The client of ``kind``; ``decision_curve`` loads B1's keys from ``keys``."""
    if kind == "decision_curve":
        if keys is None:
            raise ValueError("decision_curve needs --keys DIR")
        curve = client_curve(keys / "b1" / "b1.key_secret", keys / "b1" / "b2.key")
        return DecisionClient(endpoint, timeout_s, curve)
    return CLIENTS[kind](endpoint, timeout_s)


def run(
    kind: str,
    endpoint: str,
    *,
    rate_hz: float,
    seconds: float,
    closed_seconds: float,
    warmup: int,
    timeout_s: float,
    keys: Path | None = None,
) -> dict[str, object]:
    """Warm up, run the open then the closed loop, and return the raw results."""
    client = make_client(kind, endpoint, timeout_s, keys)
    cpu_start_s = time.process_time()
    try:
        for _ in range(warmup):
            client.cycle()
        if isinstance(client, DecisionClient):
            client.send_ns.clear()
            client.compute_us.clear()
        opened = open_loop(
            client.cycle,
            rate_hz=rate_hz,
            count=max(1, round(rate_hz * seconds)),
            clock_ns=time.perf_counter_ns,
            wait_until_ns=wait_until_ns,
        )
        closed = closed_loop(
            client.cycle, window_ns=round(closed_seconds * 1e9), clock_ns=time.perf_counter_ns
        )
        # Only the open loop's cycles describe the latencies; the closed loop's are dropped.
        # Every thread of the process (the ZeroMQ I/O thread too), warm-up and both loops.
        cpu_s = time.process_time() - cpu_start_s
        send_ns = list(getattr(client, "send_ns", [])[: opened.cycles])
        compute_us = list(getattr(client, "compute_us", [])[: len(opened.latencies_ns)])
    finally:
        client.close()
    return {
        "kind": kind,
        "payload_bytes": client.payload_bytes,
        "latencies_ns": opened.latencies_ns,
        "cycles": opened.cycles,
        "timeouts": opened.timeouts,
        "late_starts": opened.late_starts,
        "closed_cycles": closed.cycles,
        "closed_timeouts": closed.timeouts,
        "closed_elapsed_ns": closed.elapsed_ns,
        "modes": getattr(client, "modes", None),
        "client_cpus": sorted(os.sched_getaffinity(0)),
        "all_cycles": warmup + opened.cycles + closed.cycles,
        "client_cpu_s": cpu_s,
        "send_ns": send_ns,
        "compute_us": compute_us,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.client", description=__doc__)
    parser.add_argument("kind", choices=sorted(CLIENTS))
    parser.add_argument("endpoint")
    parser.add_argument("--rate", type=float, default=100.0)
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--closed-seconds", type=float, default=2.0)
    parser.add_argument("--warmup", type=int, default=100)
    parser.add_argument("--timeout", type=float, default=1.0)
    parser.add_argument("--keys", type=Path, help="decision_curve: auh-deploy keys directory")
    args = parser.parse_args(argv)
    result = run(
        args.kind,
        args.endpoint,
        rate_hz=args.rate,
        seconds=args.seconds,
        closed_seconds=args.closed_seconds,
        warmup=args.warmup,
        timeout_s=args.timeout,
        keys=args.keys,
    )
    json.dump(result, sys.stdout)
    sys.stdout.write("\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
