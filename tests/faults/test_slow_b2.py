"""A slow B2 changes nothing in lockstep: the simulation waits for it, so the mission is the same.

Every frame between B1 and B2 goes through the fault proxy with a fixed delay (no loss, no
reordering), so each answer, the WELCOME included, comes back 100 ms after B1 asked: past the
real-time deadline, within the lockstep stall limit. Both runs set that deadline
(``failsafe.decide_deadline_s``) to 50 ms instead of 500 ms, so that a round trip twice the
deadline costs paper-p2p's few hundred decisions tens of seconds of wall time rather than
minutes.
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import pytest
from faultrun import failsafe_config, run_b1, start_and_wait

pytestmark = [pytest.mark.fault, pytest.mark.slow, pytest.mark.wallclock]

DEADLINE_S = 0.05
"""B1's real-time deadline in both runs (``failsafe.decide_deadline_s``, 0.5 s by default)."""
DELAY_MS = 50
"""Each way: a 100 ms round trip, twice the deadline (the stall limit stays at its 5 s)."""


def test_a_100_ms_round_trip_gives_the_same_trajectory_byte_for_byte(
    b2_endpoint: str, tmp_path: Path
) -> None:
    """GIVEN paper-p2p flown in lockstep straight to B2, and again through a proxy that delays
    every frame 50 ms each way, both with a 50 ms real-time deadline WHEN the two
    trajectory.csv files are compared THEN they are byte for byte the same: every decision took
    at least 100 ms of wall time, twice the deadline, yet none timed out or held, and the slow
    WELCOME added no step at the start."""
    config = failsafe_config(tmp_path / "b1.toml", decide_deadline_s=DEADLINE_S)
    direct = run_b1(b2_endpoint, tmp_path / "direct", "--scenario", "paper-p2p", *config)
    assert direct.returncode == 0, direct.log[-2000:]
    proxy, match = start_and_wait(
        [
            sys.executable,
            "-m",
            "sim.faultproxy",
            "--listen",
            "tcp://127.0.0.1:0",
            "--upstream",
            b2_endpoint,
            "--delay-ms",
            str(DELAY_MS),
        ],
        r"READY listen=(\S+)",
        tmp_path / "proxy.log",
    )
    try:
        slow = run_b1(match.group(1), tmp_path / "slow", "--scenario", "paper-p2p", *config)
    finally:
        proxy.stop()
    assert slow.returncode == 0, slow.log[-2000:]
    with open(tmp_path / "slow" / "decisions.csv") as handle:
        rows = list(csv.DictReader(handle))
    # Every answer came back past the deadline: a real-time B1 would have acted on none.
    assert rows and min(float(r["rtt_us"]) for r in rows) >= 2 * DELAY_MS * 1e3 > DEADLINE_S * 1e6
    assert slow.mission["timeouts"] == 0 and slow.mission["holds"] == 0
    assert slow.mission["decisions"] == direct.mission["decisions"] > 0
    one = (tmp_path / "direct" / "trajectory.csv").read_bytes()
    two = (tmp_path / "slow" / "trajectory.csv").read_bytes()
    assert one.count(b"\n") > 100
    assert one == two
