"""A slow B2 changes nothing in lockstep: the simulation waits for it, so the mission is the same.

Every frame between B1 and B2 goes through the fault proxy with a fixed delay (no loss, no
reordering), so each answer, the WELCOME included, comes back 800 ms after B1 asked: past the
500 ms real-time deadline, within the lockstep stall limit.
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import pytest
from faultrun import run_b1, start_and_wait

pytestmark = [pytest.mark.fault, pytest.mark.slow]

DELAY_MS = 400
"""Each way: an 800 ms round trip."""


def test_an_800_ms_round_trip_gives_the_same_trajectory_byte_for_byte(
    b2_endpoint: str, tmp_path: Path
) -> None:
    """GIVEN paper-p2p flown in lockstep straight to B2, and again through a proxy that delays
    every frame 400 ms each way WHEN the two trajectory.csv files are compared THEN they are
    byte for byte the same: every decision took at least 800 ms of wall time, yet none timed
    out or held, and the slow WELCOME added no step at the start."""
    direct = run_b1(b2_endpoint, tmp_path / "direct", "--scenario", "paper-p2p")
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
        slow = run_b1(match.group(1), tmp_path / "slow", "--scenario", "paper-p2p")
    finally:
        proxy.stop()
    assert slow.returncode == 0, slow.log[-2000:]
    with open(tmp_path / "slow" / "decisions.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert rows and min(float(r["rtt_us"]) for r in rows) >= 2 * DELAY_MS * 1e3
    assert slow.mission["timeouts"] == 0 and slow.mission["holds"] == 0
    assert slow.mission["decisions"] == direct.mission["decisions"] > 0
    one = (tmp_path / "direct" / "trajectory.csv").read_bytes()
    two = (tmp_path / "slow" / "trajectory.csv").read_bytes()
    assert one.count(b"\n") > 100
    assert one == two
