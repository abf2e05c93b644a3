"""The mission report: B1's telemetry and the simulator's truth, scored as the README's section
"SIL runs and what they leave" says.

Inputs: a run's telemetry directory, read by :mod:`sim.records` (``trajectory.csv``,
``decisions.csv``, ``histograms.jsonl``, ``mission.json``, ``truth.json``). Output:
``report.json``. The scoring functions are pure (arrays in, numbers out). The readers and their
record types are re-exported here, where the report's users have always found them.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from controller_b1.config import VehicleConfig as B1VehicleConfig
from controller_b1.pilot import Mode
from controller_b1.stats import summary
from protocol.tomlconf import build
from sim import metrics, reach
from sim.metrics import Coverage
from sim.nav import NavConfig
from sim.records import (
    Decisions,
    ReportError,
    RunRecord,
    Trajectory,
    load_run,
    read_decisions,
    read_histograms,
    read_json,
    read_trajectory,
)
from sim.scenario import Scenario
from sim.sonar import SonarConfig
from sim.vehicle import VehicleConfig
from sim.world import CircleObstacle, Obstacle, World

__all__ = [
    "AVOIDING_MODES",
    "BLOCKED_MODE",
    "LEG_STEP_M",
    "Decisions",
    "Pass",
    "ReportError",
    "RunRecord",
    "Trajectory",
    "avoidance_count",
    "effective_scenario",
    "effective_seed",
    "first_passes",
    "heading_for_plot",
    "lane_of_target",
    "leg_clearance_m",
    "load_run",
    "obstacle_disc",
    "read_decisions",
    "read_histograms",
    "read_json",
    "read_trajectory",
    "rtt_summary_us",
    "score",
    "side_of_pass",
    "time_by_mode_s",
    "travelled_path",
    "true_path",
    "write_report",
]

LEG_STEP_M = 0.1
"""Sampling step along a planned leg when measuring its clearance from an obstacle."""
AVOIDING_MODES = ("avoiding", "blocked")
"""HEADING modes that mean B2 is steering round something (``free`` is the target bearing)."""
BLOCKED_MODE = Mode.BLOCKED.value
"""The pilot's mode in ``trajectory.csv`` while B2 finds no free sector and the vehicle hovers."""


def rtt_summary_us(rtt_us: np.ndarray) -> dict[str, float | None]:
    """p50, p99 and max of B2's round-trip times in microseconds, by nearest rank (the same rule
    as B1's mission.json). NaN entries, decisions with no answer, are left out."""
    return summary(float(v) for v in rtt_us[np.isfinite(rtt_us)])


def heading_for_plot(heading_deg: np.ndarray) -> np.ndarray:
    """Headings in [0, 360] with (180, 360] drawn as (-180, 0], as the paper's Figure 13 does.
    NaN (no heading) stays NaN."""
    values = np.asarray(heading_deg, dtype=np.float64)
    return np.where(values > 180.0, values - 360.0, values)


@dataclass(frozen=True)
class Pass:
    """How the vehicle first went past one obstacle.

    ``side`` is ``"left"`` or ``"right"`` of the obstacle's centre, seen along the lane in the
    direction of travel; ``offset_m`` is the signed cross-lane distance from the centre at that
    moment (positive = left); ``t_s`` is when the path crossed the centre's line across the lane.
    """

    obstacle: int
    side: str
    offset_m: float
    t_s: float

    def as_dict(self) -> dict[str, Any]:
        return {
            "obstacle": self.obstacle,
            "side": self.side,
            "offset_m": round(self.offset_m, 3),
            "t_s": round(self.t_s, 2),
        }


def lane_of_target(
    target: tuple[float, float],
    start: tuple[float, float],
    waypoints: Sequence[Sequence[float]],
) -> tuple[tuple[float, float], tuple[float, float]]:
    """The planned leg (from, to) that a DECIDE's target lies on: B1 steers at a point on the
    current leg (its look-ahead, or the waypoint itself), so this is the leg nearest the target,
    the earliest one on a tie (a target at a waypoint belongs to the leg that ends there). The
    first leg runs from the start to the first waypoint."""
    if not waypoints:
        raise ValueError("no waypoints")
    points = [start, *((float(w[0]), float(w[1])) for w in waypoints)]
    best, best_gap = 0, math.inf
    for i in range(len(points) - 1):
        (ax, ay), (bx, by) = points[i], points[i + 1]
        ex, ey = bx - ax, by - ay
        length2 = ex * ex + ey * ey
        s = 0.0 if length2 == 0.0 else ((target[0] - ax) * ex + (target[1] - ay) * ey) / length2
        s = min(1.0, max(0.0, s))
        gap = math.hypot(target[0] - ax - s * ex, target[1] - ay - s * ey)
        if gap < best_gap - 1e-9:
            best, best_gap = i, gap
    return points[best], points[best + 1]


def side_of_pass(
    trajectory: Trajectory,
    centre: tuple[float, float],
    lane: tuple[tuple[float, float], tuple[float, float]],
    after_t_s: float,
    max_offset_m: float,
) -> tuple[str, float, float] | None:
    """Which side of ``centre`` the path passes, along ``lane`` = (from, to) in its direction.

    Stage: from ``after_t_s`` on, find the first step where the path's along-lane coordinate
    (relative to the centre) goes from behind (< 0) to level or beyond (>= 0) while the path is
    within ``max_offset_m`` of the centre across the lane. The sign of the cross-lane coordinate
    there says the side: positive is left of the direction of travel. Returns (side, offset_m,
    t_s), or None if the path never passes the centre.
    """
    (x0, y0), (x1, y1) = lane
    length = math.hypot(x1 - x0, y1 - y0)
    if length == 0.0:
        return None
    ux, uy = (x1 - x0) / length, (y1 - y0) / length
    dx = trajectory.x_m - centre[0]
    dy = trajectory.y_m - centre[1]
    along = dx * ux + dy * uy
    cross = -dx * uy + dy * ux  # left normal of (ux, uy) in an x-east, y-north frame
    later = trajectory.t_s >= after_t_s
    for i in range(1, len(trajectory)):
        if not later[i - 1] or not (along[i - 1] < 0.0 <= along[i]):
            continue
        # Interpolate to the crossing itself, so a long step does not bias the offset.
        s = -along[i - 1] / (along[i] - along[i - 1])
        offset = float(cross[i - 1] + s * (cross[i] - cross[i - 1]))
        if abs(offset) > max_offset_m:
            continue
        t_s = float(trajectory.t_s[i - 1] + s * (trajectory.t_s[i] - trajectory.t_s[i - 1]))
        return ("left" if offset > 0.0 else "right"), offset, t_s
    return None


def leg_clearance_m(
    world: World, index: int, leg: tuple[tuple[float, float], tuple[float, float]], step_m: float
) -> float:
    """Distance in metres from the planned leg (from, to) to obstacle ``index`` (negative: the
    leg runs through it), sampled every ``step_m`` along the leg (all samples at once)."""
    (x0, y0), (x1, y1) = leg
    samples = max(1, math.ceil(math.hypot(x1 - x0, y1 - y0) / step_m))
    s = np.arange(samples + 1) / samples
    xs, ys = x0 + s * (x1 - x0), y0 + s * (y1 - y0)
    return float(metrics.signed_distance(world.obstacles[index], xs, ys).min())


def first_passes(
    trajectory: Trajectory,
    decisions: Decisions,
    world: World,
    start: tuple[float, float],
    waypoints: Sequence[Sequence[float]],
    near_m: float,
    vehicle_radius_m: float,
) -> list[Pass | None]:
    """The first pass of each of the world's obstacles round it, or None if it never blocked
    the way.

    The first avoidance of an obstacle is the first DECIDE answered ``avoiding`` or ``blocked``
    from within ``near_m`` (the detection range) of it, on a planned leg (the one its target
    lies on) that the obstacle blocks: the vehicle's disk following the leg would touch it. An
    avoidance on a leg that passes clear of the obstacle is of something else. Then
    :func:`side_of_pass` from that DECIDE on, about the obstacle's centre along that leg, within
    its radius plus ``near_m`` across the leg.
    """
    passes: list[Pass | None] = []
    for index, obstacle in enumerate(world.obstacles):
        centre, radius_m = obstacle_disc(obstacle)
        found: Pass | None = None
        for k in range(len(decisions)):
            if decisions.mode[k] not in AVOIDING_MODES:
                continue
            gap = math.hypot(decisions.x_m[k] - centre[0], decisions.y_m[k] - centre[1])
            if gap - radius_m > near_m:
                continue
            target = (float(decisions.target_x_m[k]), float(decisions.target_y_m[k]))
            lane = lane_of_target(target, start, waypoints)
            if leg_clearance_m(world, index, lane, LEG_STEP_M) >= vehicle_radius_m:
                continue
            side = side_of_pass(
                trajectory, centre, lane, float(decisions.t_s[k]), radius_m + near_m
            )
            if side is not None:
                found = Pass(index, side[0], side[1], side[2])
            break
        passes.append(found)
    return passes


def avoidance_count(decisions: Decisions) -> int:
    """Avoidances: runs of consecutive DECIDEs answered ``avoiding`` or ``blocked`` (a timeout
    in the middle of one does not split it)."""
    count = 0
    inside = False
    for mode in decisions.mode:
        if mode == "timeout":
            continue
        steering = mode in AVOIDING_MODES
        if steering and not inside:
            count += 1
        inside = steering
    return count


def time_by_mode_s(trajectory: Trajectory) -> tuple[dict[str, float], float]:
    """Where a mission's time went: the seconds spent in each pilot mode (a row's mode is the
    mode of the control steps since the row before, the first row's since the mission's start
    at 0), and the longest unbroken spell of ``blocked`` (B2 found no free sector, and the
    vehicle hovered). A long spell is a vehicle held where VFH+ sees no way out, which shows
    in coverage only as area never reached."""
    spent: dict[str, float] = {}
    longest = spell = before = 0.0
    for t, mode in zip(trajectory.t_s.tolist(), trajectory.mode, strict=True):
        dt = t - before
        before = t
        spent[mode] = spent.get(mode, 0.0) + dt
        spell = spell + dt if mode == BLOCKED_MODE else 0.0
        longest = max(longest, spell)
    return dict(sorted(spent.items())), longest


def obstacle_disc(obstacle: Obstacle) -> tuple[tuple[float, float], float]:
    """An obstacle's centre and the radius of the disc about it that holds it, metres: a
    circle's own; a polygon's area centroid and its farthest vertex from that."""
    if isinstance(obstacle, CircleObstacle):
        return obstacle.center, obstacle.radius_m
    points = obstacle.points
    area2 = 0.0
    cx = cy = 0.0
    for (x0, y0), (x1, y1) in zip(points, points[1:] + points[:1], strict=True):
        cross = x0 * y1 - x1 * y0
        area2 += cross
        cx += (x0 + x1) * cross
        cy += (y0 + y1) * cross
    cx, cy = cx / (3.0 * area2), cy / (3.0 * area2)
    radius = max(math.hypot(x - cx, y - cy) for x, y in points)
    return (cx, cy), radius


def travelled_path(run: RunRecord) -> np.ndarray:
    """The travelled polyline as B1 logged it, (n, 2) metres: the start (where the vehicle was at
    t = 0, before the first recorded step) and then every control step. The truth itself unless
    B1 flew on a navigation estimate (see :func:`true_path`)."""
    start = np.asarray(run.mission["start"], dtype=np.float64).reshape(1, 2)
    return np.vstack([start, run.trajectory.xy_m])


def true_path(run: RunRecord) -> np.ndarray:
    """The path the vehicle really travelled: :func:`travelled_path` when B1 saw the truth (its
    trajectory is the true pose at every control step, so an ideal run scores as it always did,
    to the byte), else the simulator's truth track."""
    return travelled_path(run) if run.truth_xy_m is None else run.truth_xy_m


def true_path_times_s(run: RunRecord) -> np.ndarray:
    """The sim seconds of :func:`true_path`'s rows (the start's row at t = 0)."""
    if run.truth_t_s is not None:
        return run.truth_t_s
    return np.concatenate([np.zeros(1), run.trajectory.t_s])


def revisit_path_length_m(path: np.ndarray, times_s: np.ndarray, mission: dict[str, Any]) -> float:
    """The length of ``path`` from when B1's first revisit round set off (``mission.json``'s
    ``revisits.started_s``) to the end: what the revisits, their transits and their escapes
    flew. 0 for a mission whose lanes left nothing to revisit, or that has no revisits."""
    started = (mission.get("revisits") or {}).get("started_s") or []
    if not started:
        return 0.0
    first = int(np.searchsorted(times_s, float(started[0]), side="left"))
    return metrics.path_length_m(path[first:])


def effective_scenario(run: RunRecord, scenario: Scenario) -> Scenario:
    """The scenario with the ``[vehicle]``, ``[sonar]`` and ``[nav]`` the simulator really flew
    (``sim.json``: its profile and overrides), or as given for a run without ``sim.json``."""
    if run.sim is None:
        return scenario
    return dataclasses.replace(
        scenario,
        vehicle=build(VehicleConfig, dict(run.sim["vehicle"]), "sim.json", "vehicle"),
        sonar=build(SonarConfig, dict(run.sim["sonar"]), "sim.json", "sonar"),
        nav=build(NavConfig, dict(run.sim["nav"]), "sim.json", "nav"),
        profile=str(run.sim.get("profile", scenario.profile)),
    )


def effective_seed(mission: dict[str, Any], scenario: Scenario) -> int:
    """The simulator's seed as ``sim.backend.make_backend`` chose it: the one B1 was given, else
    the scenario's, else 0."""
    if mission.get("seed") is not None:
        return int(mission["seed"])
    return scenario.seed if scenario.seed is not None else 0


def _finite_or_none(value: Any) -> float | None:
    """JSON has no infinity: a clearance in a world without obstacles is written as null."""
    number = float(value)
    return number if math.isfinite(number) else None


def score(
    run: RunRecord, scenario: Scenario, *, wall_s: float, b2_restarts: int
) -> tuple[dict[str, Any], Coverage]:
    """The report of one run (the keys of report.json) and its coverage masks.

    Coverage is |F n swept| / |F| (README, "SIL runs and what they leave") from
    :func:`sim.metrics.coverage` with the scenario's world, swath w and vehicle radius, over
    :func:`travelled_path`. The path length is that polyline's; the planned length, the mission
    time (sim seconds), the decisions and the attempted waypoints are B1's; collisions and
    clearance are the simulator's truth; ``revisit_path_length_m`` is the part of the path flown
    from the first revisit round on (:func:`revisit_path_length_m`); ``wall_s`` (B1's wall
    seconds from its start to its
    exit) and ``b2_restarts`` are the orchestrator's.
    ``obstacle_passes`` gives, per obstacle, the side of its first pass (:func:`first_passes`).

    Coverage and path length are the truth's (:func:`true_path`). When B1 flew on a navigation
    estimate, ``coverage_fraction_nav`` and ``path_length_m_nav`` give the same on the path B1
    believed it flew; a run on the truth has neither key. ``profile`` names a profile other than
    ``ideal`` (an ideal run's report is what it always was, to the byte). The vehicle and sonar
    settings are the ones the simulator flew (:func:`effective_scenario`).

    Beside coverage, the figures fair to the margin (:func:`reach_figures`):
    ``coverage_fraction_reachable`` over ``reachable_m2``, ``margin_unreachable_m2`` and the
    ``unreachable_regions`` with their reasons, with the ``safety_distance_m`` and
    ``fence_margin_m`` they were computed for.
    """
    scenario = effective_scenario(run, scenario)
    mission, truth = run.mission, run.truth
    path = true_path(run)
    start = (float(mission["start"][0]), float(mission["start"][1]))
    covered = metrics.coverage(
        scenario.world, path, start, scenario.coverage.swath_m, scenario.vehicle.radius_m
    )
    covered, fair = reach_figures(covered, scenario, mission, start)
    passes = first_passes(
        run.trajectory,
        run.decisions,
        scenario.world,
        start,
        mission["waypoints"],
        scenario.sonar.max_range_m,
        scenario.vehicle.radius_m,
    )
    modes, longest_blocked = time_by_mode_s(run.trajectory)
    report = {
        "scenario": scenario.name,
        "seed": effective_seed(mission, scenario),
        "completed": bool(mission["completed"]),
        "collisions": int(truth["collisions"]),
        "min_clearance_m": _finite_or_none(truth["min_clearance_m"]),
        "coverage_fraction": covered.fraction,
        "covered_m2": covered.covered_m2,
        "free_m2": covered.free_m2,
        "path_length_m": metrics.path_length_m(path),
        "revisit_path_length_m": revisit_path_length_m(path, true_path_times_s(run), mission),
        "planned_length_m": float(mission["planned_length_m"]),
        "mission_time_s": float(mission["mission_time_s"]),
        "wall_s": float(wall_s),
        "decisions": int(mission["decisions"]),
        "timeouts": run.decisions.mode.count("timeout"),
        "holds": int(mission.get("holds", 0)),
        "avoidances": avoidance_count(run.decisions),
        "time_by_mode_s": modes,
        "longest_blocked_s": longest_blocked,
        "waypoints": len(mission["waypoints"]),
        "attempted_waypoints": [list(map(float, w)) for w in mission["attempted_waypoints"]],
        "b2_rtt_us": rtt_summary_us(run.decisions.rtt_us),
        "b2_restarts": int(b2_restarts),
        "steps": len(run.trajectory),
        "pings": int(truth["pings"]),
        "dropouts": int(truth["dropouts"]),
        "obstacle_passes": [None if p is None else p.as_dict() for p in passes],
    }
    report.update(fair)
    if run.truth_xy_m is not None:
        believed = travelled_path(run)
        report["coverage_fraction_nav"] = metrics.coverage(
            scenario.world, believed, start, scenario.coverage.swath_m, scenario.vehicle.radius_m
        ).fraction
        report["path_length_m_nav"] = metrics.path_length_m(believed)
    if scenario.profile != "ideal":
        report["profile"] = scenario.profile
    return report, covered


def reach_figures(
    covered: Coverage, scenario: Scenario, mission: dict[str, Any], start: tuple[float, float]
) -> tuple[Coverage, dict[str, Any]]:
    """Coverage fair to the margin (:mod:`sim.reach`): the reachable free area R(d_s) with the
    safety distance and fence the run flew (:func:`sim.reach.safety_distance_of`,
    :func:`sim.reach.fence_margin_of`), the coverage of it on the same raster as F, what the
    margin makes unreachable, and the unreachable regions with their reasons. Returns the
    coverage carrying the analysis (for the map) and the report's keys."""
    radius_m = scenario.vehicle.radius_m
    d_s = reach.safety_distance_of(mission, B1VehicleConfig().safety_distance_m)
    analysis = reach.analyse(scenario.world, start, radius_m, d_s, reach.fence_margin_of(mission))
    cells, covered_cells = reach.counted(analysis, covered.free, covered.swept, covered.raster)
    cell_m2 = covered.raster.resolution_m**2
    figures = {
        "safety_distance_m": d_s,
        "fence_margin_m": analysis.fence_margin_m,
        "safe_passing_width_m": analysis.safe_passing_width_m,
        "reachable_m2": cells * cell_m2,
        "covered_reachable_m2": covered_cells * cell_m2,
        "coverage_fraction_reachable": covered_cells / cells if cells else None,
        "margin_unreachable_m2": analysis.margin_unreachable_m2,
        "unreachable_m2": analysis.unreachable_m2,
        "unreachable_by_reason_m2": dict(analysis.by_reason_m2),
        "unreachable_regions": [r.as_dict() for r in analysis.regions],
    }
    return dataclasses.replace(covered, reach=analysis), figures


def write_report(out_dir: Path, report: dict[str, Any]) -> Path:
    """Write ``report.json`` (sorted keys, strict JSON: no NaN or infinity)."""
    path = out_dir / "report.json"
    text = json.dumps(report, indent=2, sort_keys=True, allow_nan=False)
    path.write_text(text + "\n", encoding="utf-8")
    return path
