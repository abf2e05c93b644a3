"""``auh-bench campaign``: missions per core-hour of ``auh-sil campaign`` end to end (both real
processes per mission, the report included, plots off), on paper-case2 and on ``mixed`` random
worlds, and where a mission's time goes.

Each workload is one real campaign on the local pool (``--jobs``, default the cores) in a
scratch directory. Missions per core-hour is missions x 3600 / (wall seconds x jobs). The split
is the mean per mission, measured in the worker (:func:`sim.campaign.mission.fly`): B2's start
to READY (near 0 for the missions after a worker's first: its B2 serves them all), B1's start to
its first log line, the flight, and the report with the teardown.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from bench.table import render
from sim.campaign import cli
from sim.campaign import mission as one
from sim.campaign.plan import Runner
from sim.sil import RunOptions, run_mission

SCENARIO = "paper-case2"
"""The paper's case 2, the workload the issue sets the goal on."""
GOAL_PER_CORE_HOUR = 3000.0
"""Issue 12's goal for paper-case2, end to end, report included."""
SPLIT = ("b2_start_s", "b1_start_s", "flying_s", "report_s")
"""The parts of a mission's time, in order."""


def figures(summary: Mapping[str, Any]) -> dict[str, Any]:
    """The benchmark's figures from a campaign's ``summary.json``: counts, throughput, the mean
    split in seconds and each part's share of the mean total."""
    throughput = summary["throughput"] or {}
    split = throughput.get("mean_split_s") or {}
    total = split.get("total_s")
    shares = {
        key: (split[key] / total if total and split.get(key) is not None else None) for key in SPLIT
    }
    return {
        "missions": summary["missions"],
        "failed": summary["failed"],
        "jobs": throughput.get("cores"),
        "wall_s": throughput.get("wall_s"),
        "missions_per_core_hour": throughput.get("missions_per_core_hour"),
        "split_s": {key: split.get(key) for key in (*SPLIT, "total_s")},
        "share": shares,
    }


def _campaign(argv: list[str]) -> dict[str, Any]:
    with tempfile.TemporaryDirectory(prefix="auh-bench-campaign-") as scratch:
        out = Path(scratch) / "c"
        runner = Runner(RunOptions, run_mission)
        cli.main(["campaign", *argv, "--out", str(out), "--no-plots"], runner)
        summary: dict[str, Any] = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    return summary


def run(
    missions: int = 40,
    worlds: int = 20,
    jobs: int | None = None,
    profile: str = "ideal",
    scenario: str = SCENARIO,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Fly ``missions`` seeds of ``scenario`` and ``worlds`` mixed worlds (seed 1; skipped, with
    the reason, where this build has no random worlds or ``worlds`` is 0)."""
    jobs = jobs or os.cpu_count() or 1
    common = ["--jobs", str(jobs), "--profile", profile]
    result: dict[str, Any] = {"jobs": jobs, "profile": profile, "workloads": {}}
    if progress is not None:
        progress(f"campaign: {missions} missions of {scenario} on {jobs} jobs")
    summary = _campaign(["--scenarios", scenario, "--seeds", f"1-{missions}", *common])
    result["workloads"][scenario] = figures(summary)
    if worlds < 1:
        result["workloads"]["mixed"] = {"skipped": "--worlds 0"}
    elif "mixed" not in one.families():
        result["workloads"]["mixed"] = {"skipped": "this build has no sim.worlds family 'mixed'"}
    else:
        if progress is not None:
            progress(f"campaign: {worlds} mixed worlds on {jobs} jobs")
        summary = _campaign(["--family", "mixed", "--worlds", str(worlds), "--seeds", "1", *common])
        result["workloads"]["mixed"] = figures(summary)
    return result


def report(result: Mapping[str, Any]) -> str:
    """The human table: one row per workload."""
    headers = [
        "workload",
        "missions",
        "failed",
        "per core-h",
        "b2 start",
        "b1 start",
        "flying",
        "report",
        "total s",
    ]
    rows: list[list[object]] = []
    skipped = []
    for name, found in result["workloads"].items():
        if "skipped" in found:
            skipped.append(f"{name}: skipped ({found['skipped']})")
            continue
        split = found["split_s"]
        rows.append(
            [
                name,
                found["missions"],
                found["failed"],
                found["missions_per_core_hour"],
                *(split[key] for key in (*SPLIT, "total_s")),
            ]
        )
    title = (
        f"auh-bench campaign: {result['jobs']} jobs, profile {result['profile']}; mean seconds "
        f"per mission; goal {GOAL_PER_CORE_HOUR:.0f} {SCENARIO} missions per core-hour"
    )
    return "\n".join([title, "", render(headers, rows, digits=2), *skipped])
