"""sim.reach on constructed worlds: the reachable free area, what the margin costs, and the
reason of each unreachable region; and the report keys that carry them."""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest
from matplotlib.patches import PathPatch

from sim import plots, reach, report
from sim.raster import raster_for
from sim.world import PolygonObstacle, World

AREA = ((0.0, 0.0), (60.0, 0.0), (60.0, 40.0), (0.0, 40.0))
START = (5.0, 20.0)
RADIUS_M = 1.0
SAFETY_M = 2.0
FREE_M2 = 58.0 * 38.0
"""The empty area eroded by the vehicle radius."""
EAST_M2 = (59.0 - 32.0) * (39.0 - 1.0)
"""East of a wall at x in [29, 31], eroded by the radius from the wall and the area's edge."""


def box(x0: float, y0: float, x1: float, y1: float) -> PolygonObstacle:
    return PolygonObstacle(((x0, y0), (x1, y0), (x1, y1), (x0, y1)))


def wall_with_gap(gap_m: float) -> World:
    """A wall 2 m thick across the whole area at x = 29..31 and 10 m beyond it (past the fence),
    with one gap of ``gap_m`` centred at y = 20."""
    low, high = 20.0 - gap_m / 2.0, 20.0 + gap_m / 2.0
    return World(AREA, (box(29.0, -10.0, 31.0, low), box(29.0, high, 31.0, 50.0)))


def analyse(world: World, fence_margin_m: float = 2.0) -> reach.Reach:
    return reach.analyse(world, START, RADIUS_M, SAFETY_M, fence_margin_m)


def test_an_open_area_is_all_reachable_and_the_margin_costs_nothing() -> None:
    """GIVEN the empty 60 x 40 m area WHEN analysed with d_s = 2 m THEN R is all of F's free area
    (58 x 38 m: a 90 deg corner loses nothing to a 3 m disc that the 1 m erosion keeps), no
    region is unreachable and the safe passing width is 6 m."""
    found = analyse(World(AREA))
    assert found.reachable.area == pytest.approx(FREE_M2, rel=1e-6)
    assert found.margin_unreachable_m2 == pytest.approx(0.0, abs=1e-3)
    assert found.regions == () and found.unreachable_m2 == pytest.approx(0.0, abs=1e-3)
    assert found.safe_passing_width_m == 6.0


def test_a_gap_narrower_than_the_safe_width_cuts_off_what_lies_beyond_it() -> None:
    """GIVEN a wall across the area with a 5 m gap (wider than the vehicle's 2 m, narrower than
    the safe 6 m) WHEN analysed THEN everything east of the wall is one region, reason
    narrow_passage, of the east side's area plus the part of the gap the 3 m disc cannot sweep;
    that is exactly what the margin costs, and with d_s = 0 it is all reachable."""
    world = wall_with_gap(5.0)
    found = analyse(world)
    assert [r.reason for r in found.regions] == ["narrow_passage"]
    (region,) = found.regions
    assert EAST_M2 < region.area_m2 < EAST_M2 + 2.0 * 3.0 + 1.0
    assert region.centroid_m[0] > 31.0
    assert found.margin_unreachable_m2 == pytest.approx(region.area_m2, rel=1e-6)
    assert found.by_reason_m2["narrow_passage"] == pytest.approx(region.area_m2, rel=1e-6)
    bare = reach.analyse(world, START, RADIUS_M, 0.0)
    assert bare.regions == () and bare.margin_unreachable_m2 == pytest.approx(0.0, abs=1e-6)


def test_a_gap_wider_than_the_safe_width_leaves_everything_reachable() -> None:
    """GIVEN the same wall with an 8 m gap WHEN analysed THEN nothing is unreachable: the 3 m
    disc passes the gap and sweeps up to the wall's faces (convex corners cost nothing)."""
    found = analyse(wall_with_gap(8.0))
    assert found.regions == ()
    assert found.margin_unreachable_m2 == pytest.approx(0.0, abs=1e-3)
    assert found.reachable.area == pytest.approx(found.free.area, rel=1e-6)


def test_a_walled_pocket_is_enclosed() -> None:
    """GIVEN a box of 1 m walls, 10 x 10 m inside, standing in the area WHEN analysed THEN its
    8 x 8 m eroded inside is one region, reason enclosed, and nothing else is unreachable."""
    walls = (
        box(20.0, 5.0, 32.0, 6.0),
        box(20.0, 16.0, 32.0, 17.0),
        box(20.0, 6.0, 21.0, 16.0),
        box(31.0, 6.0, 32.0, 16.0),
    )
    found = analyse(World(AREA, walls))
    assert [r.reason for r in found.regions] == ["enclosed"]
    assert found.regions[0].area_m2 == pytest.approx(64.0, rel=1e-6)
    assert found.regions[0].centroid_m == pytest.approx((26.0, 11.0))
    assert found.margin_unreachable_m2 == pytest.approx(0.0, abs=1e-3)


def test_the_inside_of_an_obstacle_straddling_the_edge_is_outside_the_fence() -> None:
    """GIVEN a U-shaped obstacle straddling the southern edge, open to the south, its arms
    reaching 10 m beyond the area (past the 2 m fence) WHEN analysed THEN its inside within the
    area (14 x 6 m after erosion) is reachable only round the outside of the fence: one region,
    reason outside_fence. With a fence margin of 12 m the bare vehicle could pass the arms' ends
    1 m off but not with its 3 m margin (narrow_passage); with 15 m it goes round: nothing is
    unreachable."""
    u_shape = PolygonObstacle(
        (
            *((20.0, -10.0), (22.0, -10.0), (22.0, 8.0), (38.0, 8.0)),
            *((38.0, -10.0), (40.0, -10.0), (40.0, 10.0), (20.0, 10.0)),
        )
    )
    world = World(AREA, (u_shape,))
    found = analyse(world)
    assert [r.reason for r in found.regions] == ["outside_fence"]
    assert found.regions[0].area_m2 == pytest.approx(14.0 * 6.0, rel=1e-6)
    assert [r.reason for r in analyse(world, fence_margin_m=12.0).regions] == ["narrow_passage"]
    assert analyse(world, fence_margin_m=15.0).regions == ()


def test_the_reachable_mask_is_the_cells_inside_r() -> None:
    """GIVEN the 5 m gap world WHEN R is rasterised at 0.25 m THEN its cells measure R's area
    within 0.5 %, and no cell east of the wall is in it."""
    found = analyse(wall_with_gap(5.0))
    grid = raster_for(AREA, 0.25)
    mask = reach.reachable_mask(found, grid)
    assert mask.sum() * 0.0625 == pytest.approx(found.reachable.area, rel=0.005)
    x, _ = grid.centres()
    assert not np.any(mask & (x > 31.0))


def test_bad_parameters_are_refused_by_name() -> None:
    with pytest.raises(ValueError, match=r"safety_distance_m: must be a finite number >= 0"):
        reach.analyse(World(AREA), START, RADIUS_M, -1.0)
    with pytest.raises(ValueError, match=r"fence_margin_m: must be a finite number >= 0"):
        reach.analyse(World(AREA), START, RADIUS_M, 2.0, math.nan)


def test_the_run_records_name_the_margin_and_fence_the_report_uses() -> None:
    """GIVEN mission.json as B1 writes it WHEN d_s and the fence margin are looked up THEN d_s
    is the welcome's (B2's parameters from B1's HELLO), else the default; the fence margin is
    mission.json's own key when present, else 2 m."""
    assert reach.safety_distance_of({"welcome": {"safety_distance_m": 3.5}}, 2.0) == 3.5
    assert reach.safety_distance_of({"welcome": {}}, 2.0) == 2.0
    assert reach.fence_margin_of({"fence_margin_m": 0.0}) == 0.0
    assert reach.fence_margin_of({}) == reach.DEFAULT_FENCE_MARGIN_M


GAP_SCENARIO = """
name = "gap"

[area]
width_m = 60.0
height_m = 40.0

[start]
x_m = 5.0
y_m = 20.0
heading_deg = 0.0

[[obstacles]]
type = "polygon"
points = [[29.0, -10.0], [31.0, -10.0], [31.0, 17.5], [29.0, 17.5]]

[[obstacles]]
type = "polygon"
points = [[29.0, 22.5], [31.0, 22.5], [31.0, 50.0], [29.0, 50.0]]
"""


def write_gap_run(out: Path, safety_distance_m: float) -> None:
    """Telemetry of a run that swept the west half in lanes 8 m apart, as B1 writes it."""
    xs = np.arange(4.0, 29.0, 8.0)
    points: list[list[float]] = [[4.0, 2.0]]
    for k, x in enumerate(xs):
        ends = [[float(x), 2.0], [float(x), 38.0]]
        points += ends if k % 2 == 0 else ends[::-1]
    path = np.asarray(points)
    dense = [path[0]]
    for a, b in itertools.pairwise(path):
        n = max(1, round(float(np.hypot(*(b - a))) / 0.5))
        dense += [a + (b - a) * (i / n) for i in range(1, n + 1)]
    rows = ["t_s,x_m,y_m,heading_deg,mode,desired_heading_deg"]
    rows += [f"{0.5 * i:.2f},{p[0]:.3f},{p[1]:.3f},0.00,cruise,0.00" for i, p in enumerate(dense)]
    (out / "trajectory.csv").write_text("\n".join(rows[:1] + rows[2:]) + "\n")
    header = "seq,t_s,x_m,y_m,heading_deg,target_x_m,target_y_m,answer_heading_deg,mode,rtt_us"
    (out / "decisions.csv").write_text(header + "\n")
    mission = {
        "scenario": "gap",
        "seed": None,
        "completed": True,
        "start": [4.0, 2.0],
        "waypoints": points[1:],
        "planned_length_m": 100.0,
        "attempted_waypoints": [],
        "decisions": 0,
        "mission_time_s": 10.0,
        "holds": 0,
        "welcome": {"safety_distance_m": safety_distance_m, "robot_radius_m": 1.0},
    }
    (out / "mission.json").write_text(json.dumps(mission))
    truth = {"collisions": 0, "min_clearance_m": 3.0, "pings": 1, "dropouts": 0}
    (out / "truth.json").write_text(json.dumps(truth))


def test_the_report_gives_coverage_of_the_reachable_area_and_the_regions(tmp_path: Path) -> None:
    """GIVEN a run over the 5 m gap world that swept only the west of the wall, flown with
    d_s = 2 m WHEN scored THEN report.json keeps its keys and adds the reachable coverage (the
    west side, nearly all swept), the margin's cost and one narrow_passage region east of the
    wall; the map hatches it with a legend entry. Flown with d_s = 0.5 m (a 3 m safe width),
    the east side is reachable: the reachable coverage drops to about the plain coverage."""
    from sim.scenario import loads_scenario

    scenario = loads_scenario(GAP_SCENARIO, "gap.toml")
    write_gap_run(tmp_path, 2.0)
    run = report.load_run(tmp_path)
    built, covered = report.score(run, scenario, wall_s=1.0, b2_restarts=0)
    for key in ("coverage_fraction", "free_m2", "covered_m2", "obstacle_passes", "steps"):
        assert key in built
    assert built["safety_distance_m"] == 2.0 and built["fence_margin_m"] == 2.0
    assert built["safe_passing_width_m"] == 6.0
    assert built["coverage_fraction"] < 0.55
    assert built["coverage_fraction_reachable"] > 0.97
    assert built["reachable_m2"] < built["free_m2"] - EAST_M2 + 1.0
    assert built["margin_unreachable_m2"] == pytest.approx(
        built["unreachable_by_reason_m2"]["narrow_passage"]
    )
    (region,) = built["unreachable_regions"]
    assert region["reason"] == "narrow_passage" and region["centroid_m"][0] > 31.0
    assert region["area_m2"] > EAST_M2
    json.dumps(built, allow_nan=False)
    ax = plots.map_figure(scenario, run.trajectory, run.mission, covered).axes[0]
    hatched = [p for p in ax.patches if isinstance(p, PathPatch) and p.get_hatch()]
    assert len(hatched) == 1
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "unreachable: narrow passage" in labels
    small_margin = tmp_path / "small"
    small_margin.mkdir()
    write_gap_run(small_margin, 0.5)
    built_small, _ = report.score(
        report.load_run(small_margin), scenario, wall_s=1.0, b2_restarts=0
    )
    assert built_small["unreachable_regions"] == []
    assert built_small["coverage_fraction_reachable"] == pytest.approx(
        built_small["coverage_fraction"], abs=0.002
    )
