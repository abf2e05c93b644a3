"""The picture of a world before any run: the area, the obstacles, the planned boustrophedon
path B1 will fly and the start. ``sim.plots.map_figure`` draws a flown mission over the same
map; this draws the world alone, in its colours and size (matplotlib's Agg canvas, no pyplot).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from sim.plots import DPI, OBSTACLE_COLOUR, draw_world, map_size_in
from sim.scenario import Scenario
from sim.worlds.base import plan_for
from sim.worlds.shapes_geo import obstacle_points


def world_figure(scenario: Scenario, title: str | None = None) -> Figure:
    """The world of ``scenario`` with the plan B1 flies from its start."""
    figure = Figure(figsize=map_size_in(scenario.world.area), dpi=DPI)
    FigureCanvasAgg(figure)
    ax = figure.add_subplot()
    draw_world(ax, scenario.world)
    area = np.asarray(scenario.world.area)
    start = (scenario.start_x_m, scenario.start_y_m)
    spec = scenario.mission_spec()
    plan = plan_for(scenario.world.area, start, spec.lane_heading_deg)
    planned = np.asarray([start, *((w.x_m, w.y_m) for w in plan.waypoints)])
    ax.plot(
        *planned.T, "--", color="tab:blue", lw=1.0, marker=".", ms=4, zorder=3, label="planned path"
    )
    ax.plot(*start, marker="o", color="black", ms=6, linestyle="none", zorder=5, label="start")
    handles, _ = ax.get_legend_handles_labels()
    handles.append(Patch(facecolor=OBSTACLE_COLOUR, edgecolor="black", label="obstacle"))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    # Obstacles across the edge are drawn whole.
    outlines = [np.asarray(obstacle_points(o)) for o in scenario.world.obstacles]
    xs = np.concatenate([area[:, 0], planned[:, 0], *(o[:, 0] for o in outlines)])
    ys = np.concatenate([area[:, 1], planned[:, 1], *(o[:, 1] for o in outlines)])
    ax.set_xlim(xs.min() - 2.0, xs.max() + 2.0)
    ax.set_ylim(ys.min() - 2.0, ys.max() + 2.0)
    ax.set_aspect("equal")
    ax.set_xlabel("x east [m]")
    ax.set_ylabel("y north [m]")
    ax.set_title(title or scenario.name)
    figure.subplots_adjust(left=0.08, right=0.75, bottom=0.09, top=0.93)
    return figure


def save_world_png(scenario: Scenario, path: Path, title: str | None = None) -> Path:
    """Draw the world into ``path`` (a PNG); returns the path."""
    world_figure(scenario, title).savefig(path)
    return path
