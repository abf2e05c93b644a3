"""``auh-bench load``: many B1 clients against one ``auh-b2``, each with its own obstacle.

``auh-bench load --clients 8 --rate 200 --seconds 60 --json FILE`` starts one ``auh-b2`` on a
free loopback port and ``--clients`` client processes, each with its own DEALER (B1's real link,
:class:`controller_b1.link.B2Link`). Every client says HELLO, waits for a common start time, then
runs RANGES + DECIDE cycles at ``--rate`` Hz for ``--seconds``, each latency taken from the
cycle's intended send time.

Client ``i`` hovers at the origin heading north towards a waypoint 20 m north, with one round
obstacle across its bow: even clients have it on the left (west of the track), odd clients on the
right, each at its own offset and distance (:func:`obstacle`). So every answer must turn away from
that client's own obstacle (right, heading in (0, 180), for a left obstacle; left for a right
one), and a session that saw another client's sweeps would turn the wrong way.

Checked per client: DECIDEs sent against HEADINGs received that answer them (late ones count,
lost ones are listed), the side of every heading, and the whole heading sequence against a
reference: the same frames served by an in-process :class:`avoider_b2.service.B2Service` with
only that client's session. B2's VmRSS (``/proc/PID/status``) is sampled every second.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from protocol import Decide, Heading, Hello, Ranges, encode, float32_array, no_echo_m

MAX_RANGE_M = 15.0
"""Sonar detection range, paper Table 1."""
VEHICLE_RADIUS_M = 1.0
"""Half the 2 m diameter of Table 1."""
SAFETY_DISTANCE_M = 2.0
"""d_s: B1's default safety distance."""
SPEED_MPS = 0.8
"""Cruise speed, paper Table 1."""
MAX_YAW_RATE_DPS = 30.0
SECTORS = 360
TARGET_AHEAD_M = 20.0
"""The waypoint, straight ahead (north) of the vehicle at the origin."""
REPLY_TIMEOUT_S = 1.0
"""How long a cycle waits for its HEADING before the next one starts (a late one still counts)."""
REFERENCE_CYCLES = 40
"""Cycles the in-process reference serves; the answer must be steady over its last quarter, and
every later cycle of a client must give that steady answer."""
RSS_FLAT_KIB = 5 * 1024
"""Goal: B2's VmRSS at the end within 5 MiB of its value at the start."""


# --- each client's world (pure) -----------------------------------------------------------------


@dataclass(frozen=True)
class Obstacle:
    """A round obstacle, centre (x east, y north) and radius in metres."""

    x_m: float
    y_m: float
    radius_m: float


def obstacle(index: int) -> Obstacle:
    """Client ``index``'s obstacle: even on the left (west), odd on the right (east) of the
    track x = 0, overlapping it, 7 to 8.5 m ahead (past the 5 m danger range of Table 1, inside
    the 15 m detection range), each pair a little further out and further ahead."""
    side = -1.0 if index % 2 == 0 else 1.0
    pair = index // 2
    return Obstacle(side * (1.2 + 0.2 * (pair % 4)), 7.0 + 0.5 * (pair % 4), 2.0)


def turns_right(index: int) -> bool:
    """True when client ``index`` must turn right (its obstacle is on the left)."""
    return index % 2 == 0


def _ray_circle_m(bearing_deg: float, ob: Obstacle) -> float:
    # Ray from the origin along a compass bearing: direction (sin b, cos b) in (east, north).
    sx, sy = math.sin(math.radians(bearing_deg)), math.cos(math.radians(bearing_deg))
    b = -(ob.x_m * sx + ob.y_m * sy)
    disc = b * b - (ob.x_m**2 + ob.y_m**2 - ob.radius_m**2)
    if disc < 0.0:
        return math.inf
    near = -b - math.sqrt(disc)
    return near if near >= 0.0 else math.inf


def sweep_ranges_m(ob: Obstacle, bearings_deg: list[float]) -> list[float]:
    """Sonar model: range in metres from the origin along each bearing to ``ob``, or no echo
    (max + 1) beyond the 15 m detection range."""
    out = []
    for bearing in bearings_deg:
        range_m = _ray_circle_m(bearing, ob)
        out.append(range_m if range_m <= MAX_RANGE_M else no_echo_m(MAX_RANGE_M))
    return out


@dataclass(frozen=True)
class ClientWorld:
    """What client ``index`` sends every cycle: its sweep and its DECIDE pose and target."""

    index: int
    bearings_deg: tuple[float, ...]
    ranges_m: tuple[float, ...]

    def hello(self, seq: int) -> Hello:
        return Hello(
            seq,
            0,
            f"load-{self.index}",
            VEHICLE_RADIUS_M,
            SAFETY_DISTANCE_M,
            MAX_RANGE_M,
            SECTORS,
            MAX_YAW_RATE_DPS,
        )

    def ranges(self, seq: int) -> Ranges:
        return Ranges(
            seq,
            0,
            0.0,
            0.0,
            0.0,
            MAX_RANGE_M,
            float32_array(self.bearings_deg),
            float32_array(self.ranges_m),
        )

    def decide(self, seq: int) -> Decide:
        return Decide(seq, 0, 0.0, 0.0, 0.0, 0.0, TARGET_AHEAD_M, SPEED_MPS)


def world(index: int) -> ClientWorld:
    """Client ``index``'s sweep: bearings 0..359 deg against its own obstacle."""
    bearings = [float(b) for b in range(360)]
    return ClientWorld(index, tuple(bearings), tuple(sweep_ranges_m(obstacle(index), bearings)))


def reference_headings(index: int, cycles: int = REFERENCE_CYCLES) -> list[float | None]:
    """The headings (degrees, None when blocked) that one B2 session alone gives client
    ``index`` over ``cycles`` RANGES + DECIDE cycles after its HELLO, served in-process."""
    from avoider_b2.config import B2Config
    from avoider_b2.service import LOG, B2Service
    from protocol import decode

    quiet = LOG.level
    LOG.setLevel("WARNING")
    try:
        service = B2Service(B2Config())
        w = world(index)
        service.handle(b"ref", [encode(w.hello(1))], 0.0, 0)
        out: list[float | None] = []
        for cycle in range(cycles):
            service.handle(b"ref", [encode(w.ranges(2 + 2 * cycle))], 0.0, 0)
            reply = service.handle(b"ref", [encode(w.decide(3 + 2 * cycle))], 0.0, 0)
            assert reply is not None
            heading = decode(reply)
            if not isinstance(heading, Heading):
                raise RuntimeError(f"reference B2 answered {heading}")
            out.append(heading.heading_deg)
    finally:
        LOG.setLevel(quiet)
    return out


def wrong_side(heading_deg: float | None, right: bool) -> bool:
    """True when ``heading_deg`` does not turn the way it must (right: in (0, 180); left: in
    (180, 360)); a blocked answer (None) or straight ahead is wrong too."""
    if heading_deg is None:
        return True
    return not (0.0 < heading_deg < 180.0) if right else not (180.0 < heading_deg < 360.0)


def compare(headings: list[float | None], reference: list[float | None]) -> tuple[int, int | None]:
    """How many of a client's ``headings`` differ from ``reference`` extended by its last value,
    and the index of the first that does (None: all match)."""
    steady = reference[-1]
    diffs = 0
    first = None
    for i, got in enumerate(headings):
        want = reference[i] if i < len(reference) else steady
        same = (got is None and want is None) or (
            got is not None and want is not None and abs(got - want) <= 1e-6
        )
        if not same:
            diffs += 1
            first = i if first is None else first
    return diffs, first


# --- the client process -------------------------------------------------------------------------


def client(endpoint: str, index: int, rate_hz: float, seconds: float, start_at_s: float) -> dict:
    """One load client: HELLO until WELCOME, wait for ``start_at_s`` (``time.monotonic``, the
    same clock in every process), then RANGES + DECIDE at ``rate_hz`` for ``seconds``. Returns
    the counts, the latencies and the heading of every cycle in order."""
    from bench.client import wait_until_ns
    from bench.pacing import open_loop
    from controller_b1.link import B2Link, HelloParams

    w = world(index)
    link = B2Link(
        endpoint,
        HelloParams(
            VEHICLE_RADIUS_M,
            SAFETY_DISTANCE_M,
            MAX_RANGE_M,
            SECTORS,
            MAX_YAW_RATE_DPS,
            client=f"load-{index}",
        ),
    )
    answers: dict[int, float | None] = {}
    order: list[int] = []

    def take(timeout_s: float, want: int | None) -> bool:
        for message in link.receive(timeout_s):
            if isinstance(message, Heading) and message.answers in answers:
                answers[message.answers] = message.heading_deg
            if isinstance(message, Heading) and message.answers == want:
                return True
        return False

    def cycle() -> bool:
        link.ranges(0.0, 0.0, 0.0, MAX_RANGE_M, w.bearings_deg, w.ranges_m)
        seq, _ = link.decide(0.0, 0.0, 0.0, (0.0, TARGET_AHEAD_M), SPEED_MPS)
        order.append(seq)
        answers[seq] = math.nan
        deadline = time.perf_counter() + REPLY_TIMEOUT_S
        while time.perf_counter() < deadline:
            if take(deadline - time.perf_counter(), seq):
                return True
        return False

    try:
        link.hello()
        deadline = time.monotonic() + 30.0
        while not link.welcomed:
            if time.monotonic() > deadline:
                raise ConnectionError(f"no WELCOME from {endpoint}")
            link.receive(0.5)
        time.sleep(max(0.0, start_at_s - time.monotonic()))
        result = open_loop(
            cycle,
            rate_hz=rate_hz,
            count=max(1, round(rate_hz * seconds)),
            clock_ns=time.perf_counter_ns,
            wait_until_ns=wait_until_ns,
        )
        # Late answers to timed-out cycles still count as received (not lost).
        end = time.perf_counter() + 2.0
        while time.perf_counter() < end and any(math.isnan(answers[s] or 0.0) for s in order):
            take(0.1, None)
    finally:
        link.close()
    headings = [answers[s] for s in order]
    lost = [i for i, h in enumerate(headings) if h is not None and math.isnan(h)]
    return {
        "index": index,
        "decides_sent": len(order),
        "headings_received": len(order) - len(lost),
        "lost_cycles": lost[:20],
        "timeouts": result.timeouts,
        "late_starts": result.late_starts,
        "unsent": link.counters.unsent,
        "errors": link.counters.errors,
        "latencies_ns": result.latencies_ns,
        "headings": [None if h is None or math.isnan(h) else h for h in headings],
    }


# --- the benchmark shell ------------------------------------------------------------------------


@dataclass(frozen=True)
class LoadOptions:
    """How many clients, how fast and how long."""

    clients: int = 8
    rate_hz: float = 200.0
    seconds: float = 60.0
    start_delay_s: float = 5.0
    ready_timeout_s: float = 300.0


def _sample_until(pid: int, until_s: float, every_s: float) -> list[tuple[float, int]]:
    from bench.memory import memory_kib

    samples = []
    while True:
        now = time.monotonic()
        samples.append((now, memory_kib(pid)["VmRSS"]))
        if now >= until_s:
            return samples
        time.sleep(min(every_s, max(0.0, until_s - now)))


def run(options: LoadOptions) -> dict:
    """One ``auh-b2``, the clients, the checks: the ``auh-bench load`` JSON."""
    from bench import procs, stats
    from bench.b2proc import start_loopback_b2
    from bench.memory import memory_kib

    references = {i: reference_headings(i) for i in range(options.clients)}
    with tempfile.TemporaryDirectory(prefix="auh-load-") as tmp:
        b2_log = Path(tmp) / "b2.log"
        b2, endpoint = start_loopback_b2(b2_log, options.ready_timeout_s)
        children: list[tuple[subprocess.Popen[bytes], Path]] = []
        try:
            start_at_s = time.monotonic() + options.start_delay_s
            for index in range(options.clients):
                log = Path(tmp) / f"client-{index}.log"
                argv = procs.python_module(
                    "bench.load",
                    "client",
                    endpoint,
                    "--index",
                    str(index),
                    "--rate",
                    repr(options.rate_hz),
                    "--seconds",
                    repr(options.seconds),
                    "--start-at",
                    repr(start_at_s),
                )
                children.append((procs.spawn(argv, log_path=log, stdout=subprocess.PIPE), log))
            time.sleep(max(0.0, start_at_s - time.monotonic() + 0.5))
            samples = _sample_until(b2.pid, start_at_s + options.seconds - 0.5, 1.0)
            raws = []
            for child, log in children:
                try:
                    out, _ = child.communicate(timeout=options.seconds + 120.0)
                except subprocess.TimeoutExpired:
                    child.kill()
                    child.communicate()
                    raise procs.ChildError(
                        f"load client ran over:\n{procs.log_tail(log)}"
                    ) from None
                if child.returncode != 0:
                    raise procs.ChildError(
                        f"load client exited {child.returncode}:\n{procs.log_tail(log)}"
                    )
                raws.append(json.loads(out))
            memory_end = memory_kib(b2.pid)
        finally:
            for child, _ in children:
                if child.poll() is None:
                    child.kill()
                    child.wait()
            usage = procs.stop(b2)
    per_client = []
    all_latencies: list[int] = []
    for raw in raws:
        index = raw["index"]
        diffs, first = compare(raw["headings"], references[index])
        right = turns_right(index)
        wrong = sum(1 for h in raw["headings"] if wrong_side(h, right))
        ref_tail = references[index][-REFERENCE_CYCLES // 4 :]
        all_latencies.extend(raw["latencies_ns"])
        per_client.append(
            {
                "index": index,
                "obstacle": obstacle(index).__dict__,
                "must_turn": "right" if right else "left",
                "steady_heading_deg": references[index][-1],
                "reference_steady": len(set(ref_tail)) == 1,
                "decides_sent": raw["decides_sent"],
                "headings_received": raw["headings_received"],
                "lost": raw["decides_sent"] - raw["headings_received"],
                "lost_cycles": raw["lost_cycles"],
                "timeouts": raw["timeouts"],
                "late_starts": raw["late_starts"],
                "unsent": raw["unsent"],
                "wrong_side": wrong,
                "reference_mismatches": diffs,
                "first_mismatch": first,
                **{k: v for k, v in stats.latency_stats(raw["latencies_ns"]).items() if k != "n"},
            }
        )
    rss = [kib for _, kib in samples]
    return {
        "clients": options.clients,
        "rate_hz": options.rate_hz,
        "seconds": options.seconds,
        "per_client": per_client,
        "decides_sent": sum(c["decides_sent"] for c in per_client),
        "headings_received": sum(c["headings_received"] for c in per_client),
        "lost": sum(c["lost"] for c in per_client),
        "wrong_side": sum(c["wrong_side"] for c in per_client),
        "reference_mismatches": sum(c["reference_mismatches"] for c in per_client),
        "late_starts": sum(c["late_starts"] for c in per_client),
        "latency": stats.latency_stats(all_latencies),
        "rss_kib": {
            "start": rss[0],
            "end": rss[-1],
            "max": max(rss),
            "growth": rss[-1] - rss[0],
            "samples": len(rss),
            "vmhwm_end": memory_end.get("VmHWM"),
        },
        "b2_cpu_s": usage.cpu_s,
        "b2_exit": usage.returncode,
        "cpus": os.cpu_count(),
    }


def goals(result: dict) -> list[tuple[str, object, object, bool]]:
    """(goal, measured, limit, met) of a load run."""
    growth = result["rss_kib"]["growth"]
    return [
        ("lost replies", result["lost"], 0, result["lost"] == 0),
        ("answers turning the wrong way", result["wrong_side"], 0, result["wrong_side"] == 0),
        (
            "answers differing from the lone-session reference",
            result["reference_mismatches"],
            0,
            result["reference_mismatches"] == 0,
        ),
        ("B2 VmRSS growth start to end, KiB", growth, RSS_FLAT_KIB, abs(growth) <= RSS_FLAT_KIB),
    ]


def report(result: dict) -> str:
    """The human table of a load result."""
    from bench.table import render

    rows = [
        [
            c["index"],
            c["must_turn"],
            c["steady_heading_deg"],
            c["decides_sent"],
            c["headings_received"],
            c["wrong_side"],
            c["reference_mismatches"],
            c["p50_us"],
            c["p99_us"],
            c["max_us"],
        ]
        for c in result["per_client"]
    ]
    head = ["client", "turn", "steady deg", "DECIDE", "HEADING", "wrong", "diff", "p50 us"]
    head += ["p99 us", "max us"]
    lat = result["latency"]
    rss = result["rss_kib"]
    return "\n".join(
        [
            f"load: {result['clients']} clients x {result['rate_hz']:g} Hz x "
            f"{result['seconds']:g} s against one auh-b2 ({result['cpus']} CPUs)",
            render(head, rows),
            f"all clients: p50 {lat['p50_us']:.0f} us, p99 {lat['p99_us']:.0f} us, "
            f"p99.9 {lat['p999_us']:.0f} us, max {lat['max_us']:.0f} us; B2 CPU "
            f"{result['b2_cpu_s']:.1f} s over the run; {result['late_starts']} of "
            f"{result['decides_sent']} cycles started after their slot (clients short of CPU)",
            f"B2 VmRSS: start {rss['start']} KiB, end {rss['end']} KiB, max {rss['max']} KiB "
            f"({rss['samples']} samples), VmHWM {rss['vmhwm_end']} KiB",
            "",
            render(["goal", "measured", "limit", "met"], [list(g) for g in goals(result)]),
        ]
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.load", description=__doc__)
    sub = parser.add_subparsers(dest="mode", required=True)
    one = sub.add_parser("client", help="(internal) one load client; prints its JSON")
    one.add_argument("endpoint")
    one.add_argument("--index", type=int, required=True)
    one.add_argument("--rate", type=float, required=True)
    one.add_argument("--seconds", type=float, required=True)
    one.add_argument("--start-at", type=float, required=True)
    args = parser.parse_args(argv)
    result: dict[str, Any] = client(
        args.endpoint, args.index, args.rate, args.seconds, args.start_at
    )
    json.dump(result, sys.stdout)
    sys.stdout.write("\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
