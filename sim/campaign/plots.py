"""The campaign's pictures: ``summary.png`` (the coverage histogram, the clearance CDF, coverage
by family) and ``worst/``, the map of each of the worst missions, drawn from its run directory
the way ``auh-sil run`` draws ``map.png`` (:func:`sim.plots.map_figure` over
:func:`sim.report.score`)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from sim import plots as sim_plots
from sim import report
from sim.campaign.mission import WORLD_FILE
from sim.campaign.stats import OK
from sim.scenario import load_scenario

WORST_COUNT = 10
"""Missions drawn into ``worst/`` (issue 12)."""


def _group(row: Mapping[str, Any]) -> str:
    return str(row["family"] or row["world"])


def summary_figure(rows: Sequence[Mapping[str, Any]]) -> Figure:
    """Three panels over the flown missions: coverage histogram, the CDF of minimum clearance
    (missions with no obstacle have none and are left out), and coverage per family (per world
    for a campaign of scenarios)."""
    flown = [r for r in rows if r["exit_status"] == OK]
    figure = Figure(figsize=(13.0, 4.0), dpi=sim_plots.DPI)
    ax_hist, ax_cdf, ax_family = figure.subplots(1, 3)
    coverage = np.asarray([float(r["coverage"]) for r in flown])
    ax_hist.hist(coverage * 100.0, bins=20, range=(0.0, 100.0), color="tab:blue")
    ax_hist.set_xlabel("coverage (truth) [%]")
    ax_hist.set_ylabel("missions")
    ax_hist.set_title(f"coverage, {len(flown)} missions")
    clearance = np.sort(
        [float(r["min_clearance_m"]) for r in flown if r["min_clearance_m"] is not None]
    )
    if clearance.size:
        ax_cdf.step(clearance, np.arange(1, clearance.size + 1) / clearance.size, where="post")
    ax_cdf.axvline(0.0, color="tab:red", lw=0.8)
    ax_cdf.set_xlabel("minimum clearance [m]")
    ax_cdf.set_ylabel("fraction of missions")
    ax_cdf.set_title("clearance CDF")
    groups = sorted({_group(r) for r in flown})
    data = [[float(r["coverage"]) * 100.0 for r in flown if _group(r) == g] for g in groups]
    if groups:
        ax_family.boxplot(data)
        ax_family.set_xticks(range(1, len(groups) + 1), groups, rotation=30)
    ax_family.set_ylabel("coverage (truth) [%]")
    ax_family.set_title("coverage by family")
    figure.subplots_adjust(left=0.05, right=0.98, bottom=0.22, top=0.9, wspace=0.3)
    return figure


def map_picture(run_dir: Path, builtin: str | None, path: Path, title: str) -> None:
    """Draw a flown mission's map (its world from ``world.toml`` or the built-in) to ``path``,
    with ``title`` above it."""
    world = run_dir / WORLD_FILE
    scenario = load_scenario(world if world.exists() else str(builtin))
    run = report.load_run(run_dir)
    _, covered = report.score(run, scenario, wall_s=0.0, b2_restarts=0)
    figure = sim_plots.map_figure(scenario, run.trajectory, run.mission, covered)
    figure.suptitle(title, fontsize=9)
    figure.savefig(path)
