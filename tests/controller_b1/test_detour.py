"""Planned detours (controller_b1.detour): when a detour leads away from the target, B1 plans
a route on its own map round what it has confirmed, inside the fence."""

from __future__ import annotations

import itertools
import math
import random

import pytest

from controller_b1.covermap import CoverMap
from controller_b1.detour import Detour, DetourConfig
from controller_b1.gridpath import clearance_mask
from controller_b1.gridruns import Components
from controller_b1.revisit import cover_map

AREA = [(0.0, 0.0), (60.0, 0.0), (60.0, 40.0), (0.0, 40.0)]
R_RS = 3.0


def detour_map(
    centres: bool = False, blocks: bool = False, **config: float
) -> tuple[CoverMap, Detour]:
    cmap = cover_map(AREA, fence_margin_m=2.0, confirm_blocks=blocks)
    detour = Detour(cmap, R_RS, 2, DetourConfig(**config), centres=centres)  # type: ignore[arg-type]
    return cmap, detour


def confirm(cmap: CoverMap, detour: Detour, points: list[tuple[float, float]]) -> None:
    """Each point hit twice, as the coverage map and the detour hear it from the pings."""
    for x, y in points:
        for _ in range(2):
            cmap.mark_echo(x, y)
            detour.on_echo(x, y)


def wall(a: tuple[float, float], b: tuple[float, float]) -> list[tuple[float, float]]:
    n = max(1, math.ceil(math.dist(a, b) / 0.2))
    return [(a[0] + (b[0] - a[0]) * k / n, a[1] + (b[1] - a[1]) * k / n) for k in range(n + 1)]


def segment_point_distance(p, a, b) -> float:
    ex, ey = b[0] - a[0], b[1] - a[1]
    ll = ex * ex + ey * ey
    s = 0.0 if ll == 0 else max(0.0, min(1.0, ((p[0] - a[0]) * ex + (p[1] - a[1]) * ey) / ll))
    return math.hypot(p[0] - a[0] - s * ex, p[1] - a[1] - s * ey)


def test_a_confirmed_echo_clears_every_cell_within_r_rs_and_no_farther_than_a_cell() -> None:
    cmap, detour = detour_map()
    echo = (30.1, 20.1)
    confirm(cmap, detour, [echo])
    cleared_far, kept_near = 0.0, math.inf
    for index, safe in enumerate(detour.safe):
        centre = cmap.centre_of(index)
        d = math.dist(centre, echo)
        if not safe and d < 15.0:
            cleared_far = max(cleared_far, d)
        if safe:
            kept_near = min(kept_near, d)
    # Every cell centre within r_rs is unsafe; none beyond r_rs plus a cell's diagonal and a
    # half (the cell's square is dilated, not just the echo's point).
    assert kept_near >= R_RS
    assert cleared_far <= R_RS + 1.5 * cmap.cell_m * math.sqrt(2.0)


def test_a_single_echo_does_not_touch_the_safe_mask() -> None:
    cmap, detour = detour_map()
    before = bytes(detour.safe)
    cmap.mark_echo(30.0, 20.0)
    detour.on_echo(30.0, 20.0)
    assert bytes(detour.safe) == before


def test_while_the_vehicle_makes_headway_the_target_is_the_lane_target() -> None:
    cmap, detour = detour_map()
    confirm(cmap, detour, wall((30.0, 10.0), (30.0, 30.0)))
    goal = (40.0, 20.0)
    for k, x in enumerate((10.0, 12.0, 14.0, 16.0)):
        assert detour.target(float(k), (x, 20.0), goal) == goal
    assert not detour.engaged
    assert detour.plans == 0


def test_a_stalled_detour_is_planned_round_the_wall_at_r_rs() -> None:
    cmap, detour = detour_map(stall_m=4.0)
    echoes = wall((30.0, 8.0), (30.0, 36.0))
    confirm(cmap, detour, echoes)
    goal = (36.0, 20.0)
    assert detour.target(0.0, (24.0, 20.0), goal) == goal  # 12 m: the nearest so far
    # VFH+ led it 6 m farther away (18.4 m from the goal): the detour is planned.
    here = (24.0, 6.0)
    corner = detour.target(1.0, here, goal)
    assert detour.engaged and detour.routing
    assert corner != goal
    # The wall's near end is at y = 8: the route passes below it, not above (y = 36, 3 m from
    # the top fence band), and each leg keeps r_rs from every echo.
    assert corner[1] < 8.0
    route = [here, *detour._route]
    clearance = min(
        segment_point_distance(e, a, b) for a, b in itertools.pairwise(route) for e in echoes
    )
    assert clearance >= R_RS - 0.5 * cmap.cell_m  # the start attaches to its nearest safe cell
    assert route[-1] == goal


def test_a_passed_corner_gives_way_to_the_next() -> None:
    cmap, detour = detour_map(stall_m=4.0, passed_m=2.0)
    confirm(cmap, detour, wall((30.0, 8.0), (30.0, 36.0)))
    goal = (36.0, 20.0)
    detour.target(0.0, (24.0, 20.0), goal)
    first = detour.target(1.0, (24.0, 6.0), goal)
    nxt = detour.target(1.5, first, goal)
    assert nxt != first


def test_no_route_leaves_vfh_alone() -> None:
    cmap, detour = detour_map(stall_m=4.0)
    # The goal is boxed in: walls all round it.
    box = [(34.0, 16.0), (44.0, 16.0), (44.0, 26.0), (34.0, 26.0)]
    sides = zip(box, box[1:] + box[:1], strict=True)
    confirm(cmap, detour, [p for a, b in sides for p in wall(a, b)])
    goal = (39.0, 21.0)
    detour.target(0.0, (20.0, 21.0), goal)
    assert detour.target(1.0, (20.0, 4.0), goal) == goal
    # Engaged, but the target is the lane's own: B1 may move that target on.
    assert detour.engaged and not detour.routing and detour.plans == 1


def test_a_new_target_starts_afresh() -> None:
    cmap, detour = detour_map(stall_m=4.0, moved_target_m=3.0)
    confirm(cmap, detour, wall((30.0, 8.0), (30.0, 36.0)))
    detour.target(0.0, (24.0, 20.0), (36.0, 20.0))
    assert detour.target(1.0, (24.0, 6.0), (36.0, 20.0)) != (36.0, 20.0)
    # The next waypoint: what was learnt about the last target's distance no longer holds.
    assert detour.target(2.0, (24.0, 6.0), (36.0, 4.0)) == (36.0, 4.0)
    assert not detour.engaged


def test_a_route_is_planned_again_only_after_replan_s() -> None:
    cmap, detour = detour_map(stall_m=4.0, replan_s=3.0)
    confirm(cmap, detour, wall((30.0, 8.0), (30.0, 36.0)))
    goal = (36.0, 20.0)
    detour.target(0.0, (24.0, 20.0), goal)
    for t in (1.0, 1.5, 2.0, 3.9):
        detour.target(t, (24.0, 6.0), goal)
    assert detour.plans == 1
    detour.target(4.0, (24.0, 6.0), goal)
    assert detour.plans == 2


def circle(x: float, y: float, radius: float, arc_deg: float = 360.0) -> list[tuple[float, float]]:
    """Echoes every 2 deg round a circle, starting east, over ``arc_deg``."""
    return [
        (x + radius * math.cos(math.radians(a)), y + radius * math.sin(math.radians(a)))
        for a in range(0, int(arc_deg) + 1, 2)
    ]


def test_the_inside_of_a_rock_seen_all_round_is_a_pocket_and_open_water_is_not() -> None:
    """GIVEN a 5 m rock whose west half alone has echoed THEN its centre (2 m beyond r_rs of
    every echo) is not closed off; once the east half echoes too it is, while open water
    beside the rock and a point 1 m off its rim (the nearest safe water is outside) are not."""
    cmap, detour = detour_map()
    here = (10.0, 10.0)
    confirm(cmap, detour, circle(30.0, 20.0, 5.0, 360.0)[45:136])  # 90-270 deg: the west half
    assert not detour.enclosed(here, (30.0, 20.0))
    confirm(cmap, detour, circle(30.0, 20.0, 5.0))
    assert detour.enclosed(here, (30.0, 20.0))
    assert not detour.enclosed(here, (30.0, 10.0))
    assert not detour.enclosed(here, (30.0, 26.0))


def test_a_refuted_echo_gives_its_disk_back_less_the_disks_of_echoes_still_confirmed() -> None:
    """GIVEN two confirmed echoes 2 m apart WHEN pings crossing the first refute it
    (CoverMap.refute_ray) THEN the safe mask is exactly that of a map where only the second was
    ever confirmed; refuting the second too gives back the untouched mask."""
    cmap, detour = detour_map()
    first, second = (30.1, 20.1), (32.1, 20.1)
    confirm(cmap, detour, [first, second])
    only_second_map, only_second = detour_map()
    confirm(only_second_map, only_second, [second])
    untouched = detour_map()[1].safe
    assert detour.safe != only_second.safe
    for _ in range(2):  # north through the first echo's cell, with an echo 8 m beyond
        detour.on_refuted(cmap.refute_ray(30.1, 15.0, 0.0, 1.0, 6.0))
    assert cmap.echo_hits.get(cmap.cell_of(*first)) is None
    assert detour.safe == only_second.safe
    for _ in range(2):
        detour.on_refuted(cmap.refute_ray(32.1, 15.0, 0.0, 1.0, 6.0))
    assert detour.safe == untouched


@pytest.mark.parametrize("blocks", [True, False])
def test_with_centres_the_mask_is_always_the_revisit_plans_own(blocks: bool) -> None:
    """GIVEN an exact ray's rule (``centres``: r_rs kept at the cells' centres from each echo's
    exact position), with echoes confirmed by 3 x 3 blocks (the echo memory's rule) or by
    their own cell WHEN echoes come one by one (cells heard once, confirmed, given new
    positions, overflowing to their whole square) and pings refute some THEN after every step
    the incremental mask is exactly the one a revisit plan builds from the whole map
    (gridpath.clearance_mask with the same rules)."""
    cmap, detour = detour_map(centres=True, blocks=blocks)
    rng = random.Random(7)
    points = [(rng.uniform(20.0, 40.0), rng.uniform(12.0, 28.0)) for _ in range(40)]
    # A cell hit at five places: past POINTS_PER_CELL its whole square counts.
    corners = [(30.02, 20.02), (30.48, 20.02), (30.02, 20.48), (30.48, 20.48), (30.25, 20.25)]
    points += corners * 2
    for step in range(300):
        if step % 7 == 6:
            x = rng.uniform(20.0, 40.0)
            detour.on_refuted(cmap.refute_ray(x, 5.0, 0.0, 1.0, 30.0))
        else:
            x, y = points[step % len(points)]
            cmap.mark_echo(x, y)
            detour.on_echo(x, y)
        whole = clearance_mask(cmap, R_RS, 2, whole_cells=True, centres=True)
        assert detour.safe == whole, f"step {step}"
    assert len(cmap.echo_cells(2)) >= 10
    assert not cmap.echo_points.get(cmap.cell_of(30.25, 20.25))


def test_with_centres_a_passage_the_revisits_route_through_is_not_a_pocket() -> None:
    """GIVEN an 18 m room walled all round but for a 6.6 m doorway (r_rs = 3 m: 0.6 m to
    spare) THEN with the revisits' rule (centres) its middle is not a pocket, and the revisit
    plan's own mask joins it to the vehicle; with whole cell squares the doorway is shut and
    the middle is called enclosed. With the doorway walled too it is a pocket either way."""
    room = (
        wall((20.0, 10.0), (38.0, 10.0))
        + wall((20.0, 28.0), (38.0, 28.0))
        + wall((38.0, 10.0), (38.0, 28.0))
        + wall((20.0, 10.0), (20.0, 16.2))
        + wall((20.0, 22.8), (20.0, 28.0))
    )
    here, middle = (8.0, 19.0), (29.0, 19.0)
    for centres, shut in ((True, False), (False, True)):
        cmap, detour = detour_map(centres=centres)
        confirm(cmap, detour, room)
        assert detour.enclosed(here, middle) is shut
    cmap, detour = detour_map(centres=True)
    confirm(cmap, detour, room)
    parts = Components(detour.safe, cmap.rows, cmap.cols)
    labels = {parts.label_at(*divmod(cmap.cell_of(*p), cmap.cols)) for p in (here, middle)}
    assert len(labels) == 1 and labels != {-1}
    confirm(cmap, detour, wall((20.0, 16.2), (20.0, 22.8)))
    assert detour.enclosed(here, middle)
