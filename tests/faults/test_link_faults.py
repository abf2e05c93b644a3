"""A faulty link: a proxy between B1 and B2 that drops, delays, duplicates and reorders frames."""

from __future__ import annotations

import csv
import random
import sys
from pathlib import Path

import pytest
from faultrun import failsafe_config, run_b1, start_and_wait

from sim.faultproxy import LinkFaults, schedule

pytestmark = [pytest.mark.fault, pytest.mark.slow, pytest.mark.wallclock]

DELAY_MS = 50
"""Added to every frame each way: a 100 ms round trip (a tether or a board-to-board link is
well under 1 ms)."""
STALL_S = 0.3
"""B1's lockstep stall limit here: a lost DECIDE or HEADING is waited out this long (about a
third of paper-p2p's round trips are lost: the default 5 s would spend many minutes on them),
still three times the proxy's 100 ms round trip and above its slowest (200 ms: both frames held
back to be reordered)."""


def test_the_schedule_drops_delays_duplicates_and_reorders_at_the_configured_rates() -> None:
    faults = LinkFaults(drop_prob=0.2, delay_s=0.1, duplicate_prob=0.05, reorder_prob=0.05)
    rng = random.Random(7)
    outcomes = [schedule(faults, rng, 0.0) for _ in range(20000)]
    dropped = sum(1 for times, _ in outcomes if not times) / len(outcomes)
    kept = [(times, reordered) for times, reordered in outcomes if times]
    duplicated = sum(1 for times, _ in kept if len(times) == 2) / len(kept)
    reordered = sum(1 for _, r in kept if r) / len(kept)
    assert abs(dropped - 0.2) < 0.01
    assert abs(duplicated - 0.05) < 0.006 and abs(reordered - 0.05) < 0.006
    assert min(t for times, _ in kept for t in times) == pytest.approx(0.1)


@pytest.mark.slow
def test_mission_completes_through_20_percent_loss_and_50_ms_delay(
    b2_endpoint: str, tmp_path: Path
) -> None:
    """GIVEN 20% loss and 50 ms delay each way, plus duplicated and reordered frames
    WHEN B1 flies paper-p2p through the proxy
    THEN it reaches the target with 0 collisions, and every HEADING it acted on answered its
    latest DECIDE within the lockstep stall limit (lost ones were waited out and held for, then
    asked again).
    """
    proxy, match = start_and_wait(
        [
            sys.executable,
            "-m",
            "sim.faultproxy",
            "--listen",
            "tcp://127.0.0.1:0",
            "--upstream",
            b2_endpoint,
            "--drop",
            "0.2",
            "--delay-ms",
            str(DELAY_MS),
            "--duplicate",
            "0.05",
            "--reorder",
            "0.05",
            "--seed",
            "11",
        ],
        r"READY listen=(\S+)",
        tmp_path / "proxy.log",
    )
    try:
        config = failsafe_config(tmp_path / "b1.toml", lockstep_stall_s=STALL_S)
        run = run_b1(match.group(1), tmp_path, "--scenario", "paper-p2p", *config)
    finally:
        proxy.stop()
    assert run.returncode == 0, run.log[-2000:]
    assert run.truth["collisions"] == 0
    mission = run.mission
    assert mission["completed"] is True
    assert mission["attempted_waypoints"] != mission["waypoints"]
    with open(tmp_path / "decisions.csv") as handle:
        rows = list(csv.DictReader(handle))
    acted = [r for r in rows if r["mode"] != "timeout"]
    assert acted, "no decision got through"
    assert all(float(r["rtt_us"]) <= STALL_S * 1e6 for r in acted)
    assert mission["timeouts"] >= 1  # 20 % loss each way: some round trip was lost
    # Nothing acted on can have come back faster than the delay added each way.
    assert min(float(r["rtt_us"]) for r in acted) >= 2 * DELAY_MS * 1e3
    seqs = [int(r["seq"]) for r in rows]
    assert seqs == sorted(seqs) and len(set(seqs)) == len(seqs)
