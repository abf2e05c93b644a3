"""The well-behaved client served beside the fuzz, in its own process, and the split of its
cycles into those due inside a burst and the others; and the final probe of B2."""

from __future__ import annotations

import json
import select
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import zmq

from bench import payload, procs, stats
from protocol import Heading, Welcome, decode, encode
from protocol.transport import dealer


def probe(endpoint: str, timeout_s: float = 5.0) -> dict[str, object]:
    """A fresh client's HELLO, then RANGES + DECIDE near the wall: what came back."""
    context = zmq.Context()
    sock = dealer(context, endpoint)
    out: dict[str, object] = {"welcome": False, "heading": None, "mode": None}
    try:
        sock.send(encode(payload.hello(1, 1, "probe")))
        if sock.poll(int(timeout_s * 1000), zmq.POLLIN):
            out["welcome"] = isinstance(decode(sock.recv()), Welcome)
        sock.send(encode(payload.wall_sweep(2, 1)))
        sock.send(encode(payload.decide(3, 1)))
        if sock.poll(int(timeout_s * 1000), zmq.POLLIN):
            reply = decode(sock.recv())
            if isinstance(reply, Heading) and reply.answers == 3:
                out["heading"] = reply.heading_deg
                out["mode"] = reply.mode
    finally:
        sock.close(0)
        context.term()
    return out


def good_client(endpoint: str, rate_hz: float, seconds: float | None) -> dict[str, object]:
    """The well-behaved client: B1's link, HELLO, 50 warm-up cycles, then RANGES + DECIDE at
    ``rate_hz`` for ``seconds`` (None: until stdin closes). Each cycle's latency is taken from
    its intended send time t0 + i / rate (``time.monotonic_ns``, the clock every process on the
    host shares, so the parent can tell which cycles ran while the fuzzer was sending)."""
    from bench.client import SPIN_NS, DecisionClient

    client = DecisionClient(endpoint, timeout_s=1.0)
    intended: list[int] = []
    latencies: list[int | None] = []
    period_ns = round(1e9 / rate_hz)
    try:
        for _ in range(50):
            client.cycle()
        start_ns = time.monotonic_ns()
        deadline_ns = None if seconds is None else start_ns + round(seconds * 1e9)
        index = 0
        while True:
            due_ns = start_ns + index * period_ns
            index += 1
            wait_ns = due_ns - time.monotonic_ns()
            if wait_ns > SPIN_NS:
                time.sleep((wait_ns - SPIN_NS) / 1e9)
            while time.monotonic_ns() < due_ns:
                pass
            answered = client.cycle()
            intended.append(due_ns)
            latencies.append(time.monotonic_ns() - due_ns if answered else None)
            if deadline_ns is not None and due_ns >= deadline_ns:
                break
            if deadline_ns is None and index % 10 == 0 and select.select([sys.stdin], [], [], 0)[0]:
                break
    finally:
        client.close()
    return {"intended_ns": intended, "latencies_ns": latencies}


def split_by_windows(
    intended_ns: list[int], latencies_ns: list[int | None], windows_ns: list[tuple[int, int]]
) -> tuple[list[int | None], list[int | None]]:
    """The good client's cycles (latency, None when unanswered) split by whether their intended
    send time fell inside a fuzz window [start, end): (quiet, under fuzz)."""
    quiet: list[int | None] = []
    loud: list[int | None] = []
    for due_ns, latency_ns in zip(intended_ns, latencies_ns, strict=True):
        inside = any(start <= due_ns < end for start, end in windows_ns)
        (loud if inside else quiet).append(latency_ns)
    return quiet, loud


def good_summary(latencies_ns: list[int | None]) -> dict[str, object]:
    """The statistics of the good client's answered cycles, with its cycle and timeout counts."""
    out: dict[str, object] = dict(stats.latency_stats([x for x in latencies_ns if x is not None]))
    out["cycles"] = len(latencies_ns)
    out["timeouts"] = sum(1 for x in latencies_ns if x is None)
    return out


def start_good(
    endpoint: str, rate_hz: float, log: Path, seconds: float | None
) -> subprocess.Popen[bytes]:
    """Spawn the good client (``python -m bench.fuzz good``) with its stdin open: it runs until
    stdin closes, or for ``seconds`` when given."""
    argv = procs.python_module("bench.fuzz", "good", endpoint, "--rate", repr(rate_hz))
    if seconds is not None:
        argv += ["--seconds", repr(seconds)]
    with open(log, "wb") as err:
        return subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=err)


def finish_good(child: subprocess.Popen[bytes], log: Path, timeout_s: float) -> dict[str, Any]:
    """Close the good client's stdin (its signal to stop) and read the JSON it printed."""
    try:
        out, _ = child.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        child.kill()
        child.communicate()
        raise procs.ChildError(f"good client ran over {timeout_s:g} s") from None
    if child.returncode != 0:
        raise procs.ChildError(f"good client exited {child.returncode}:\n{procs.log_tail(log)}")
    return json.loads(out)
