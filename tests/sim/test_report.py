"""sim.report and sim.plots: scoring a run read back from B1's telemetry, and its pictures.

Every run here is written by hand in B1's exact file formats (the headers are the contract), so
each number the report gives can be worked out on paper.
"""

from __future__ import annotations

import json
import math
import struct
from pathlib import Path

import numpy as np
import pytest
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Polygon

from sim import plots, report
from sim.scenario import Scenario, loads_scenario

SMALL = """
name = "small"
seed = 4

[area]
width_m = 20.0
height_m = 12.0

[start]
x_m = 2.0
y_m = 1.0
heading_deg = 0.0

[coverage]
swath_m = 2.5
"""
ROCK = """
[[obstacles]]
type = "circle"
center = [10.0, 6.0]
radius_m = 1.0

[[obstacles]]
type = "polygon"
points = [[15.0, 2.0], [17.0, 2.0], [17.0, 4.0], [15.0, 4.0]]
"""
LANES_X = (2.0, 6.0, 10.0, 14.0, 18.0)
"""Lanes 2 (1 - 0.2) 2.5 = 4 m apart: their 2.5 m swaths cover x in [-0.5, 20.5]."""


def small(obstacles: bool = False) -> Scenario:
    return loads_scenario(SMALL + (ROCK if obstacles else ""), "small.toml")


def lawnmower() -> tuple[list[list[float]], np.ndarray]:
    """The waypoints of north-south lanes over the small area, and a path along them sampled
    every 0.5 m (the start (2, 1) is the first lane's south end)."""
    waypoints: list[list[float]] = []
    for k, x in enumerate(LANES_X):
        ends = [[x, 1.0], [x, 11.0]]
        waypoints += ends if k % 2 == 0 else ends[::-1]
    points = [np.array([2.0, 1.0])]
    for w in waypoints[1:]:
        a, b = points[-1], np.asarray(w)
        n = max(1, round(float(np.hypot(*(b - a))) / 0.5))
        points += [a + (b - a) * (i / n) for i in range(1, n + 1)]
    return waypoints, np.asarray(points)


def write_run(
    out_dir: Path,
    path: np.ndarray,
    waypoints: list[list[float]],
    *,
    modes: list[str] | None = None,
    decisions: list[str] | None = None,
    attempted: list[list[float]] | None = None,
    histograms: list[dict] | None = None,
    truth: dict | None = None,
) -> None:
    """Telemetry as B1 and the simulator write it: the path's first point is the start, the
    trajectory has one row per later point, 0.5 s apart, heading along the path."""
    modes = modes or ["cruise"] * (len(path) - 1)
    rows = ["t_s,x_m,y_m,heading_deg,mode,desired_heading_deg"]
    for i in range(1, len(path)):
        dx, dy = path[i] - path[i - 1]
        heading = math.degrees(math.atan2(dx, dy)) % 360.0
        desired = f"{heading:.2f}" if modes[i - 1] in ("cruise", "survey", "avoid") else ""
        rows.append(
            f"{0.5 * i:.2f},{path[i][0]:.3f},{path[i][1]:.3f},{heading:.2f},{modes[i - 1]},"
            f"{desired}"
        )
    (out_dir / "trajectory.csv").write_text("\n".join(rows) + "\n")
    header = "seq,t_s,x_m,y_m,heading_deg,target_x_m,target_y_m,answer_heading_deg,mode,rtt_us"
    (out_dir / "decisions.csv").write_text("\n".join([header, *(decisions or [])]) + "\n")
    if histograms is not None:
        lines = [json.dumps(h) for h in histograms]
        (out_dir / "histograms.jsonl").write_text("\n".join(lines) + "\n")
    planned = float(np.hypot(*np.diff(np.asarray([[2.0, 1.0], *waypoints]), axis=0).T).sum())
    mission = {
        "scenario": "small",
        "seed": None,
        "completed": True,
        "start": [2.0, 1.0],
        "waypoints": waypoints,
        "planned_length_m": planned,
        "attempted_waypoints": attempted or [],
        "decisions": sum(1 for d in decisions or [] if ",timeout," not in d),
        "mission_time_s": 0.5 * (len(path) - 1),
        "b2_rtt_us": {"p50": None, "p99": None, "max": None},
        "holds": 0,
        "welcome": {},
    }
    (out_dir / "mission.json").write_text(json.dumps(mission))
    truth = truth or {
        "collisions": 0,
        "min_clearance_m": math.inf,
        "sim_time_s": mission["mission_time_s"],
        "pings": 10,
        "dropouts": 1,
    }
    (out_dir / "truth.json").write_text(json.dumps(truth))


def trajectory_of(points: list[tuple[float, float]]) -> report.Trajectory:
    xy = np.asarray(points, dtype=np.float64)
    n = len(xy)
    return report.Trajectory(
        t_s=np.arange(n, dtype=np.float64),
        x_m=xy[:, 0],
        y_m=xy[:, 1],
        heading_deg=np.zeros(n),
        mode=("cruise",) * n,
        desired_heading_deg=np.zeros(n),
    )


def png_size(path: Path) -> tuple[int, int]:
    """(width, height) in pixels from a PNG's IHDR chunk."""
    data = path.read_bytes()[:24]
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    return struct.unpack(">II", data[16:24])


# --- pure scoring -------------------------------------------------------------------------------


def test_headings_above_180_are_drawn_below_zero() -> None:
    """GIVEN headings across the (180, 360] boundary WHEN mapped for plotting THEN 180 stays,
    anything above it goes to (-180, 0], 360 goes to 0 and NaN stays NaN (Figure 13)."""
    mapped = report.heading_for_plot(np.array([0.0, 90.0, 180.0, 180.5, 267.5, 359.9, 360.0]))
    assert mapped == pytest.approx([0.0, 90.0, 180.0, -179.5, -92.5, -0.1, 0.0])
    assert math.isnan(report.heading_for_plot(np.array([math.nan]))[0])


def test_rtt_percentiles_are_nearest_rank_over_answered_decisions() -> None:
    """GIVEN RTTs 1..100 us and a timeout (NaN) WHEN summarised THEN p50 = 50, p99 = 99,
    max = 100 (nearest rank); no answers at all gives None."""
    rtt = np.append(np.arange(1.0, 101.0), math.nan)
    assert report.rtt_summary_us(rtt) == {"p50": 50.0, "p99": 99.0, "max": 100.0}
    assert report.rtt_summary_us(np.array([math.nan])) == {"p50": None, "p99": None, "max": None}


def test_the_side_of_a_pass_is_seen_along_the_lane() -> None:
    """GIVEN a lane north along x = 10 past a rock at (10, 20), and detours 4 m west or east
    WHEN the side is measured THEN west is left and east is right going north, and the west
    detour is right for a vehicle going south; the offset is the interpolated cross distance."""
    lane_north = ((10.0, 0.0), (10.0, 40.0))
    west = trajectory_of([(10.0, 10.0), (8.0, 15.0), (6.0, 19.0), (6.0, 21.0), (10.0, 30.0)])
    east = trajectory_of([(10.0, 10.0), (12.0, 15.0), (14.0, 19.0), (14.0, 21.0), (10.0, 30.0)])
    assert report.side_of_pass(west, (10.0, 20.0), lane_north, 0.0, 20.0) == ("left", 4.0, 2.5)
    assert report.side_of_pass(east, (10.0, 20.0), lane_north, 0.0, 20.0) == ("right", -4.0, 2.5)
    west_going_south = trajectory_of([(10.0, 30.0), (6.0, 21.0), (6.0, 19.0), (10.0, 10.0)])
    lane_south = ((10.0, 40.0), (10.0, 0.0))
    side = report.side_of_pass(west_going_south, (10.0, 20.0), lane_south, 0.0, 20.0)
    assert side == ("right", -4.0, 1.5)


def test_a_pass_far_across_the_lane_or_before_the_avoidance_does_not_count() -> None:
    """GIVEN a path that first passes the rock's line 30 m away (another lane), then 3 m west
    WHEN measured with a 20 m bound THEN the near pass counts; before after_t_s nothing does."""
    path = trajectory_of([(40.0, 10.0), (40.0, 30.0), (13.0, 30.0), (7.0, 10.0), (7.0, 30.0)])
    lane = ((10.0, 0.0), (10.0, 40.0))
    assert report.side_of_pass(path, (10.0, 20.0), lane, 0.0, 20.0) == ("left", 3.0, 3.5)
    assert report.side_of_pass(path, (10.0, 20.0), lane, 3.9, 20.0) is None


def test_the_lane_of_a_decision_is_the_planned_leg_its_target_lies_on() -> None:
    """GIVEN a start and three waypoints WHEN a target is a look-ahead point inside the second
    leg, the first waypoint, or the third waypoint THEN the leg is the second one, the leg from
    the start, or the leg ending at the third."""
    waypoints = [[2.0, 1.0], [2.0, 11.0], [6.0, 11.0]]
    start = (0.0, 0.0)
    assert report.lane_of_target((2.0, 5.0), start, waypoints) == ((2.0, 1.0), (2.0, 11.0))
    assert report.lane_of_target((2.0, 1.0), start, waypoints) == ((0.0, 0.0), (2.0, 1.0))
    assert report.lane_of_target((6.0, 11.0), start, waypoints) == ((2.0, 11.0), (6.0, 11.0))


def test_avoidances_are_runs_of_steering_answers() -> None:
    """GIVEN answers free, avoiding x2, a timeout, avoiding, free, blocked, free WHEN counted
    THEN 2 avoidances (the timeout does not split the first)."""
    modes = ("free", "avoiding", "avoiding", "timeout", "avoiding", "free", "blocked", "free")
    n = len(modes)
    zeros = np.zeros(n)
    decisions = report.Decisions(
        np.arange(n), zeros, zeros, zeros, zeros, zeros, zeros, zeros, modes, zeros
    )
    assert report.avoidance_count(decisions) == 2


def test_time_by_mode_adds_up_and_the_longest_blocked_spell_is_unbroken() -> None:
    """GIVEN rows 0.5 s apart from t = 0: cruise 2 rows, blocked 3, sweep 1, blocked 2, cruise 1
    (a row holds the time since the row before, the first none) WHEN the time is split by mode
    THEN cruise 1.0 s, blocked 2.5 s, sweep 0.5 s, summing to the mission's 4 s, and the
    longest blocked spell is the first one's 1.5 s, not the 2.5 s of both."""
    modes = ("cruise",) * 2 + ("blocked",) * 3 + ("sweep",) + ("blocked",) * 2 + ("cruise",)
    t_s = 0.5 * np.arange(len(modes))
    zeros = np.zeros(len(modes))
    trajectory = report.Trajectory(t_s, zeros, zeros, zeros, modes, zeros)
    spent, longest = report.time_by_mode_s(trajectory)
    assert spent == {"blocked": 2.5, "cruise": 1.0, "sweep": 0.5}
    assert sum(spent.values()) == t_s[-1] - t_s[0]
    assert longest == 1.5


def test_obstacle_discs_are_centroid_and_farthest_vertex() -> None:
    """GIVEN the small scenario's circle and 2 m square WHEN their discs are taken THEN the
    circle keeps its own, the square gets its centre and half its diagonal."""
    circle, square = small(obstacles=True).world.obstacles
    assert report.obstacle_disc(circle) == ((10.0, 6.0), 1.0)
    (cx, cy), radius = report.obstacle_disc(square)
    assert (cx, cy) == pytest.approx((16.0, 3.0))
    assert radius == pytest.approx(math.sqrt(2.0))


# --- a whole run --------------------------------------------------------------------------------


def test_a_complete_lawnmower_run_scores_full_coverage_and_its_length(tmp_path: Path) -> None:
    """GIVEN an open 20 m x 12 m area and a path along all five planned lanes
    WHEN scored
    THEN coverage is 1 (every free cell lies within w of a lane), the path length equals the
    planned length (both 5 x 10 m lanes + 4 x 4 m turns = 66 m), and the numbers of the report
    are B1's and the simulator's, in strict JSON (no clearance in a world without obstacles)."""
    waypoints, path = lawnmower()
    decisions = [
        "1,3.00,2.000,2.500,0.00,2.000,11.000,0.00,free,500.0",
        "2,3.50,2.000,3.000,0.00,2.000,11.000,0.00,free,700.0",
        "3,4.00,2.000,3.500,0.00,2.000,11.000,,timeout,",
    ]
    write_run(tmp_path, path, waypoints, decisions=decisions, attempted=[[18.0, 11.0]])
    run = report.load_run(tmp_path)
    built, covered = report.score(run, small(), wall_s=1.5, b2_restarts=1)
    assert built["coverage_fraction"] == 1.0
    assert built["path_length_m"] == pytest.approx(66.0)
    assert built["planned_length_m"] == pytest.approx(66.0)
    assert covered.larboard.any() and covered.starboard.any()
    assert built["seed"] == 4  # B1 was given none: the scenario's
    assert built["decisions"] == 2 and built["timeouts"] == 1
    assert built["b2_rtt_us"] == {"p50": 500.0, "p99": 700.0, "max": 700.0}
    assert built["attempted_waypoints"] == [[18.0, 11.0]]
    assert built["mission_time_s"] == 0.5 * (len(path) - 1)
    assert (built["collisions"], built["min_clearance_m"], built["b2_restarts"]) == (0, None, 1)
    assert (built["pings"], built["dropouts"], built["wall_s"]) == (10, 1, 1.5)
    assert built["time_by_mode_s"] == {"cruise": built["mission_time_s"]}
    assert built["longest_blocked_s"] == 0.0
    report.write_report(tmp_path, built)
    text = (tmp_path / "report.json").read_text()
    assert json.loads(text) == built
    required = {
        "scenario",
        "seed",
        "completed",
        "collisions",
        "min_clearance_m",
        "coverage_fraction",
        "path_length_m",
        "planned_length_m",
        "mission_time_s",
        "wall_s",
        "decisions",
        "attempted_waypoints",
        "b2_rtt_us",
        "b2_restarts",
    }
    assert required <= set(built)


def test_stopping_half_way_covers_about_half(tmp_path: Path) -> None:
    """GIVEN the same area and a path along the first two lanes only
    WHEN scored
    THEN coverage is the share of F within 2.5 m of x in [2, 6], measured: F is x in [1, 19]
    (eroded by the 1 m radius), swept x < 8.5, so (8.5 - 1) / 18 of it."""
    waypoints, path = lawnmower()
    half = path[path[:, 0] <= 6.0]
    write_run(tmp_path, half, waypoints)
    built, _ = report.score(report.load_run(tmp_path), small(), wall_s=0.0, b2_restarts=0)
    assert built["coverage_fraction"] == pytest.approx(7.5 / 18.0, abs=0.01)


def write_sim(out_dir: Path, true_path: np.ndarray | None, **nav: float) -> None:
    """sim.json as the backend writes it (the small scenario's tables, ``nav`` set), and, given a
    true path, truth_track.csv along it."""
    import dataclasses

    scenario = small()
    settings = {
        "profile": "realistic" if nav else "ideal",
        "seed": 4,
        "step_s": 0.02,
        "sonar": dataclasses.asdict(scenario.sonar),
        "vehicle": dataclasses.asdict(scenario.vehicle),
        "nav": {**dataclasses.asdict(scenario.nav), **nav},
        "drawn": {"current_east_mps": 0.0, "current_north_mps": 0.0, "heading_bias_deg": 0.0},
    }
    (out_dir / "sim.json").write_text(json.dumps(settings))
    if true_path is not None:
        rows = ["t_s,x_m,y_m,heading_deg,speed_mps,clearance_m"]
        rows += [
            f"{0.1 * i},{float(x)!r},{float(y)!r},0.0,0.8,5.0" for i, (x, y) in enumerate(true_path)
        ]
        (out_dir / "truth_track.csv").write_text("\n".join(rows) + "\n")


def test_with_navigation_error_coverage_is_scored_on_the_truth(tmp_path: Path) -> None:
    """GIVEN B1's log of the full lawnmower while the truth flew only its first two lanes (its
    navigation drifted), and sim.json saying navigation error was on
    WHEN scored
    THEN coverage and path length are the truth's (the half run's, 7.5 / 18), the estimate's
    full coverage and length stand beside them, and the profile is named; the same files with
    navigation error off score B1's log as before, with no extra keys."""
    waypoints, path = lawnmower()
    half = path[path[:, 0] <= 6.0]
    write_run(tmp_path, path, waypoints)
    write_sim(tmp_path, half, drift_fraction=0.003)
    built, covered = report.score(report.load_run(tmp_path), small(), wall_s=0.0, b2_restarts=0)
    assert built["coverage_fraction"] == pytest.approx(7.5 / 18.0, abs=0.01)
    assert covered.fraction == built["coverage_fraction"]
    assert built["coverage_fraction_nav"] == 1.0
    assert built["path_length_m"] == pytest.approx(float(np.hypot(*np.diff(half, axis=0).T).sum()))
    assert built["path_length_m_nav"] == pytest.approx(66.0)
    assert built["profile"] == "realistic"
    write_sim(tmp_path, None)
    plain, _ = report.score(report.load_run(tmp_path), small(), wall_s=0.0, b2_restarts=0)
    (tmp_path / "sim.json").unlink()
    old, _ = report.score(report.load_run(tmp_path), small(), wall_s=0.0, b2_restarts=0)
    assert plain == old and plain["coverage_fraction"] == 1.0
    assert not {"coverage_fraction_nav", "path_length_m_nav", "profile"} & set(plain)


def _revisits_from(out_dir: Path, started_s: list[float] | None) -> None:
    """mission.json as B1 writes it when its revisit rounds set off at ``started_s`` (None: an
    older B1, with no ``revisits``)."""
    mission = json.loads((out_dir / "mission.json").read_text())
    mission.pop("revisits", None)
    if started_s is not None:
        mission["revisits"] = {"rounds": len(started_s), "started_s": started_s}
    (out_dir / "mission.json").write_text(json.dumps(mission))


def test_the_revisit_path_is_what_was_flown_from_the_first_round_on(tmp_path: Path) -> None:
    """GIVEN the 66 m lawnmower, logged 0.5 m every 0.5 s, WHEN B1's first revisit round set
    off at 33 s (its second at 40 s) THEN the revisit path is the 33 m flown from then on; with
    no round, or from a B1 that did not say, it is 0; and with navigation error on, it is the
    truth's own from 2 s on (its track's row 20 of a row every 0.1 s, 0.5 m apart)."""
    waypoints, path = lawnmower()
    write_run(tmp_path, path, waypoints)
    for started, expected in (([33.0, 40.0], 33.0), ([], 0.0), (None, 0.0)):
        _revisits_from(tmp_path, started)
        built, _ = report.score(report.load_run(tmp_path), small(), wall_s=0.0, b2_restarts=0)
        assert built["revisit_path_length_m"] == pytest.approx(expected)
    half = path[path[:, 0] <= 6.0]  # the truth: the first two lanes, a row every 0.1 s
    write_sim(tmp_path, half, drift_fraction=0.003)
    _revisits_from(tmp_path, [2.0])
    built, _ = report.score(report.load_run(tmp_path), small(), wall_s=0.0, b2_restarts=0)
    assert built["revisit_path_length_m"] == pytest.approx(0.5 * (len(half) - 21))
    assert 0.0 < built["revisit_path_length_m"] < built["path_length_m"]


def test_the_report_uses_the_settings_the_simulator_flew(tmp_path: Path) -> None:
    """GIVEN a run whose sim.json says the vehicle's radius was 3 m (an override), not the
    scenario's 1 m
    WHEN scored
    THEN F is eroded by 3 m: the lanes at x = 2 and 18 now lie outside it, so its area is that
    of x in [3, 17] by y in [3, 9]."""
    waypoints, path = lawnmower()
    write_run(tmp_path, path, waypoints)
    write_sim(tmp_path, None)
    settings = json.loads((tmp_path / "sim.json").read_text())
    settings["vehicle"]["radius_m"] = 3.0
    (tmp_path / "sim.json").write_text(json.dumps(settings))
    built, _ = report.score(report.load_run(tmp_path), small(), wall_s=0.0, b2_restarts=0)
    assert built["free_m2"] == pytest.approx(14.0 * 6.0, rel=0.02)


def test_the_first_pass_of_each_obstacle_goes_into_the_report(tmp_path: Path) -> None:
    """GIVEN the rocky small area and a run whose lane x = 10 detours west of the rock at
    (10, 6) after an avoiding answer, and never avoids the square
    WHEN scored
    THEN the rock is passed on the left (west, going north) 2.5 m off its centre, and the
    square has no pass."""
    waypoints = [[10.0, 1.0], [10.0, 11.0]]
    path = np.array(
        [
            [10.0, 1.0],
            [10.0, 2.0],
            [10.0, 3.0],
            [8.5, 4.5],
            [7.5, 6.0],
            [8.5, 7.5],
            [10.0, 9.0],
            [10.0, 11.0],
        ]
    )
    decisions = ["1,1.00,10.000,2.000,0.00,10.000,11.000,315.00,avoiding,650.0"]
    write_run(tmp_path, path, waypoints, decisions=decisions)
    mission = json.loads((tmp_path / "mission.json").read_text())
    mission["start"] = [10.0, 1.0]
    (tmp_path / "mission.json").write_text(json.dumps(mission))
    built, _ = report.score(
        report.load_run(tmp_path), small(obstacles=True), wall_s=0.0, b2_restarts=0
    )
    assert built["obstacle_passes"] == [
        {"obstacle": 0, "side": "left", "offset_m": 2.5, "t_s": 2.0},
        None,
    ]
    assert built["avoidances"] == 1


def test_an_avoidance_on_a_lane_clear_of_the_obstacle_is_not_its_pass(tmp_path: Path) -> None:
    """GIVEN the rocky small area, an avoiding answer on the lane x = 6 (which runs 3 m clear of
    the rock at (10, 6): something else was avoided), then one on the lane x = 10 southwards,
    which the rock blocks, detouring west
    WHEN scored
    THEN the rock's first pass is the one on x = 10: on the right (west, going south), 1.5 m
    off its centre."""
    waypoints = [[6.0, 1.0], [6.0, 11.0], [10.0, 11.0], [10.0, 1.0]]
    path = np.array(
        [[6.0, 1.0], [6.0, 11.0], [10.0, 11.0], [10.0, 8.0], [8.5, 6.0], [10.0, 4.0], [10.0, 1.0]]
    )
    decisions = [
        "1,0.20,6.000,3.000,0.00,6.000,7.000,350.00,avoiding,650.0",
        "2,1.50,10.000,8.000,180.00,10.000,4.000,215.00,avoiding,650.0",
    ]
    write_run(tmp_path, path, waypoints, decisions=decisions)
    mission = json.loads((tmp_path / "mission.json").read_text())
    mission["start"] = [6.0, 1.0]
    (tmp_path / "mission.json").write_text(json.dumps(mission))
    built, _ = report.score(
        report.load_run(tmp_path), small(obstacles=True), wall_s=0.0, b2_restarts=0
    )
    assert built["obstacle_passes"] == [
        {"obstacle": 0, "side": "right", "offset_m": -1.5, "t_s": 2.0},
        None,
    ]


def test_leg_clearance_is_measured_against_the_obstacle_itself() -> None:
    """GIVEN the rock of radius 1 at (10, 6) WHEN legs run 3 m beside it, through it, or end
    0.5 m short of it THEN their clearances are 2 m, -1 m (its depth) and 0.5 m."""
    world = small(obstacles=True).world
    assert report.leg_clearance_m(world, 0, ((7.0, 0.0), (7.0, 12.0)), 0.1) == pytest.approx(2.0)
    assert report.leg_clearance_m(world, 0, ((10.0, 0.0), (10.0, 12.0)), 0.1) == pytest.approx(-1.0)
    assert report.leg_clearance_m(world, 0, ((10.0, 0.0), (10.0, 4.5)), 0.1) == pytest.approx(0.5)


# --- pictures -----------------------------------------------------------------------------------


def histogram_record() -> dict:
    primary = [0.0] * 360
    for k in list(range(0, 80)) + list(range(330, 360)):
        primary[k] = 250.0
    masked = [1 if p > 200.0 else 0 for p in primary]
    return {
        "decision": 1,
        "seq": 9,
        "t_s": 12.5,
        "x_m": 10.0,
        "y_m": 3.0,
        "heading_deg": 0.0,
        "target_deg": 0.0,
        "answer_heading_deg": 267.5,
        "primary": primary,
        "binary": masked,
        "masked": masked,
        "params": {"tau_low": 100.0, "tau_high": 200.0},
    }


def test_the_map_shows_area_obstacles_plan_path_swaths_and_attempted(tmp_path: Path) -> None:
    """GIVEN the rocky small area, a lawnmower run and one attempted waypoint
    WHEN the map is drawn
    THEN it has the area and both obstacles as patches, the planned path through start and
    waypoints, the real path from the start through every step, one triangle at the attempted
    waypoint, the swath image, equal axes and metre labels."""
    waypoints, path = lawnmower()
    write_run(tmp_path, path, waypoints, attempted=[[18.0, 11.0]])
    run = report.load_run(tmp_path)
    scenario = small(obstacles=True)
    _, covered = report.score(run, scenario, wall_s=0.0, b2_restarts=0)
    ax = plots.map_figure(scenario, run.trajectory, run.mission, covered).axes[0]
    lines = {line.get_label(): line for line in ax.get_lines()}
    assert np.allclose(np.column_stack(lines["real path"].get_data()), path, atol=1e-3)
    planned = np.column_stack(lines["initial BM planned path"].get_data())
    assert planned.tolist() == [[2.0, 1.0], *waypoints]
    triangles = lines["attempted waypoint"]
    assert triangles.get_marker() == "^"
    assert np.column_stack(triangles.get_data()).tolist() == [[18.0, 11.0]]
    assert sum(isinstance(p, Circle) for p in ax.patches) == 1
    assert sum(isinstance(p, Polygon) for p in ax.patches) == 2  # the area and the square
    assert len(ax.images) == 1
    image = ax.images[0].get_array()
    assert image.shape == (*covered.raster.shape, 4)
    assert ax.get_aspect() == 1.0
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("x east [m]", "y north [m]")


def test_the_swath_image_colours_larboard_green_and_starboard_peachpuff() -> None:
    """GIVEN a single northward leg WHEN its swath is shaded THEN cells west of it are green,
    east of it peachpuff, and cells beyond the swath transparent."""
    scenario = small()
    from sim import metrics

    covered = metrics.coverage(scenario.world, [[10.0, 1.0], [10.0, 11.0]], (10.0, 1.0), 2.5, 1.0)
    image = plots.swath_image(covered)
    row, _ = covered.raster.cell_of(10.0, 6.0)
    _, west = covered.raster.cell_of(8.0, 6.0)
    _, east = covered.raster.cell_of(12.0, 6.0)
    _, far = covered.raster.cell_of(16.0, 6.0)
    assert tuple(image[row, west]) == (*plots.LARBOARD_RGB, 1.0)
    assert tuple(image[row, east]) == (*plots.STARBOARD_RGB, 1.0)
    assert image[row, far, 3] == 0.0


def test_the_heading_plot_maps_left_turns_below_zero_and_breaks_at_the_wrap() -> None:
    """GIVEN desired headings 0, 267.5, 350, 10, 45 WHEN plotted THEN they show as 0, -92.5,
    -10, 10, 45 against steps 1..5, with no gap between -10 and 10 (a 20 deg turn), on a
    -185..185 axis; a 179 -> 181 step (drawn 179 -> -179) gets a gap."""
    trajectory = trajectory_of([(0.0, float(i)) for i in range(5)])
    trajectory = report.Trajectory(
        trajectory.t_s,
        trajectory.x_m,
        trajectory.y_m,
        trajectory.heading_deg,
        trajectory.mode,
        np.array([0.0, 267.5, 350.0, 10.0, 45.0]),
    )
    ax = plots.heading_figure(trajectory, "t").axes[0]
    desired = next(line for line in ax.get_lines() if line.get_label() == "desired heading")
    x, y = desired.get_data()
    assert list(x) == [1.0, 2.0, 3.0, 4.0, 5.0]
    assert list(y) == pytest.approx([0.0, -92.5, -10.0, 10.0, 45.0])
    assert ax.get_ylim() == (-185.0, 185.0)
    steps, values = plots.break_at_wraps(np.array([1, 2]), np.array([179.0, -179.0]))
    assert math.isnan(values[1]) and steps.tolist()[0] == 1.0 and values.tolist()[2] == -179.0


def test_the_polar_plot_is_clockwise_from_north_with_both_thresholds() -> None:
    """GIVEN a decision with sectors 0-79 and 330-359 blocked (Figure 8b) WHEN drawn THEN two
    polar axes, north up and clockwise, the primary one with circles at tau_low and tau_high,
    the masked one with 110 blocked bars, and the answer drawn at 267.5 deg."""
    figure = plots.polar_figure(histogram_record())
    primary_ax, masked_ax = figure.axes
    for ax in (primary_ax, masked_ax):
        assert ax.name == "polar"
        assert ax.get_theta_direction() == -1
        assert ax.get_theta_offset() == pytest.approx(math.pi / 2.0)
    radii = {
        line.get_label(): set(np.round(line.get_ydata(), 6))
        for line in primary_ax.get_lines()
        if isinstance(line, Line2D)
    }
    assert radii["tau_low = 100"] == {100.0} and radii["tau_high = 200"] == {200.0}
    answer = next(line for line in masked_ax.get_lines() if line.get_label() == "desired heading")
    assert answer.get_xdata()[0] == pytest.approx(math.radians(267.5))
    outline = masked_ax.patches[0].get_xy()[:-1]  # a closed patch repeats its first vertex
    assert sum(1 for r in outline[:, 1] if r == 1.0) == 2 * 110  # each sector: two vertices


def test_a_polar_figure_redrawn_for_the_next_decision_keeps_nothing_of_the_last() -> None:
    """GIVEN one PolarFigure shown for a decision answered 267.5 deg with 110 sectors blocked
    WHEN it is shown for a blocked decision with every sector blocked and H at 10,000
    THEN the answer's line is hidden on both plots, the title says blocked, the outline is the
    new one (360 sectors at 1), and the radius is log above tau_low, the top at 11,000."""
    painter = plots.PolarFigure({"tau_low": 100.0, "tau_high": 200.0})
    first = histogram_record()
    painter.show(first)
    second = histogram_record()
    second.update(decision=2, answer_heading_deg=None, primary=[10_000.0] * 360, masked=[1] * 360)
    figure = painter.show(second)
    primary_ax, masked_ax = figure.axes
    for ax in (primary_ax, masked_ax):
        answer = next(line for line in ax.get_lines() if line.get_label() == "desired heading")
        assert not answer.get_visible()
    assert figure.get_suptitle().endswith("-> blocked")
    outline = masked_ax.patches[0].get_xy()[:-1]  # a closed patch repeats its first vertex
    assert sum(1 for r in outline[:, 1] if r == 1.0) == 2 * 360
    assert primary_ax.get_yscale() == "symlog"
    assert primary_ax.get_ylim()[1] == pytest.approx(11_000.0)
    painter.show(first)
    assert primary_ax.get_yscale() == "linear"
    assert primary_ax.get_ylim()[1] == pytest.approx(275.0)


def test_a_peak_far_above_the_thresholds_gets_a_log_radius() -> None:
    """GIVEN H peaking at 100 tau_low WHEN drawn THEN the primary radius is symlog with its
    linear part up to tau_low, so the threshold circles stay visible; at 2.5 tau_low it is
    linear."""
    record = histogram_record()
    record["primary"] = [10_000.0 if p else 0.0 for p in record["primary"]]
    ax = plots.polar_figure(record).axes[0]
    assert ax.get_yscale() == "symlog"
    assert ax.yaxis.get_transform().linthresh == 100.0
    assert plots.polar_figure(histogram_record()).axes[0].get_yscale() == "linear"


def test_draw_all_writes_the_pictures_and_drops_stale_ones(tmp_path: Path) -> None:
    """GIVEN a run with two histogram records and a polar_5.png left from an earlier run
    WHEN every picture is drawn
    THEN map.png, heading.png, polar_1.png and polar_2.png exist as PNGs of the figure sizes at
    110 dpi, and polar_5.png is gone."""
    waypoints, path = lawnmower()
    write_run(tmp_path, path, waypoints, histograms=[histogram_record(), histogram_record()])
    (tmp_path / "polar_5.png").write_bytes(b"old")
    run = report.load_run(tmp_path)
    scenario = small(obstacles=True)
    _, covered = report.score(run, scenario, wall_s=0.0, b2_restarts=0)
    written = plots.draw_all(tmp_path, scenario, run, covered)
    names = sorted(p.name for p in written)
    assert names == ["heading.png", "map.png", "polar_1.png", "polar_2.png"]
    assert not (tmp_path / "polar_5.png").exists()
    width_in, height_in = plots.map_size_in(scenario.world.area)
    assert png_size(tmp_path / "map.png") == (round(width_in * 110), round(height_in * 110))
    assert png_size(tmp_path / "heading.png") == (990, 440)
    assert png_size(tmp_path / "polar_1.png") == (1100, 572)
