"""controller_b1.revisit and controller_b1.deadend: revisits that cover the holes they are
planned for, keep r_rs from every echo, refuse passages narrower than 2 r_rs with the right
reason, order the regions no worse than index order, and find the way out of a U-trap."""

from __future__ import annotations

import dataclasses
import itertools
import math
import random

import pytest

from controller_b1.coverage.plan import LANE_END, LANE_START, TRANSIT, Waypoint
from controller_b1.covermap import CoverMap
from controller_b1.deadend import find_escape
from controller_b1.gridpath import clearance_mask
from controller_b1.revisit import (
    ENCLOSED,
    FENCE,
    NARROW,
    Geometry,
    RevisitConfig,
    plan_revisits,
)
from controller_b1.tour import order_segments, transit_length
from protocol.tomlconf import ConfigError, build

AREA = [(0.0, 0.0), (100.0, 0.0), (100.0, 60.0), (0.0, 60.0)]
W = 5.0
GEOMETRY = Geometry(
    radius_m=1.0, safety_m=2.0, swath_m=W, lane_spacing_m=8.0, lane_heading_deg=90.0
)
R_RS = GEOMETRY.clearance_m
HALF_DIAGONAL_M = 0.5 * math.sqrt(2.0) * RevisitConfig().cell_m
SLACK_M = RevisitConfig().centre_slack_m
"""How much nearer than r_rs a route's cell centres may come (an exact ray)."""
ROUTE_CLEARANCE_M = R_RS - SLACK_M - HALF_DIAGONAL_M
"""The least a route keeps from an echo: its cells' centres r_rs less the slack, and a leg
between two centres half a cell's diagonal less."""


def wall(
    cmap: CoverMap, a: tuple[float, float], b: tuple[float, float]
) -> list[tuple[float, float]]:
    """Echoes every 0.2 m from a to b, each hit twice (confirmed); returns the points."""
    n = max(1, math.ceil(math.dist(a, b) / 0.2))
    points = [(a[0] + (b[0] - a[0]) * k / n, a[1] + (b[1] - a[1]) * k / n) for k in range(n + 1)]
    for x, y in points:
        cmap.mark_echo(x, y)
        cmap.mark_echo(x, y)
    return points


def rock(cmap: CoverMap, x: float, y: float, radius: float) -> list[tuple[float, float]]:
    """Echoes every 2 deg around a circle, each hit twice."""
    points = []
    for k in range(180):
        a = math.radians(2 * k)
        p = (x + radius * math.cos(a), y + radius * math.sin(a))
        cmap.mark_echo(*p)
        cmap.mark_echo(*p)
        points.append(p)
    return points


def lanes(cmap: CoverMap, skip: dict[float, tuple[float, float]] | None = None) -> None:
    """The main plan's lanes along x, 8 m apart; ``skip``: per lane y, the x stretch not flown."""
    for k in range(8):
        y = 4.0 + 8.0 * k
        if skip and y in skip:
            a, b = skip[y]
            cmap.mark_swept(0.0, y, a, y, W)
            cmap.mark_swept(b, y, 100.0, y, W)
        else:
            cmap.mark_swept(0.0, y, 100.0, y, W)


def fly(cmap: CoverMap, start: tuple[float, float], waypoints: tuple[Waypoint, ...]) -> None:
    """Sweep the plan's polyline as the vehicle would."""
    here = start
    for wp in waypoints:
        cmap.mark_swept(here[0], here[1], wp.x_m, wp.y_m, W)
        here = (wp.x_m, wp.y_m)


def segment_point_distance(p, a, b) -> float:
    ax, ay = a
    ex, ey = b[0] - ax, b[1] - ay
    ll = ex * ex + ey * ey
    s = 0.0 if ll == 0 else max(0.0, min(1.0, ((p[0] - ax) * ex + (p[1] - ay) * ey) / ll))
    return math.hypot(p[0] - ax - s * ex, p[1] - ay - s * ey)


def path_clearance(start, waypoints, echoes) -> float:
    """The least distance from any point of the polyline to any echo."""
    best = math.inf
    here = start
    for wp in waypoints:
        there = (wp.x_m, wp.y_m)
        for e in echoes:
            best = min(best, segment_point_distance(e, here, there))
        here = there
    return best


def test_a_hole_behind_a_rock_is_revisited_and_covered_at_clearance() -> None:
    """GIVEN lanes broken around a rock (the hole on both sides of it) WHEN revisits are planned
    from the area's far corner and flown THEN no region worth a revisit is left but (part of)
    the rock's inside, which is reported enclosed; every point of the path keeps r_rs less half
    a cell's diagonal from every echo (r_rs at the cells' centres) and lies in the fence; the
    kinds pair up lane_start, lane_end."""
    cmap = CoverMap.for_area(AREA, fence_margin_m=2.0)
    lanes(cmap, {28.0: (30.0, 60.0)})
    echoes = rock(cmap, 45.0, 28.0, 4.0)
    start = (100.0, 60.0)
    plan = plan_revisits(cmap, start, GEOMETRY)
    assert len(plan.regions) == 2
    assert [u.reason for u in plan.unreachable] == [ENCLOSED]
    kinds = [wp.kind for wp in plan.waypoints if wp.kind != TRANSIT]
    assert kinds == [LANE_START, LANE_END] * (len(kinds) // 2) and kinds
    assert path_clearance(start, plan.waypoints, echoes) >= ROUTE_CLEARANCE_M
    fence = cmap.mask_of_runs(cmap.fence_runs)
    assert all(fence[cmap.cell_of(wp.x_m, wp.y_m)] for wp in plan.waypoints)
    fly(cmap, start, plan.waypoints)
    inside = set(plan.unreachable[0].region.cells())
    for region in cmap.uncovered_regions(RevisitConfig().min_region_m2, 2):
        assert set(region.cells()) <= inside
    assert all(math.dist(cmap.centre_of(c), (45.0, 28.0)) < 4.0 for c in inside)
    assert plan.passes_m > 0 and plan.transit_m > 0


def test_the_revisit_of_a_big_hole_is_boustrophedon_w_t_apart() -> None:
    """GIVEN a 30 m stretch of three lanes never flown WHEN revisited THEN three passes along x,
    8 m apart, alternating direction, and flying them covers the hole."""
    cmap = CoverMap.for_area(AREA)
    lanes(cmap, {20.0: (40.0, 70.0), 28.0: (40.0, 70.0), 36.0: (40.0, 70.0)})
    plan = plan_revisits(cmap, (0.0, 0.0), GEOMETRY)
    starts = [wp for wp in plan.waypoints if wp.kind == LANE_START]
    ends = [wp for wp in plan.waypoints if wp.kind == LANE_END]
    assert len(starts) == 3
    ys = [wp.y_m for wp in starts]
    assert [b - a for a, b in itertools.pairwise(ys)] in ([8.0, 8.0], [-8.0, -8.0])
    assert all(s.y_m == e.y_m for s, e in zip(starts, ends, strict=True))
    directions = [math.copysign(1.0, e.x_m - s.x_m) for s, e in zip(starts, ends, strict=True)]
    assert directions[0] == -directions[1] == directions[2]
    fly(cmap, (0.0, 0.0), plan.waypoints)
    assert cmap.uncovered_regions(1.0) == []


def divided(gap_m: float, wall_to_edge: bool = False) -> tuple[CoverMap, list]:
    """The area cut by a wall at x = 50 with a gap of ``gap_m`` centred at y = 30; the west half
    covered. ``wall_to_edge``: no gap, and the wall runs past the 2 m fence (to 2.5 m beyond
    the area)."""
    cmap = CoverMap.for_area(AREA, fence_margin_m=2.0)
    for k in range(8):
        cmap.mark_swept(0.0, 4.0 + 8.0 * k, 44.0, 4.0 + 8.0 * k, W)
    if wall_to_edge:
        echoes = wall(cmap, (50.0, -2.5), (50.0, 62.5))
    else:
        echoes = wall(cmap, (50.0, 0.0), (50.0, 30.0 - gap_m / 2)) + wall(
            cmap, (50.0, 30.0 + gap_m / 2), (50.0, 60.0)
        )
    return cmap, echoes


def test_a_passage_narrower_than_twice_the_routes_clearance_is_refused_as_narrow() -> None:
    """GIVEN a 5.5 m gap (2 r_rs = 6 m) into the unswept half WHEN planned THEN the half behind
    is reported narrow and no waypoint is planned; GIVEN 8 m THEN it is revisited through the gap
    at clearance r_rs (at the route cells' centres), and with a 1 m route margin (routes keep
    r_rs + 1 m = 4 m, so the gap must be over 8 m) it is narrow; GIVEN 10 m and that margin THEN
    it is revisited at clearance r_rs + 1 m."""
    cmap, _ = divided(5.5)
    plan = plan_revisits(cmap, (10.0, 30.0), GEOMETRY)
    assert plan.waypoints == ()
    big = [u for u in plan.unreachable if u.region.area_m2 > 1000.0]
    assert [u.reason for u in big] == [NARROW]
    cmap, echoes = divided(8.0)
    plan = plan_revisits(cmap, (10.0, 30.0), GEOMETRY)
    assert [r.area_m2 > 1000.0 for r in plan.regions] == [True]
    assert path_clearance((10.0, 30.0), plan.waypoints, echoes) >= ROUTE_CLEARANCE_M
    margin = RevisitConfig(route_margin_m=1.0)
    plan = plan_revisits(cmap, (10.0, 30.0), GEOMETRY, margin)
    assert [u.reason for u in plan.unreachable if u.region.area_m2 > 1000.0] == [NARROW]
    cmap, echoes = divided(10.0)
    plan = plan_revisits(cmap, (10.0, 30.0), GEOMETRY, margin)
    assert [r.area_m2 > 1000.0 for r in plan.regions] == [True]
    assert path_clearance((10.0, 30.0), plan.waypoints, echoes) >= ROUTE_CLEARANCE_M + 1.0
    fence = cmap.mask_of_runs(cmap.fence_runs_within(1.0))
    assert all(fence[cmap.cell_of(wp.x_m, wp.y_m)] for wp in plan.waypoints)


def test_a_passage_a_little_wider_than_twice_r_rs_is_flown_through() -> None:
    """GIVEN a 6.6 m gap (2 r_rs = 6 m: 0.3 m to spare either side, like the throats of the
    ``corners`` family) WHEN planned THEN the half behind it is revisited through the gap, since
    the route keeps r_rs at its cells' centres; kept from every point of its cells, as before,
    no cell of the wall's column is left in the gap (0.25 m cells' worth of room is not a
    cell), and the half behind is reported narrow, as under a cone."""
    cmap, echoes = divided(6.6)
    plan = plan_revisits(cmap, (10.0, 30.0), GEOMETRY)
    assert [r.area_m2 > 1000.0 for r in plan.regions] == [True]
    assert not [u for u in plan.unreachable if u.region.area_m2 > 1000.0]
    assert path_clearance((10.0, 30.0), plan.waypoints, echoes) >= ROUTE_CLEARANCE_M
    column = [cmap.cell_of(50.1, 26.0 + 0.5 * k) for k in range(17)]
    for centres, expected in ((True, True), (False, False)):
        safe = clearance_mask(cmap, R_RS, 2, whole_cells=True, centres=centres)
        assert any(safe[i] for i in column) is expected
    # Under a cone B1 plans on whole cells (Geometry.centre_routes False): the gap is narrow.
    cone = dataclasses.replace(GEOMETRY, centre_routes=False)
    plan = plan_revisits(cmap, (10.0, 30.0), cone)
    assert [u.reason for u in plan.unreachable if u.region.area_m2 > 1000.0] == [NARROW]


def test_a_stall_in_a_gap_closes_it_to_later_plans_and_one_in_open_water_is_passed_by() -> None:
    """GIVEN the 8 m gap the vehicle flies through (test above) WHEN a leg ran out of time
    ending in the gap (a stall at its middle) THEN with ``stall_radius_m`` r_r the next plan
    keeps r_r clear of it: the half behind is reported narrow, no waypoint lies east of the
    wall, and with ``stall_radius_m`` 0 (the default) the plan goes through as before; GIVEN
    a 20 m gap THEN a stall at its middle still leaves the half behind revisited, over a path
    at least r_r less half a cell's diagonal from the stall."""
    stalls = RevisitConfig(stall_radius_m=GEOMETRY.radius_m)
    cmap, _ = divided(8.0)
    cmap.mark_stall(50.0, 30.0)
    plan = plan_revisits(cmap, (10.0, 30.0), GEOMETRY, stalls)
    assert [u.reason for u in plan.unreachable if u.region.area_m2 > 1000.0] == [NARROW]
    assert all(wp.x_m < 50.0 for wp in plan.waypoints)
    plan = plan_revisits(cmap, (10.0, 30.0), GEOMETRY)  # the default: 0
    assert [r.area_m2 > 1000.0 for r in plan.regions] == [True]
    cmap, _ = divided(20.0)
    cmap.mark_stall(50.0, 30.0)
    plan = plan_revisits(cmap, (10.0, 30.0), GEOMETRY, stalls)
    assert [r.area_m2 > 1000.0 for r in plan.regions] == [True]
    stall_m = path_clearance((10.0, 30.0), plan.waypoints, [(50.0, 30.0)])
    assert stall_m >= GEOMETRY.radius_m - HALF_DIAGONAL_M


def test_a_passage_just_over_twice_r_rs_is_flown_through_with_a_centre_slack() -> None:
    """GIVEN a 6.2 m gap (0.1 m to spare either side of 2 r_rs), where every cell centre in
    the gap's column lies 2.86 m from a wall's end WHEN planned with a 0.2 m centre slack (the
    default) THEN the half behind it is revisited through the gap, every leg at least r_rs less
    the slack and half a cell's diagonal from every echo; with no slack it is reported narrow,
    and under a cone (whole-cell routes) it is narrow whatever the slack."""
    cmap, echoes = divided(6.2)
    assert SLACK_M == 0.2
    slack = dataclasses.replace(RevisitConfig(), centre_slack_m=0.2)
    plan = plan_revisits(cmap, (10.0, 30.0), GEOMETRY, slack)
    assert [r.area_m2 > 1000.0 for r in plan.regions] == [True]
    assert not [u for u in plan.unreachable if u.region.area_m2 > 1000.0]
    clearance = path_clearance((10.0, 30.0), plan.waypoints, echoes)
    assert R_RS - 0.2 - HALF_DIAGONAL_M <= clearance < R_RS
    no_slack = dataclasses.replace(RevisitConfig(), centre_slack_m=0.0)
    plan = plan_revisits(cmap, (10.0, 30.0), GEOMETRY, no_slack)
    assert [u.reason for u in plan.unreachable if u.region.area_m2 > 1000.0] == [NARROW]
    cone = dataclasses.replace(GEOMETRY, centre_routes=False)
    plan = plan_revisits(cmap, (10.0, 30.0), cone, slack)
    assert [u.reason for u in plan.unreachable if u.region.area_m2 > 1000.0] == [NARROW]


def test_a_region_reachable_only_outside_the_fence_or_not_at_all() -> None:
    """GIVEN a wall from edge to edge WHEN the map's margin leaves a way round it beyond the
    fence THEN the half behind it is 'fence'; GIVEN it closed by walls along the margin too THEN
    'enclosed'."""
    cmap, _ = divided(0.0, wall_to_edge=True)
    plan = plan_revisits(cmap, (10.0, 30.0), GEOMETRY)
    assert [u.reason for u in plan.unreachable if u.region.area_m2 > 1000.0] == [FENCE]
    wall(cmap, (50.0, 62.5), (50.0, 70.0))
    wall(cmap, (50.0, -10.0), (50.0, -2.5))
    plan = plan_revisits(cmap, (10.0, 30.0), GEOMETRY)
    assert [u.reason for u in plan.unreachable if u.region.area_m2 > 1000.0] == [ENCLOSED]


def test_routes_take_only_cells_wholly_inside_the_fence_and_dead_ends_every_cell() -> None:
    """GIVEN a 2 m fence WHEN routes build their mask THEN it lies within the plain mask that
    the dead-end detector uses; the row of cells whose centres are 1.75 m outside the area is
    in the plain mask only (a cell counts for routes when its centre is half its diagonal,
    0.35 m, inside the fence line), and the row 1.25 m out is in both."""
    cmap = CoverMap.for_area(AREA, fence_margin_m=2.0)
    plain = clearance_mask(cmap, R_RS, 1)
    route = clearance_mask(cmap, R_RS, 1, whole_cells=True)
    assert all(p >= r for p, r in zip(plain, route, strict=True))
    edge = cmap.cell_of(50.0, -1.75)
    assert plain[edge] and not route[edge]
    assert route[cmap.cell_of(50.0, -1.25)]


@pytest.mark.parametrize("seed", [7, 8, 9, 10])
def test_ordering_is_never_longer_than_index_order(seed: int) -> None:
    """GIVEN random segments WHEN ordered THEN each is flown once and the straight-line transit
    is at most that of the index order."""
    rng = random.Random(seed)
    segments = []
    for _ in range(rng.randint(3, 15)):
        a = (rng.uniform(0, 300), rng.uniform(0, 200))
        segments.append((a, (a[0] + rng.uniform(-20, 20), a[1] + rng.uniform(-20, 20))))
    start = (0.0, 0.0)
    order = order_segments(start, segments)
    assert sorted(k for k, _ in order) == list(range(len(segments)))
    plain = [(k, False) for k in range(len(segments))]
    assert transit_length(start, segments, order) <= transit_length(start, segments, plain)


def test_regions_are_flown_nearest_first() -> None:
    """GIVEN holes west, middle and east, listed largest first WHEN planned from the west edge
    THEN they are flown west to east."""
    cmap = CoverMap.for_area(AREA)
    lanes(cmap, {12.0: (10.0, 25.0), 28.0: (40.0, 70.0), 44.0: (75.0, 95.0)})
    plan = plan_revisits(cmap, (0.0, 30.0), GEOMETRY)
    xs = [r.point[0] for r in plan.regions]
    assert len(xs) == 3 and xs == sorted(xs)


def u_trap(cmap: CoverMap, inner_m: float) -> list[tuple[float, float]]:
    """A U open to the west: walls from x = 40 to 60 at y = 30 -/+ inner / 2, closed at x = 60."""
    lo, hi = 30.0 - inner_m / 2, 30.0 + inner_m / 2
    return (
        wall(cmap, (40.0, lo), (60.0, lo))
        + wall(cmap, (40.0, hi), (60.0, hi))
        + wall(cmap, (60.0, lo), (60.0, hi))
    )


@pytest.mark.parametrize(("inner_m", "kept_m"), [(5.0, 2.0), (3.5, 1.0)])
def test_the_dead_end_detector_finds_the_exit_of_a_narrow_u_trap(
    inner_m: float, kept_m: float
) -> None:
    """GIVEN the vehicle deep in a U narrower than 2 r_rs WHEN asked for the way to a goal
    beyond its closed end THEN it is trapped, it backs out through the mouth before turning,
    keeping r_r + d_s / 2 from the walls where the pocket has room for it (5 m) and r_r where it
    has not (3.5 m), and past the mouth every leg keeps r_rs."""
    cmap = CoverMap.for_area(AREA, fence_margin_m=2.0)
    echoes = u_trap(cmap, inner_m)
    escape = find_escape(cmap, (57.0, 30.0), GEOMETRY, goals=[(80.0, 30.0)])
    assert escape is not None and escape.trapped
    assert escape.goal == (80.0, 30.0)
    first = escape.waypoints[0]
    assert first.x_m < 40.0 and abs(first.y_m - 30.0) < inner_m / 2
    assert 17.0 <= escape.backing_m <= 25.0
    out = escape.waypoints
    assert path_clearance((57.0, 30.0), out, echoes) >= kept_m
    assert path_clearance((first.x_m, first.y_m), out[1:], echoes) >= R_RS
    assert (out[-1].x_m, out[-1].y_m) == (80.0, 30.0)
    assert all(wp.kind == TRANSIT for wp in out)


def test_the_escape_leads_to_the_first_goal_it_can_reach_not_the_nearest() -> None:
    """GIVEN the vehicle deep in a 5 m U open to the west, and two goals: first the point beyond
    the closed end where its leg goes on (80, 30), then a waypoint west of the mouth (20, 30),
    far nearer the way out WHEN asked for the way out THEN it leads to the first: the escape
    rejoins the leg it left. The nearest goal skipped the rest of the leg; given alone, the
    west one is led to."""
    cmap = CoverMap.for_area(AREA, fence_margin_m=2.0)
    u_trap(cmap, 5.0)
    ordered = find_escape(cmap, (57.0, 30.0), GEOMETRY, goals=[(80.0, 30.0), (20.0, 30.0)])
    assert ordered is not None and ordered.trapped
    assert ordered.goal == (80.0, 30.0)
    last = ordered.waypoints[-1]
    assert (last.x_m, last.y_m) == (80.0, 30.0)
    alone = find_escape(cmap, (57.0, 30.0), GEOMETRY, goals=[(20.0, 30.0)])
    assert alone is not None and alone.goal == (20.0, 30.0)


def test_an_escape_towards_a_goal_against_a_wall_ends_r_rs_clear_of_it() -> None:
    """GIVEN the vehicle deep in a 5 m U-trap and the next waypoint 1 m outside its closed end
    (against the wall) WHEN asked for the way out THEN it leads to that goal but ends at the
    nearest cell r_rs clear of every echo, short of the goal: the mission it interrupted flies
    the rest under its own rules, not the escape inside r_rs."""
    cmap = CoverMap.for_area(AREA, fence_margin_m=2.0)
    echoes = u_trap(cmap, 5.0)
    goal = (61.0, 30.0)
    escape = find_escape(cmap, (57.0, 30.0), GEOMETRY, goals=[goal])
    assert escape is not None and escape.trapped and escape.goal == goal
    last = escape.waypoints[-1]
    assert min(math.dist((last.x_m, last.y_m), e) for e in echoes) >= R_RS
    assert math.dist((last.x_m, last.y_m), goal) <= R_RS + cmap.cell_m
    first = escape.waypoints[0]
    assert path_clearance((first.x_m, first.y_m), escape.waypoints[1:], echoes) >= R_RS


def test_a_wide_pocket_is_not_a_trap_but_still_gets_its_way_out() -> None:
    """GIVEN the vehicle in a U 10 m wide WHEN asked for the same goal THEN not trapped, and the
    way out keeps r_rs all along."""
    cmap = CoverMap.for_area(AREA, fence_margin_m=2.0)
    echoes = u_trap(cmap, 10.0)
    escape = find_escape(cmap, (55.0, 30.0), GEOMETRY, goals=[(80.0, 30.0)])
    assert escape is not None and not escape.trapped
    assert escape.backing_m == 0.0
    assert path_clearance((55.0, 30.0), escape.waypoints, echoes) >= R_RS


def test_no_escape_from_a_closed_box() -> None:
    """GIVEN the vehicle inside a closed box of echoes WHEN asked THEN None."""
    cmap = CoverMap.for_area(AREA)
    for a, b in (
        ((30, 20), (50, 20)),
        ((50, 20), (50, 40)),
        ((50, 40), (30, 40)),
        ((30, 40), (30, 20)),
    ):
        wall(cmap, a, b)
    assert find_escape(cmap, (40.0, 30.0), GEOMETRY, goals=[(80.0, 30.0)]) is None


def test_config_loads_with_ranges_checked() -> None:
    """GIVEN TOML tables WHEN built THEN defaults fill in, an unknown key and an out-of-range
    value are named."""
    config = build(RevisitConfig, {"min_region_m2": 4.0}, "b1.toml", "revisit")
    assert config.min_region_m2 == 4.0 and config.cell_m == 0.5 and config.enabled
    with pytest.raises(ConfigError, match=r"^b1.toml: revisit.cell: unknown key$"):
        build(RevisitConfig, {"cell": 1.0}, "b1.toml", "revisit")
    with pytest.raises(ConfigError, match=r"^b1.toml: revisit.echo_min_hits: must be >= 1, got 0$"):
        build(RevisitConfig, {"echo_min_hits": 0}, "b1.toml", "revisit")


def test_bad_geometry_is_named() -> None:
    """GIVEN a non-positive swath or a NaN pose THEN ValueError names it."""
    cmap = CoverMap.for_area(AREA)
    bad = Geometry(1.0, 2.0, 0.0, 8.0, 90.0)
    with pytest.raises(ValueError, match=r"^swath_m: must be a finite number > 0, got 0.0$"):
        plan_revisits(cmap, (0.0, 0.0), bad)
    with pytest.raises(ValueError, match=r"^pose: must be finite"):
        plan_revisits(cmap, (math.nan, 0.0), GEOMETRY)


@pytest.mark.parametrize("heading_deg", [30.0, 135.0])
def test_passes_follow_slanted_main_lanes_and_cover_the_hole(heading_deg: float) -> None:
    """GIVEN main lanes at 30 or 135 deg WHEN a hole is revisited THEN every pass runs along
    that heading (either way) and flying them leaves no region worth a revisit."""
    cmap = CoverMap.for_area(AREA)
    lanes(cmap, {20.0: (40.0, 70.0), 28.0: (40.0, 70.0)})
    geometry = Geometry(1.0, 2.0, W, 8.0, heading_deg)
    plan = plan_revisits(cmap, (0.0, 0.0), geometry)
    starts = [wp for wp in plan.waypoints if wp.kind == LANE_START]
    ends = [wp for wp in plan.waypoints if wp.kind == LANE_END]
    assert starts
    ux, uy = math.sin(math.radians(heading_deg)), math.cos(math.radians(heading_deg))
    for s, e in zip(starts, ends, strict=True):
        dx, dy = e.x_m - s.x_m, e.y_m - s.y_m
        assert abs(dx * uy - dy * ux) < 1e-6 * max(1.0, math.hypot(dx, dy))
    fly(cmap, (0.0, 0.0), plan.waypoints)
    assert cmap.uncovered_regions(RevisitConfig().min_region_m2) == []


def test_regions_ahead_are_left_to_the_plan() -> None:
    """GIVEN the lanes flown up to y = 28 with a hole among them, the rest of the area still to
    fly WHEN planned with a waypoint of the remaining plan as 'ahead' THEN only the hole is
    revisited; without it the unflown half is planned too."""
    cmap = CoverMap.for_area(AREA)
    for k in range(4):
        y = 4.0 + 8.0 * k
        if y == 12.0:
            cmap.mark_swept(0.0, y, 40.0, y, W)
            cmap.mark_swept(70.0, y, 100.0, y, W)
        else:
            cmap.mark_swept(0.0, y, 100.0, y, W)
    plan = plan_revisits(cmap, (100.0, 28.0), GEOMETRY, ahead=[(0.0, 36.0), (100.0, 36.0)])
    assert len(plan.regions) == 1
    x0, y0, x1, y1 = plan.regions[0].bbox
    assert 40.0 <= x0 < x1 <= 70.0 and 9.0 <= y0 < y1 <= 15.0
    everything = plan_revisits(cmap, (100.0, 28.0), GEOMETRY)
    assert max(r.area_m2 for r in everything.regions) > 1000.0


def test_pings_tell_open_water_from_an_obstacles_inside() -> None:
    """GIVEN a hole crossed by pings and a rock seen all round WHEN the regions are listed THEN
    the hole has free area and the rock's inside, enclosed, has none."""
    cmap = CoverMap.for_area(AREA)
    lanes(cmap, {28.0: (30.0, 95.0)})
    rock(cmap, 80.0, 28.0, 4.0)
    for y in (26.0, 28.0, 30.0):
        cmap.mark_free_ray(30.0, y, 60.0, y)
    regions = cmap.uncovered_regions(1.0, 2)
    hole = next(r for r in regions if r.bbox[0] < 60.0)
    inside = next(r for r in regions if r.bbox[0] > 70.0)
    assert hole.free_m2 > 10.0 and inside.free_m2 == 0.0
    assert hole.holds(cmap.cell_of(45.0, 28.0)) and not hole.holds(cmap.cell_of(80.0, 28.0))
    plan = plan_revisits(cmap, (0.0, 0.0), GEOMETRY)
    assert [u.reason for u in plan.unreachable] == [ENCLOSED]
    assert plan.unreachable[0].region.free_m2 == 0.0


def test_without_goals_the_escape_leads_to_the_uncovered_region_nearest_the_way_out() -> None:
    """GIVEN the vehicle deep in a 5 m U-trap open to the west, a hole just east of the trap's
    closed end (27 m away as the crow flies) and one far west (46 m) WHEN asked for the way out
    with no goals THEN it backs out through the mouth and leads to the west hole, the nearer
    from the mouth, instead of round the trap to the east one."""
    cmap = CoverMap.for_area(AREA, fence_margin_m=2.0)
    lanes(cmap, {44.0: (70.0, 90.0), 12.0: (0.0, 30.0)})
    u_trap(cmap, 5.0)
    holes = cmap.uncovered_regions(10.0, 2)
    west = next(r for r in holes if r.point[0] < 40.0)
    east = next(r for r in holes if r.point[0] > 60.0)
    pose = (57.0, 30.0)
    assert math.dist(pose, east.point) < math.dist(pose, west.point)
    escape = find_escape(cmap, pose, GEOMETRY)
    assert escape is not None and escape.trapped
    assert escape.goal == west.point
    assert escape.waypoints[0].x_m < 40.0
    assert (escape.waypoints[-1].x_m, escape.waypoints[-1].y_m) == west.point


def test_pockets_beside_a_wall_no_strip_line_can_fly_get_spot_passes(monkeypatch) -> None:
    """GIVEN a 20 x 16 m hole (two strips, lines at y = 24 and 32, each free to slide only
    0.75 m to keep its whole strip in the swath) with a 12 m wall at y = 33 standing within
    r_rs of every line of the upper strip, the water pinged through WHEN planned and flown
    THEN nothing pinged is left uncovered: spot passes below and above the strip's band sweep
    the pockets on both sides of the wall, at r_rs from it. Without stage 2b those pockets
    are left over, reported narrow."""

    def hole() -> tuple[CoverMap, list[tuple[float, float]]]:
        cmap = CoverMap.for_area(AREA, fence_margin_m=2.0)
        lanes(cmap)
        for index in range(cmap.cols * cmap.rows):
            x, y = cmap.centre_of(index)
            if 40.0 <= x <= 60.0 and 20.0 <= y <= 36.0:
                cmap.covered[index] = 0
        echoes = wall(cmap, (44.0, 33.0), (56.0, 33.0))
        for k in range(65):
            y = 20.0 + 0.25 * k
            if abs(y - 33.0) > 0.3:
                cmap.mark_free_ray(40.0, y, 60.0, y)
        return cmap, echoes

    def left_pinged(cmap: CoverMap) -> float:
        return sum(r.free_m2 for r in cmap.uncovered_regions(1.0, 2))

    start = (0.0, 0.0)
    cmap, echoes = hole()
    plan = plan_revisits(cmap, start, GEOMETRY)
    assert path_clearance(start, plan.waypoints, echoes) >= ROUTE_CLEARANCE_M
    fly(cmap, start, plan.waypoints)
    assert left_pinged(cmap) < 1.0

    monkeypatch.setattr("controller_b1.revisit.MAX_SPOT_PASSES", 0)
    cmap, _ = hole()
    plan = plan_revisits(cmap, start, GEOMETRY)
    assert NARROW in [u.reason for u in plan.unreachable]
    fly(cmap, start, plan.waypoints)
    assert left_pinged(cmap) >= 10.0


def test_a_spot_pass_for_a_pocket_beside_a_stretchs_end_stays_on_the_stretch() -> None:
    """GIVEN a U-shaped obstacle 11 m deep opening east, whose inside (6 m wide, within r_rs
    of its walls) was pinged but never swept, and a hole west of it, planned from the
    north-east corner WHEN the spot passes sweep the pocket from the water east of its mouth
    THEN every pass starts and ends on a safe cell, so the routes between them lead round the
    obstacle: the path keeps the route clearance from every echo. (A pass cut to the pocket's
    cells, all beyond its stretch's end, once ended inside the mouth, where no route starts,
    and the plan flew straight across the obstacle to the hole.)"""
    cmap = CoverMap.for_area(AREA, fence_margin_m=2.0)
    lanes(cmap, {20.0: (18.0, 32.0)})
    for index in range(cmap.cols * cmap.rows):
        x, y = cmap.centre_of(index)
        if 38.0 <= x <= 49.0 and 14.5 <= y <= 20.5:
            cmap.covered[index] = 0
    echoes = wall(cmap, (38.0, 14.5), (49.0, 14.5))
    echoes += wall(cmap, (38.0, 20.5), (49.0, 20.5))
    echoes += wall(cmap, (38.0, 14.5), (38.0, 20.5))
    for k in range(21):
        y = 15.0 + 0.25 * k
        cmap.mark_free_ray(60.0, y, 38.4, y)
    start = (100.0, 60.0)
    config = RevisitConfig()
    plan = plan_revisits(cmap, start, GEOMETRY, config)
    clearance = GEOMETRY.clearance_m + config.route_margin_m - config.centre_slack_m
    safe = clearance_mask(
        cmap,
        clearance,
        config.echo_min_hits,
        fence_inset_m=config.route_margin_m,
        whole_cells=True,
        centres=True,
    )
    ends = [wp for wp in plan.waypoints if wp.kind != TRANSIT]
    assert ends and all(safe[cmap.cell_of(wp.x_m, wp.y_m)] for wp in ends)
    assert any(wp.x_m > 49.0 and 14.5 < wp.y_m < 20.5 for wp in ends)  # the pocket's pass
    assert any(wp.x_m < 32.0 for wp in ends)  # and the hole's
    assert path_clearance(start, plan.waypoints, echoes) >= ROUTE_CLEARANCE_M
