"""B1 never acts on a HEADING that does not answer its latest DECIDE, or that comes too late.

B1 flies lockstep SIL here, where "too late" is past the wall-clock stall limit (the simulation
waits for B2 up to it, and a slow answer within it is flown: tests/faults/test_slow_b2.py); the
test sets that limit below the stand-in's delay. The real-time 500 ms rule has its unit tests
(tests/controller_b1/test_control_loop.py)."""

from __future__ import annotations

import csv
import itertools
import math
import time
from pathlib import Path

import pytest
import zmq
from faultrun import b1_argv, failsafe_config

import protocol
from protocol import transport
from sim.processes import LoggedProcess
from sim.scenario import load_scenario

pytestmark = [pytest.mark.fault, pytest.mark.slow, pytest.mark.wallclock]


STALL_S = 0.3
"""B1's lockstep stall limit here: well below the stand-in's 600 ms, so every answer is late."""


def test_wrong_and_late_answers_are_never_flown(tmp_path: Path) -> None:
    """GIVEN a B2 stand-in (a real ROUTER) that answers every DECIDE twice, once naming the
    previous seq at once and once naming the right seq 600 ms later (past B1's 300 ms stall
    limit) WHEN B1 flies paper-p2p against it in lockstep until it needs its first decision
    THEN every DECIDE times out, B1 holds, and the vehicle only brakes where it asked."""
    context = zmq.Context()
    server = transport.router(context, "tcp://127.0.0.1:0")
    endpoint = transport.bound_endpoint(server)
    config = failsafe_config(tmp_path / "b1.toml", lockstep_stall_s=STALL_S)
    argv = b1_argv(endpoint, tmp_path, "--scenario", "paper-p2p", *config)
    b1 = LoggedProcess(argv, tmp_path / "b1.log")
    late: list[tuple[float, bytes, int]] = []
    decides: list[int] = []
    seq = 0
    try:
        deadline = time.monotonic() + 120.0
        while time.monotonic() < deadline and len(decides) < 6:
            now = time.monotonic()
            for due, peer, answers in [item for item in late if item[0] <= now]:
                late.remove((due, peer, answers))
                seq += 1
                reply = protocol.Heading(seq, 0, answers, 90.0, "avoiding", 1.0)
                server.send_multipart([peer, protocol.encode(reply)])
            if not server.poll(20):
                continue
            peer, frame = server.recv_multipart()
            message = protocol.decode(frame)
            seq += 1
            if isinstance(message, protocol.Hello):
                server.send_multipart(
                    [peer, protocol.encode(protocol.Welcome(seq, 0, message.seq, {}))]
                )
            elif isinstance(message, protocol.Decide):
                decides.append(message.seq)
                wrong = protocol.Heading(seq, 0, message.seq - 1, 270.0, "avoiding", 1.0)
                server.send_multipart([peer, protocol.encode(wrong)])
                late.append((time.monotonic() + 0.6, peer, message.seq))
        assert len(decides) >= 6, "B1 never asked for enough decisions"
    finally:
        b1.stop()
        server.close()
        context.term()
    with open(tmp_path / "decisions.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert rows and {r["mode"] for r in rows} == {"timeout"}
    with open(tmp_path / "trajectory.csv") as handle:
        steps = list(csv.DictReader(handle))
    assert steps[0]["mode"] == "cruise"  # lockstep: no hold before the session
    first_ask = next(i for i, s in enumerate(steps) if s["mode"] == "hold")
    held = steps[first_ask:]
    # Neither answer is ever flown: no desired heading while held, and the vehicle only brakes
    # from where it asked (a guarded decision can be asked while it moves), within v^2 / 2a.
    assert all(s["desired_heading_deg"] == "" for s in held)
    path_m = sum(
        math.dist((float(a["x_m"]), float(a["y_m"])), (float(b["x_m"]), float(b["y_m"])))
        for a, b in itertools.pairwise(held)
    )
    vehicle = load_scenario("paper-p2p").vehicle
    assert path_m <= vehicle.max_speed_mps**2 / (2.0 * vehicle.accel_mps2) + 0.01
    assert {s["mode"] for s in held} <= {"hold", "sweep"}
