"""``auh-bench backend``: what the simulator costs B1 per control cycle, without B1 or B2.

One cycle is what B1 asks of the sim backend every control period: ``advance(0.1)`` (whole
physics steps, each with its clearance check against every obstacle) and one ``sonar.ping()``.
The vehicle cruises at full speed and turns 97 deg every 200 cycles (20 s simulated), so over a
run it crosses the scenario's obstacles from many sides. Each cycle is timed on its own with
``time.perf_counter_ns``; percentiles are nearest-rank (:mod:`bench.stats`). The real-time
factor is simulated seconds per wall second at the median cycle: the ceiling the sim puts on a
lockstep SIL run before B1 and B2 spend anything.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

from bench import stats
from bench.table import render

SCENARIOS = ("open", "paper-p2p", "paper-case1", "paper-case2")
"""The built-in scenarios, emptiest first."""
CYCLES = 20_000
"""Timed cycles per scenario: half an hour of simulated time, about a second of wall time."""
PERIOD_S = 0.1
"""B1's control period (its default ``period_s``)."""
TURN_EVERY = 200
"""Cycles between two turns of the commanded heading."""
TURN_DEG = 97.0
"""Each turn: not a divisor of 360, so the headings do not repeat for a long while."""


def commanded_headings(start_deg: float, cycles: int) -> list[float]:
    """The heading commanded in each of ``cycles`` cycles: ``start_deg`` turned by
    :data:`TURN_DEG` at cycle 0 and every :data:`TURN_EVERY` cycles after, in [0, 360)."""
    out = []
    heading = start_deg
    for i in range(cycles):
        if i % TURN_EVERY == 0:
            heading = (heading + TURN_DEG) % 360.0
        out.append(heading)
    return out


def figures(samples_ns: Sequence[int], period_s: float = PERIOD_S) -> dict[str, float | int]:
    """The latency statistics of the cycles (µs) and the real-time factor at the median."""
    out = stats.latency_stats(samples_ns)
    out["sim_s_per_wall_s"] = stats.ratio(period_s * 1e6, float(out["p50_us"]))
    return out


def measure(scenario: str, cycles: int = CYCLES) -> dict[str, float | int]:
    """Time ``cycles`` control cycles of the sim backend on ``scenario``."""
    from sim.backend import make_backend

    backend = make_backend(scenario)
    samples_ns = []
    try:
        speed_mps = backend.vehicle.max_speed_mps
        for heading_deg in commanded_headings(backend.mission.start_heading_deg, cycles):
            backend.vehicle.command(speed_mps, heading_deg)
            start_ns = time.perf_counter_ns()
            backend.advance(PERIOD_S)
            backend.sonar.ping()
            samples_ns.append(time.perf_counter_ns() - start_ns)
    finally:
        backend.close()
    return figures(samples_ns)


def run(scenarios: Sequence[str] = SCENARIOS, cycles: int = CYCLES) -> dict:
    """Every scenario in turn: the ``auh-bench backend`` JSON."""
    return {
        "cycles": cycles,
        "period_s": PERIOD_S,
        "scenarios": {name: measure(name, cycles) for name in scenarios},
    }


def report(result: dict) -> str:
    """The human table of a backend result."""
    rows = [
        [name, s["n"], s["p50_us"], s["p90_us"], s["p99_us"], s["max_us"], s["sim_s_per_wall_s"]]
        for name, s in result["scenarios"].items()
    ]
    head = ["scenario", "cycles", "p50 us", "p90 us", "p99 us", "max us", "sim s / wall s"]
    return "\n".join(
        [
            f"sim backend, one B1 control cycle (advance({result['period_s']:g}) + one ping), "
            f"{result['cycles']} cycles per scenario",
            render(head, rows),
        ]
    )
