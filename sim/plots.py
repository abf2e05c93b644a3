"""The mission's pictures, as the paper draws them: ``map.png`` (Figures 5b, 11, 12),
``heading.png`` (Figures 9, 13) and ``polar_<n>.png`` (Figure 8).

Host only: matplotlib through its Agg canvas (no pyplot, no display, no global state), imported
by ``auh-sil`` after the run, never by the simulator backend B1 loads. Each figure is built by a
function that returns the :class:`~matplotlib.figure.Figure`, so its axes can be checked without
looking at pixels; :func:`draw_all` saves them. Headings on the polar plots follow the paper:
0 deg at the top (north), clockwise.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Patch, PathPatch
from matplotlib.patches import Polygon as PolygonPatch
from matplotlib.path import Path as MplPath

from sim.metrics import Coverage, _segment_distance
from sim.raster import Raster, side_masks
from sim.reach import counted, patches_of
from sim.report import RunRecord, Trajectory, heading_for_plot
from sim.scenario import Scenario
from sim.world import CircleObstacle, World

LARBOARD_RGB = (0.565, 0.933, 0.565)
"""Green for the larboard swath, as the paper's Figure 5b."""
STARBOARD_RGB = (1.0, 0.855, 0.725)
"""Peachpuff for the starboard swath, as the paper's Figure 5b."""
OBSTACLE_COLOUR = "0.35"
LOG_RADIUS_ABOVE = 20.0
"""The primary histogram's radius turns logarithmic when its peak exceeds this many tau_low."""
DPI = 110
MAX_IMAGE_CELLS = 1200
"""The swath image's most cells across: beyond it (a map 300 m across at 0.25 m) the sides are
drawn on a coarser raster, never finer than the map's pixels (about 700 across)."""
MAX_DRAWN_POINTS = 20_000
"""A track longer than this is decimated for drawing (never for scoring)."""
UNREACHABLE_STYLE = {
    "enclosed": ("xx", "tab:purple"),
    "narrow_passage": ("//", "tab:orange"),
    "outside_fence": ("\\\\", "tab:brown"),
}
"""Hatch and colour of each reason an unreachable region is given (:mod:`sim.reach`)."""
HEADING_BINS = 2000
"""The heading plot keeps each bin's extremes when a mission has more steps than pixels."""


def draw_world(ax: Axes, world: World) -> None:
    """The survey area's outline and the obstacles, as every map draws them."""
    area = np.asarray(world.area)
    ax.add_patch(PolygonPatch(area, closed=True, fill=False, edgecolor="black", lw=1.2, zorder=1))
    for obstacle in world.obstacles:
        if isinstance(obstacle, CircleObstacle):
            patch: Patch = Circle(obstacle.center, obstacle.radius_m)
        else:
            patch = PolygonPatch(np.asarray(obstacle.points), closed=True)
        patch.set(facecolor=OBSTACLE_COLOUR, edgecolor="black", zorder=2)
        ax.add_patch(patch)


def _figure(width_in: float, height_in: float) -> Figure:
    figure = Figure(figsize=(width_in, height_in), dpi=DPI)
    FigureCanvasAgg(figure)
    return figure


def swath_image(coverage: Coverage) -> np.ndarray:
    """RGBA image (rows from the south) of the swept cells: starboard in peachpuff, larboard in
    green, cells swept on both sides (by different legs) in their mix; unswept transparent."""
    return side_image(coverage.larboard, coverage.starboard)


def side_image(larboard: np.ndarray, starboard: np.ndarray) -> np.ndarray:
    """The RGBA image of :func:`swath_image` from the two side masks."""
    image = np.zeros((*larboard.shape, 4), dtype=np.float64)
    both = larboard & starboard
    image[starboard, :3] = STARBOARD_RGB
    image[larboard, :3] = LARBOARD_RGB
    image[both, :3] = [(a + b) / 2.0 for a, b in zip(LARBOARD_RGB, STARBOARD_RGB, strict=True)]
    image[larboard | starboard, 3] = 1.0
    return image


def swath_picture(coverage: Coverage) -> tuple[np.ndarray, tuple[float, float, float, float]]:
    """The map's swath image and its extent: :func:`swath_image` itself, or on a raster more
    than :data:`MAX_IMAGE_CELLS` across, the sides drawn on a coarser raster from the decimated
    path, since the picture cannot show finer (and a full-size RGBA image of 1 km^2 at 0.25 m
    would take 500 MB)."""
    raster = coverage.raster
    rows, cols = raster.shape
    if max(rows, cols) <= MAX_IMAGE_CELLS:
        return swath_image(coverage), raster.extent()
    factor = math.ceil(max(rows, cols) / MAX_IMAGE_CELLS)
    res = raster.resolution_m * factor
    shape = (math.ceil(rows / factor), math.ceil(cols / factor))
    coarse = Raster(raster.x0_m, raster.y0_m, res, shape)
    path = coverage.path[decimate(coverage.path, res / 4.0)]
    return side_image(*side_masks(path, coverage.swath_m, coarse)), coarse.extent()


def decimate(points: np.ndarray, tolerance_m: float) -> np.ndarray:
    """Indices of the points of a polyline to draw: Ramer-Douglas-Peucker, so the drawn line
    strays at most ``tolerance_m`` from the real one; both ends always kept."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    n = len(points)
    keep = np.zeros(n, dtype=bool)
    keep[[0, n - 1]] = n > 0
    stack = [(0, n - 1)]
    while stack:
        i, j = stack.pop()
        if j - i < 2:
            continue
        (ax, ay), (bx, by) = points[i], points[j]
        inner = points[i + 1 : j]
        d = _segment_distance(inner[:, 0], inner[:, 1], ax, ay, bx, by)
        k = int(np.argmax(d))
        if d[k] > tolerance_m:
            keep[i + 1 + k] = True
            stack += [(i, i + 1 + k), (i + 1 + k, j)]
    return np.flatnonzero(keep)


def track_for_drawing(points: np.ndarray, span_m: float) -> np.ndarray:
    """The track as drawn: itself up to :data:`MAX_DRAWN_POINTS` points, else decimated to
    stray at most a thousandth of the map's span (under a pixel of a map 700 pixels across)."""
    if len(points) <= MAX_DRAWN_POINTS:
        return points
    return points[decimate(points, span_m / 1000.0)]


def envelope(values: np.ndarray, bins: int = HEADING_BINS) -> np.ndarray:
    """Indices of a long series to draw: each bin's first, last, smallest and largest sample
    (NaN gaps stay gaps), so every excursion still shows; the whole series when it is short."""
    n = len(values)
    if n <= 4 * bins:
        return np.arange(n)
    edges = np.linspace(0, n, bins + 1).astype(np.int64)
    finite = np.isfinite(values)
    low = np.where(finite, values, np.inf)
    high = np.where(finite, values, -np.inf)
    picks = [edges[:-1], edges[1:] - 1]
    starts = edges[:-1]
    picks.append(starts + _reduce_arg(low, edges, np.argmin))
    picks.append(starts + _reduce_arg(high, edges, np.argmax))
    # Where a bin's finiteness changes, keep the samples either side so gaps keep their ends.
    changes = np.flatnonzero(finite[1:] != finite[:-1])
    picks += [changes, changes + 1]
    return np.unique(np.concatenate(picks))


def _reduce_arg(values: np.ndarray, edges: np.ndarray, arg: Any) -> np.ndarray:
    """``arg`` (np.argmin or np.argmax) of each bin [edges[k], edges[k + 1]), from its start."""
    return np.asarray([arg(values[a:b]) for a, b in itertools.pairwise(edges)], dtype=np.int64)


def map_size_in(area: Sequence[tuple[float, float]]) -> tuple[float, float]:
    """Figure size in inches for a map of ``area``: 6.5 in of plot across, the legend beside
    it, and about the height that keeps metres square (3.5 to 10 in)."""
    xs = [p[0] for p in area]
    ys = [p[1] for p in area]
    aspect = (max(ys) - min(ys) + 4.0) / (max(xs) - min(xs) + 4.0)
    # Whole half inches: exact in binary, so the PNG is exactly size x dpi pixels.
    return 9.0, min(10.0, max(3.5, round(2.0 * (6.5 * aspect + 1.0)) / 2.0))


def map_figure(
    scenario: Scenario,
    trajectory: Trajectory,
    mission: dict[str, Any],
    coverage: Coverage | None,
) -> Figure:
    """The area, the obstacles, the planned boustrophedon path (start and waypoints), the real
    path, the swath shaded larboard against starboard, and attempted waypoints as triangles."""
    figure = _figure(*map_size_in(scenario.world.area))
    ax = figure.add_subplot()
    if coverage is not None:
        image, extent = swath_picture(coverage)
        ax.imshow(image, origin="lower", extent=extent, interpolation="nearest", zorder=0)
    draw_world(ax, scenario.world)
    area = np.asarray(scenario.world.area)
    planned = np.asarray([mission["start"], *mission["waypoints"]], dtype=np.float64)
    ax.plot(
        *planned.T,
        "--",
        color="tab:blue",
        lw=1.0,
        marker=".",
        ms=5,
        zorder=3,
        label="initial BM planned path",
    )
    start = np.asarray(mission["start"], dtype=np.float64)
    real = np.vstack([start, trajectory.xy_m])
    span_m = float(np.ptp(area, axis=0).max())
    drawn = track_for_drawing(real, span_m)
    ax.plot(*drawn.T, "-", color="tab:red", lw=1.3, zorder=4, label="real path")
    attempted = np.asarray(mission["attempted_waypoints"], dtype=np.float64).reshape(-1, 2)
    ax.plot(
        *attempted.T,
        linestyle="none",
        marker="^",
        ms=10,
        mfc="none",
        mec="black",
        mew=1.5,
        zorder=5,
        label="attempted waypoint",
    )
    ax.plot(*start, marker="o", color="black", ms=6, linestyle="none", zorder=5, label="start")
    handles, _ = ax.get_legend_handles_labels()
    if coverage is not None and coverage.reach is not None:
        handles += draw_reach(ax, coverage.reach)
    handles += [
        Patch(facecolor=OBSTACLE_COLOUR, edgecolor="black", label="obstacle"),
        Patch(facecolor=LARBOARD_RGB, label="larboard swath"),
        Patch(facecolor=STARBOARD_RGB, label="starboard swath"),
    ]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    xs = np.concatenate([area[:, 0], real[:, 0]])
    ys = np.concatenate([area[:, 1], real[:, 1]])
    margin = 2.0
    ax.set_xlim(xs.min() - margin, xs.max() + margin)
    ax.set_ylim(ys.min() - margin, ys.max() + margin)
    ax.set_aspect("equal")
    ax.set_xlabel("x east [m]")
    ax.set_ylabel("y north [m]")
    title = scenario.name
    if coverage is not None:
        title += f": coverage {coverage.fraction:.1%}"
        if coverage.reach is not None and coverage.reach.regions:
            title += f" ({reachable_fraction(coverage):.1%} of the reachable area)"
    ax.set_title(title)
    figure.subplots_adjust(left=0.08, right=0.75, bottom=0.09, top=0.93)
    return figure


def draw_reach(ax: Axes, found: Any) -> list[Patch]:
    """The fence (dashed) and the unreachable regions, hatched by reason; returns the legend
    handles of what was drawn."""
    handles: list[Patch] = []
    for rings in patches_of(found.fence):
        ax.add_patch(_ring_patch(rings, fill=False, edgecolor="0.4", ls="--", lw=0.8, zorder=1))
    handles.append(Patch(fill=False, edgecolor="0.4", ls="--", label="fence"))
    drawn = set()
    for region in found.regions:
        hatch, colour = UNREACHABLE_STYLE[region.reason]
        for rings in patches_of(region.shape):
            patch = _ring_patch(rings, fill=False, hatch=hatch, edgecolor=colour, lw=0.8, zorder=2)
            ax.add_patch(patch)
        drawn.add(region.reason)
    for reason, (hatch, colour) in UNREACHABLE_STYLE.items():
        if reason in drawn:
            label = "unreachable: " + reason.replace("_", " ")
            handles.append(Patch(fill=False, hatch=hatch, edgecolor=colour, label=label))
    return handles


def reachable_fraction(coverage: Coverage) -> float:
    """|R(d_s) n F n swept| / |R(d_s) n F| on the coverage raster, as the report counts it."""
    cells, covered = counted(coverage.reach, coverage.free, coverage.swept, coverage.raster)
    return covered / cells if cells else 0.0


def _ring_patch(rings: Sequence[Sequence[tuple[float, float]]], **style: Any) -> PathPatch:
    """A polygon with holes as one patch (the holes stay empty)."""
    path = MplPath.make_compound_path(*(MplPath(np.asarray(r, dtype=np.float64)) for r in rings))
    return PathPatch(path, **style)


def break_at_wraps(steps: np.ndarray, heading_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The line through (step, heading) with a gap (NaN) wherever the heading jumps by more than
    180 deg between steps, so crossing -180/180 draws no vertical stroke across the plot."""
    jumps = np.flatnonzero(np.abs(np.diff(heading_deg)) > 180.0) + 1
    return (
        np.insert(steps.astype(np.float64), jumps, np.nan),
        np.insert(heading_deg, jumps, np.nan),
    )


def heading_figure(trajectory: Trajectory, title: str) -> Figure:
    """The desired heading against the control step (Figures 9 and 13), with (180, 360] drawn
    as (-180, 0]; the vehicle's heading in grey behind it. Steps with no desired heading (hold,
    sweep, blocked) leave gaps."""
    figure = _figure(9.0, 4.0)
    ax = figure.add_subplot()
    steps = np.arange(1, len(trajectory) + 1)
    actual = heading_for_plot(trajectory.heading_deg)
    desired = heading_for_plot(trajectory.desired_heading_deg)
    # A long mission has more steps than the plot has pixels: draw each bin's extremes.
    kept = envelope(actual)
    ax.plot(*break_at_wraps(steps[kept], actual[kept]), color="0.7", lw=0.8, label="heading")
    kept = envelope(desired)
    ax.plot(
        *break_at_wraps(steps[kept], desired[kept]),
        color="tab:blue",
        lw=1.3,
        label="desired heading",
    )
    ax.set_xlim(0, max(1, len(trajectory)))
    ax.set_ylim(-185.0, 185.0)  # keeps a southbound lane (180 deg) off the frame
    ax.set_yticks(np.arange(-180.0, 181.0, 45.0))
    ax.grid(True, lw=0.4, alpha=0.6)
    ax.set_xlabel("control step")
    ax.set_ylabel("heading [deg], (180, 360] as (-180, 0]")
    ax.set_title(title)
    ax.legend(loc="lower right", fontsize=8)
    figure.tight_layout()
    return figure


def sector_centres_deg(sectors: int) -> np.ndarray:
    """Bearing of each VFH+ sector as B2 defines them: sector k is the direction k alpha, with
    alpha = 360 / sectors (a bar of width alpha is drawn centred on it)."""
    return np.arange(sectors) * (360.0 / sectors)


def sector_outline(values: np.ndarray) -> np.ndarray:
    """The (theta rad, r) vertices of a polar histogram drawn as one polygon: each sector a flat
    arc at its value across its width alpha, centred on its bearing (as B2 defines sectors),
    joined by radial steps. One patch where a bar per sector made up to 360: the bars took
    half of each figure's drawing time."""
    sectors = values.shape[0]
    width = 2.0 * math.pi / sectors
    centres = np.radians(sector_centres_deg(sectors))
    vertices = np.empty((2 * sectors, 2))
    vertices[0::2, 0] = centres - width / 2.0
    vertices[1::2, 0] = centres + width / 2.0
    vertices[0::2, 1] = values
    vertices[1::2, 1] = values
    return vertices


def _polar_axes(figure: Figure, position: int, title: str) -> Any:
    ax = figure.add_subplot(1, 2, position, projection="polar")
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)
    ax.set_title(title, fontsize=10, pad=14)
    return ax


_BEARINGS = (
    ("target_deg", "tab:green", "target"),
    ("answer_heading_deg", "tab:red", "desired heading"),
)
"""The bearings marked on both polar plots: record key, colour, legend label."""


class PolarFigure:
    """Figure 8 for one run's decisions: the primary polar histogram H_k with the stage-2
    thresholds tau_low and tau_high as circles, and the masked histogram (1 = blocked), both
    with the target bearing and B2's answer.

    Built once and redrawn for each decision with :meth:`show`: a long mission records hundreds
    of decisions, and building the polar axes anew took a third of every picture's time.
    ``params`` (WELCOME's, the same for every decision of a run) give the thresholds."""

    def __init__(self, params: dict[str, Any]) -> None:
        self.params = dict(params)
        self.figure = _figure(10.0, 5.2)
        self.tau_low = self.params.get("tau_low")
        self.primary_ax = _polar_axes(self.figure, 1, "primary polar histogram")
        self.masked_ax = _polar_axes(self.figure, 2, "masked polar histogram (1 = blocked)")
        self.primary = PolygonPatch(
            np.zeros((2, 2)), closed=True, color="tab:blue", alpha=0.8, lw=0
        )
        self.masked = PolygonPatch(
            np.zeros((2, 2)), closed=True, color="tab:orange", alpha=0.85, lw=0
        )
        self.primary_ax.add_patch(self.primary)
        self.masked_ax.add_patch(self.masked)
        ring = np.linspace(0.0, 2.0 * math.pi, 361)
        self.thresholds: list[float] = []
        for key, style in (("tau_low", ":"), ("tau_high", "--")):
            if key in self.params:
                tau = float(self.params[key])
                self.primary_ax.plot(
                    ring,
                    np.full_like(ring, tau),
                    style,
                    color="black",
                    lw=1.0,
                    label=f"{key} = {tau:g}",
                )
                self.thresholds.append(tau)
        self.marks = {
            ax: {
                key: ax.plot([0.0, 0.0], [0.0, 1.0], color=colour, lw=1.6, label=label)[0]
                for key, colour, label in _BEARINGS
            }
            for ax in (self.primary_ax, self.masked_ax)
        }
        self.primary_ax.legend(loc="lower left", bbox_to_anchor=(-0.15, -0.18), fontsize=7)
        self.masked_ax.set_ylim(0.0, 1.2)
        self.masked_ax.set_yticks([1.0])
        self.suptitle = self.figure.suptitle("", fontsize=10)
        self.figure.subplots_adjust(left=0.05, right=0.97, top=0.82, bottom=0.12, wspace=0.35)

    def show(self, record: dict[str, Any]) -> Figure:
        """The figure drawn for ``record`` (a ``histograms.jsonl`` line)."""
        primary = np.asarray(record["primary"], dtype=np.float64)
        masked = np.asarray(record["masked"], dtype=np.float64)
        peak = float(primary.max()) if primary.size else 0.0
        tau_low = self.tau_low
        # A near obstacle gives H a hundred times the thresholds; on a linear radius the
        # threshold circles would shrink to a dot, so the radius turns logarithmic above tau_low.
        log_radius = tau_low is not None and tau_low > 0 and peak > LOG_RADIUS_ABOVE * tau_low
        ax = self.primary_ax
        if log_radius:
            ax.set_rscale("symlog", linthresh=float(tau_low))
        else:
            ax.set_rscale("linear")
        ax.set_title(
            "primary polar histogram" + (" (log radius above tau_low)" if log_radius else ""),
            fontsize=10,
            pad=14,
        )
        self.primary.set_xy(sector_outline(primary))
        self.masked.set_xy(sector_outline(masked))
        top = max([peak, *self.thresholds])
        top = top * 1.1 if top > 0 else 1.0
        ax.set_ylim(0.0, top)
        for axes, radius in ((self.primary_ax, top), (self.masked_ax, 1.2)):
            for key, line in self.marks[axes].items():
                value = record.get(key)
                line.set_visible(value is not None)
                if value is not None:
                    theta = math.radians(float(value))
                    line.set_data([theta, theta], [0.0, radius])
        answer = record.get("answer_heading_deg")
        self.suptitle.set_text(
            f"decision {record.get('decision', '?')} (seq {record.get('seq', '?')}) at "
            f"({float(record['x_m']):.1f}, {float(record['y_m']):.1f}) m, heading "
            f"{float(record['heading_deg']):.1f} deg -> "
            + ("blocked" if answer is None else f"{float(answer):.1f} deg")
        )
        return self.figure


def polar_figure(record: dict[str, Any]) -> Figure:
    """One decision's histograms (Figure 8) on a figure of its own: see :class:`PolarFigure`."""
    return PolarFigure(record.get("params", {})).show(record)


def draw_all(
    out_dir: Path, scenario: Scenario, run: RunRecord, coverage: Coverage | None
) -> list[Path]:
    """Save map.png, heading.png and one polar_<n>.png per recorded decision (n from 1, in the
    order B1 recorded them) into ``out_dir``; stale polar pictures of an earlier run go first.
    Returns the paths written."""
    for old in out_dir.glob("polar_*.png"):
        old.unlink()
    written = []
    figures: Sequence[tuple[str, Figure]] = [
        ("map.png", map_figure(scenario, run.trajectory, run.mission, coverage)),
        ("heading.png", heading_figure(run.trajectory, f"{scenario.name}: desired heading")),
    ]
    for name, figure in figures:
        path = out_dir / name
        figure.savefig(path)
        written.append(path)
    painter: PolarFigure | None = None
    for n, record in enumerate(run.histograms, start=1):
        params = record.get("params", {})
        if painter is None or painter.params != params:
            painter = PolarFigure(params)
        path = out_dir / f"polar_{n}.png"
        painter.show(record).savefig(path)
        written.append(path)
    return written
