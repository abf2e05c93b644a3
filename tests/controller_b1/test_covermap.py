"""controller_b1.covermap: the swath stamped cell for cell against the distance rule, holes found
with their area, echoes and free rays, the grid's size bound, and the run labelling against a
cell flood."""

from __future__ import annotations

import itertools
import math
import random
from collections import deque
from collections.abc import Callable

import pytest

from controller_b1.covermap import BLOCK_CELLS, CoverMap
from controller_b1.echoes import EchoMap
from controller_b1.gridruns import Components
from controller_b1.planar import segment_distance

AREA = [(0.0, 0.0), (100.0, 0.0), (100.0, 60.0), (0.0, 60.0)]
W = 5.0


def brute_swept(cmap: CoverMap, segments: list[tuple[float, float, float, float]]) -> set[int]:
    """Cells whose centre lies within W of any segment, by the distance rule cell by cell."""
    out = set()
    for index in range(cmap.cols * cmap.rows):
        x, y = cmap.centre_of(index)
        if any(segment_distance(x, y, seg) <= W for seg in segments):
            out.add(index)
    return out


def covered_set(cmap: CoverMap) -> set[int]:
    return {i for i, v in enumerate(cmap.covered) if v}


def test_a_lane_marks_exactly_the_cells_within_the_swath() -> None:
    """GIVEN a straight lane WHEN swept with w = 5 m THEN the cells covered are exactly those whose
    centre is within w of it, and their area is the capsule's within one cell row."""
    cmap = CoverMap.for_area(AREA)
    cmap.mark_swept(10.0, 30.0, 90.0, 30.0, W)
    assert covered_set(cmap) == brute_swept(cmap, [(10.0, 30.0, 90.0, 30.0)])
    area = len(covered_set(cmap)) * cmap.cell_m**2
    capsule = 80.0 * 2 * W + math.pi * W * W
    perimeter = 2 * 80.0 + 2 * math.pi * W
    assert abs(area - capsule) <= perimeter * cmap.cell_m


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_slanted_segments_match_the_distance_rule(seed: int) -> None:
    """GIVEN random segments at any angle (some of zero length, some past the grid's edge) WHEN
    swept THEN the covered cells are exactly the distance rule's."""
    rng = random.Random(seed)
    cmap = CoverMap.for_area(AREA, cell_m=1.0)
    segments = []
    for _ in range(12):
        x0, y0 = rng.uniform(-10, 110), rng.uniform(-10, 70)
        if rng.random() < 0.2:
            x1, y1 = x0, y0
        else:
            x1, y1 = x0 + rng.uniform(-30, 30), y0 + rng.uniform(-30, 30)
        segments.append((x0, y0, x1, y1))
        cmap.mark_swept(x0, y0, x1, y1, W)
    assert covered_set(cmap) == brute_swept(cmap, segments), f"seed {seed}"


def test_mark_track_covers_what_the_whole_polyline_covers() -> None:
    """GIVEN a track fed point by point at 10 Hz and 0.8 m/s WHEN stamped with mark_track THEN
    it covers what sweeping the polyline of its stamped points covers, and stamps only every few
    steps."""
    cmap = CoverMap.for_area(AREA)
    points = [(5.0 + 0.08 * k, 20.0 + 5.0 * math.sin(0.01 * k)) for k in range(800)]
    stamped = [points[0]]
    stamps = 0
    for x, y in points:
        if cmap.mark_track(x, y, W):
            stamped.append((x, y))
            stamps += 1
    assert stamps < len(points) / 2
    ref = CoverMap.for_area(AREA)
    for (ax, ay), (bx, by) in itertools.pairwise(stamped):
        ref.mark_swept(ax, ay, bx, by, W)
    assert cmap.covered == ref.covered
    assert math.dist(stamped[-1], points[-1]) < 0.5 * cmap.cell_m


def lanes_with_a_gap(cmap: CoverMap) -> None:
    """Lanes 8 m apart along x; the one at y = 28 is flown only up to x = 30 and from x = 60."""
    for k in range(8):
        y = 4.0 + 8.0 * k
        if y == 28.0:
            cmap.mark_swept(0.0, y, 30.0, y, W)
            cmap.mark_swept(60.0, y, 100.0, y, W)
        else:
            cmap.mark_swept(0.0, y, 100.0, y, W)


def test_a_hole_left_between_lanes_is_found_with_its_area() -> None:
    """GIVEN full lanes but one broken between x = 30 and 60 WHEN the regions are asked for THEN
    one region is found, its area the analytic hole's (the strip between the neighbours' swaths
    less the two lane ends' discs) within half a cell along its outline."""
    cmap = CoverMap.for_area(AREA)
    lanes_with_a_gap(cmap)
    regions = cmap.uncovered_regions(min_area_m2=1.0)
    assert len(regions) == 1
    hole = regions[0]
    half = 3.0  # the strip between y = 25 and y = 31
    cap = 2 * (0.5 * half * math.sqrt(W * W - half * half) + 0.5 * W * W * math.asin(half / W))
    expected = 30.0 * 2 * half - 2 * cap
    perimeter = 2 * 30.0 + 4 * half
    assert abs(hole.area_m2 - expected) <= 0.5 * perimeter * cmap.cell_m
    assert hole.cell_count * cmap.cell_m**2 == pytest.approx(hole.area_m2)
    x, y = hole.point
    assert 30.0 < x < 60.0 and 25.0 < y < 31.0
    assert not cmap.covered[cmap.cell_of(x, y)]
    x0, y0, x1, y1 = hole.bbox
    assert 30.0 <= x0 < x1 <= 60.0 and 25.0 <= y0 < y1 <= 31.0
    assert cmap.covered_fraction() == pytest.approx(1.0 - hole.area_m2 / 6000.0)


def test_regions_below_the_minimum_and_echo_cells_are_left_out() -> None:
    """GIVEN the hole WHEN the minimum exceeds its area THEN no region; WHEN confirmed echoes
    split it THEN its cells with echoes are not part of any region."""
    cmap = CoverMap.for_area(AREA)
    lanes_with_a_gap(cmap)
    area = cmap.uncovered_regions(1.0)[0].area_m2
    assert cmap.uncovered_regions(area + 0.01) == []
    for y in (25.25, 25.75, 26.25, 26.75, 27.25, 27.75, 28.25, 28.75, 29.25, 29.75, 30.25, 30.75):
        cmap.mark_echo(45.1, y)
    assert len(cmap.uncovered_regions(1.0, min_hits=2)) == 1
    split = cmap.uncovered_regions(1.0, min_hits=1)
    assert len(split) == 2
    echo = cmap.cell_of(45.1, 28.25)
    assert all(echo not in set(r.cells()) for r in split)


def test_echo_hits_count_per_cell_and_off_grid_echoes_are_dropped() -> None:
    """GIVEN echoes WHEN marked THEN each cell counts its hits and keeps distinct positions;
    one off the grid returns 0."""
    cmap = CoverMap.for_area(AREA)
    assert cmap.mark_echo(20.1, 20.1) == 1
    assert cmap.mark_echo(20.12, 20.1) == 2
    assert cmap.mark_echo(20.4, 20.4) == 3
    index = cmap.cell_of(20.1, 20.1)
    assert cmap.echo_points[index] == [(20.1, 20.1), (20.4, 20.4)]
    assert cmap.mark_echo(500.0, 20.0) == 0
    assert cmap.echo_cells(3) == [index]
    assert cmap.echo_cells(4) == []


def test_a_free_ray_marks_the_cells_it_passed_but_not_its_echo() -> None:
    """GIVEN a ping from (10, 10) with its echo at (20, 10) WHEN marked free THEN the cells
    between are known free and the echo's cell is not."""
    cmap = CoverMap.for_area(AREA)
    cmap.mark_free_ray(10.0, 10.0, 20.0, 10.0)
    for x in (10.1, 12.0, 15.0, 19.6):
        assert cmap.free[cmap.cell_of(x, 10.0)]
    assert not cmap.free[cmap.cell_of(20.0, 10.0)]
    assert not cmap.free[cmap.cell_of(15.0, 11.0)]


def _pings(cmap: CoverMap, x: float, y: float, bearings: list[float], reach: float) -> None:
    for bearing in bearings:
        ux, uy = math.sin(math.radians(bearing)), math.cos(math.radians(bearing))
        cmap.mark_free_ray(x, y, x + reach * ux, y + reach * uy)


def test_the_corridor_ahead_is_unseen_until_the_beam_has_crossed_it() -> None:
    """GIVEN a vehicle at (50, 20) heading north WHEN nothing has been pinged THEN its corridor
    (3 to 6 m ahead, 1.5 m either side) is unseen from 3 m; after pings every 2 deg over +-30 deg
    it is seen; on a course 20 deg to the right, which that weave of +-9 deg never looked along,
    the corridor is unseen from 3 m; and an echo inside a corridor hands it to the avoidance."""
    cmap = CoverMap.for_area(AREA)
    assert cmap.unseen_ahead(50.0, 20.0, 0.0, 3.0, 6.0, 1.5) == pytest.approx(3.0)
    _pings(cmap, 50.0, 20.0, [2.0 * k for k in range(-15, 16)], 15.0)
    assert cmap.unseen_ahead(50.0, 20.0, 0.0, 3.0, 6.0, 1.5) is None
    weave = CoverMap.for_area(AREA)
    _pings(weave, 50.0, 20.0, [3.0 * k for k in range(-3, 4)], 15.0)
    assert weave.unseen_ahead(50.0, 20.0, 0.0, 6.0, 6.0, 0.5) is None
    assert weave.unseen_ahead(50.0, 20.0, 20.0, 3.0, 6.0, 1.5) == pytest.approx(3.0)
    ahead = math.radians(20.0)
    weave.mark_echo(50.0 + 4.0 * math.sin(ahead), 20.0 + 4.0 * math.cos(ahead))
    assert weave.unseen_ahead(50.0, 20.0, 20.0, 3.0, 6.0, 1.5) is None


def test_an_echo_nothing_confirms_in_the_corridor_calls_a_look_a_confirmed_one_does_not() -> None:
    """GIVEN the corridor along north from (50, 20) (3 to 6 m ahead, 1.5 m either side) seen
    over +-30 deg, and one echo heard once 4 m ahead, 1.2 m to the right WHEN the caller's rule
    says it is not confirmed THEN the corridor needs a look from where the echo lies, as wide as
    the echo's angle off the course (such echoes alone stood for a C's thin arm, and the
    avoidance, which acts on confirmed echoes only, passed the arm 0.08 m away); when the rule
    confirms it, or without a rule, the corridor is the avoidance's (None)."""
    cmap = CoverMap.for_area(AREA)
    _pings(cmap, 50.0, 20.0, [2.0 * k for k in range(-15, 16)], 15.0)
    cmap.mark_echo(51.2, 24.0)
    echo_cell = cmap.cell_of(51.2, 24.0)
    asked: list[int] = []

    def unconfirmed(index: int) -> bool:
        asked.append(index)
        return False

    assert cmap.unseen_in_corridor(50.0, 20.0, 0.0, 3.0, 6.0, 1.5) is None
    found = cmap.unseen_in_corridor(50.0, 20.0, 0.0, 3.0, 6.0, 1.5, unconfirmed)
    assert found is not None and asked and set(asked) == {echo_cell}
    nearest, widest = found
    # The echo's cell (0.5 m) holds the samples that call the look.
    assert 3.5 <= nearest <= 4.0
    assert math.degrees(math.atan2(1.0, 4.5)) <= widest <= math.degrees(math.atan2(1.5, 3.5))
    assert cmap.unseen_in_corridor(50.0, 20.0, 0.0, 3.0, 6.0, 1.5, lambda index: True) is None
    assert cmap.unseen_ahead(50.0, 20.0, 0.0, 3.0, 6.0, 1.5, unconfirmed) == nearest


def test_the_corridor_beside_the_hull_reports_how_wide_a_look_must_be() -> None:
    """GIVEN a vehicle at (50, 20) that has pinged every 2 deg over +-30 deg round north WHEN
    its corridor from 1 m ahead (2 m either side) is asked THEN the unseen cells nearest to the
    hull lie 1 m ahead and 63 deg off the course (atan2(2, 1)), which is how wide the look must
    be; a look of +-75 deg leaves nothing unseen; and the cruising corridor from 3 m has nothing
    unseen from the start."""
    cmap = CoverMap.for_area(AREA)
    _pings(cmap, 50.0, 20.0, [2.0 * k for k in range(-15, 16)], 15.0)
    assert cmap.unseen_in_corridor(50.0, 20.0, 0.0, 3.0, 6.0, 1.0) is None
    found = cmap.unseen_in_corridor(50.0, 20.0, 0.0, 1.0, 6.0, 2.0)
    assert found is not None
    assert found[0] == pytest.approx(1.0)
    assert found[1] == pytest.approx(math.degrees(math.atan2(2.0, 1.0)))
    assert cmap.unseen_ahead(50.0, 20.0, 0.0, 1.0, 6.0, 2.0) == pytest.approx(1.0)
    _pings(cmap, 50.0, 20.0, [1.0 * k for k in range(-75, 76)], 15.0)
    assert cmap.unseen_in_corridor(50.0, 20.0, 0.0, 1.0, 6.0, 2.0) is None


def test_the_grid_is_bounded_for_any_area() -> None:
    """GIVEN a 300 x 200 m area THEN 0.5 m cells, two bytes each; GIVEN 1 km x 1 km THEN the cell
    grows so that the grid keeps within max_cells."""
    small = CoverMap.for_area([(0, 0), (300, 0), (300, 200), (0, 200)])
    assert small.cell_m == 0.5 and (small.cols, small.rows) == (620, 420)
    assert small.memory_bytes() == 2 * 620 * 420
    big = CoverMap.for_area([(0, 0), (1000, 0), (1000, 1000), (0, 1000)])
    assert big.cols * big.rows <= 1_000_000 and big.cell_m == pytest.approx(1.01)
    assert big.memory_bytes() <= 2_000_000


def test_fence_cells_reach_the_margin_past_the_area() -> None:
    """GIVEN a 2 m fence margin THEN cells 1.5 m outside the area are in the fence and 2.6 m
    outside are not; the area's own cells are."""
    cmap = CoverMap.for_area(AREA, fence_margin_m=2.0)
    mask = cmap.mask_of_runs(cmap.fence_runs)
    assert mask[cmap.cell_of(50.0, -1.4)] and mask[cmap.cell_of(101.4, 30.0)]
    assert not mask[cmap.cell_of(50.0, -2.6)] and not mask[cmap.cell_of(-2.6, -2.6)]
    assert mask[cmap.cell_of(50.0, 30.0)] and cmap.in_area(cmap.cell_of(50.0, 30.0))
    assert not cmap.in_area(cmap.cell_of(50.0, -1.4))


def test_the_fence_drawn_nearer_the_area_for_routes() -> None:
    """GIVEN a 2 m fence margin WHEN drawn 1 m nearer the area THEN 0.4 m outside the area is
    in it and 1.4 m is not; drawn 3 m nearer THEN it is the area itself, never less."""
    cmap = CoverMap.for_area(AREA, fence_margin_m=2.0)
    assert cmap.fence_runs_within(0.0) is cmap.fence_runs
    mask = cmap.mask_of_runs(cmap.fence_runs_within(1.0))
    assert mask[cmap.cell_of(50.0, -0.4)] and not mask[cmap.cell_of(50.0, -1.4)]
    assert mask[cmap.cell_of(101.4 - 1.0, 30.0)] and not mask[cmap.cell_of(101.4, 30.0)]
    inside = cmap.mask_of_runs(cmap.fence_runs_within(3.0))
    assert inside == cmap.mask_of_runs(cmap.area_runs)


def test_route_cells_lie_wholly_inside_the_fence_of_a_notched_area() -> None:
    """GIVEN an L-shaped area with a 2 m fence WHEN routes take their cells THEN every corner of
    every route cell lies within 2 m of the area (a line through the cells never leaves the
    fence), while some cell of the plain fence runs has a corner beyond it; cells 1.5 m out, on
    a straight edge, are still route cells."""
    area = [(0.0, 0.0), (60.0, 0.0), (60.0, 20.0), (20.0, 20.0), (20.0, 50.0), (0.0, 50.0)]
    cmap = CoverMap.for_area(area, fence_margin_m=2.0)

    def beyond(runs: list[list[tuple[int, int]]]) -> float:
        worst, c = 0.0, cmap.cell_m
        for row, row_runs in enumerate(runs):
            for start, end in row_runs:
                for col in range(start, end):
                    x, y = cmap.x0_m + col * c, cmap.y0_m + row * c
                    for px, py in ((x, y), (x + c, y), (x, y + c), (x + c, y + c)):
                        worst = max(worst, _outside_m(area, px, py))
        return worst

    assert beyond(cmap.fence_runs) > 2.2
    assert beyond(cmap.route_fence_runs(0.0)) <= 2.0
    mask = cmap.mask_of_runs(cmap.route_fence_runs(0.0))
    assert mask[cmap.cell_of(30.0, -1.4)] and not mask[cmap.cell_of(30.0, -1.9)]


def _outside_m(area: list[tuple[float, float]], x: float, y: float) -> float:
    """How far (x, y) lies outside the polygon ``area`` (0 inside), by its edges."""
    inside = False
    n = len(area)
    for k in range(n):
        (ax, ay), (bx, by) = area[k], area[(k + 1) % n]
        if (ay > y) != (by > y) and x < ax + (y - ay) * (bx - ax) / (by - ay):
            inside = not inside
    if inside:
        return 0.0
    return min(segment_distance(x, y, (*area[k], *area[(k + 1) % n])) for k in range(n))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"area_points": [(0, 0), (1, 1)]}, "area_points: need at least 3 finite points"),
        ({"cell_m": 0.0}, "cell_m: must be a finite number > 0, got 0.0"),
        ({"margin_m": -1.0}, "margin_m: must be a finite number >= 0, got -1.0"),
        ({"fence_margin_m": 9.0}, "fence_margin_m: must be in [0, margin_m], got 9.0"),
        ({"max_cells": 0}, "max_cells: must be >= 1, got 0"),
    ],
)
def test_bad_map_arguments_are_named(kwargs: dict, message: str) -> None:
    """GIVEN a bad argument THEN ValueError names it."""
    args = {"area_points": AREA, **kwargs}
    with pytest.raises(ValueError) as info:
        CoverMap.for_area(**args)
    assert str(info.value).startswith(message)


def flood_components(mask: bytearray, rows: int, cols: int) -> list[set[int]]:
    """Reference: 4-connected components by a cell-by-cell breadth-first flood."""
    seen = set()
    out = []
    for start in range(rows * cols):
        if not mask[start] or start in seen:
            continue
        part = {start}
        queue = deque([start])
        seen.add(start)
        while queue:
            cell = queue.popleft()
            i, j = divmod(cell, cols)
            for ni, nj in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
                nb = ni * cols + nj
                if 0 <= ni < rows and 0 <= nj < cols and mask[nb] and nb not in seen:
                    seen.add(nb)
                    part.add(nb)
                    queue.append(nb)
        out.append(part)
    return out


@pytest.mark.parametrize("seed", [4, 5, 6])
def test_run_labels_match_a_cell_flood(seed: int) -> None:
    """GIVEN random masks (sparse to dense) WHEN labelled run by run THEN the components are
    exactly the flood's, and label_at agrees with membership."""
    rng = random.Random(seed)
    rows, cols = 37, 53
    for density in (0.3, 0.55, 0.8):
        mask = bytearray(1 if rng.random() < density else 0 for _ in range(rows * cols))
        comps = Components(mask, rows, cols)
        got = sorted(
            sorted(r * cols + c for r, s, e in runs for c in range(s, e))
            for runs in comps.groups().values()
        )
        want = sorted(sorted(part) for part in flood_components(mask, rows, cols))
        assert got == want, f"seed {seed} density {density}"
        for cell in range(rows * cols):
            assert (comps.label_at(*divmod(cell, cols)) >= 0) == bool(mask[cell])


def test_a_cones_axis_forgets_the_echo_positions_it_passed_short_of_its_return() -> None:
    """GIVEN echoes placed twice each at (20, 23), 1 m into the water in front of a wall at
    y = 24, and at (20.4, 24) and (21.5, 24) on the wall, WHEN a cone's axis due north from
    (20, 15) passes (20, 23) and returns from the wall at 9 m THEN the water echo's cell is
    forgotten whole (its only position lay 0 m off the axis, 8 m along, short of 9 - 0.5 m),
    while the wall's two stay: one is beyond the clearing's end, and the other lies 1.5 m off
    the axis, in a cell the axis never crossed."""
    cmap = CoverMap.for_area(AREA)
    for p in ((20.0, 23.0), (20.4, 24.0), (21.5, 24.0)):
        cmap.mark_echo(*p)
        cmap.mark_echo(*p)
    water, wall, aside = (cmap.cell_of(*p) for p in ((20.0, 23.0), (20.4, 24.0), (21.5, 24.0)))
    crossed = cmap.mark_free_ray(20.0, 15.0, 20.0, 24.0)
    assert water in crossed and aside not in crossed
    changed = cmap.clear_points(20.0, 15.0, 0.0, 1.0, 8.5, math.tan(math.radians(2.5)), crossed)
    assert changed == [(water, 2)]
    assert water not in cmap.echo_hits and water not in cmap.echo_points
    assert cmap.echo_hits[wall] == 2 and cmap.echo_hits[aside] == 2


def test_clearing_keeps_the_positions_off_the_axis_and_counts_one_echo_off_per_position() -> None:
    """GIVEN a cell holding two positions, one on an axis and one 0.2 m off it, 4 m out, with
    three echoes in all WHEN the axis clears up to 8 m within 2.5 deg (0.17 m at 4 m) THEN the
    one on the axis goes, the other stays with the cell's count down by one; a second axis
    0.2 m off the first clears the second position and so the cell."""
    cmap = CoverMap.for_area(AREA)
    cmap.mark_echo(30.1, 14.1)
    cmap.mark_echo(30.1, 14.1)
    cmap.mark_echo(30.3, 14.1)
    cell = cmap.cell_of(30.1, 14.1)
    assert cmap.echo_hits[cell] == 3 and len(cmap.echo_points[cell]) == 2
    tan = math.tan(math.radians(2.5))
    crossed = cmap.mark_free_ray(30.1, 10.1, 30.1, 18.1)
    assert cmap.clear_points(30.1, 10.1, 0.0, 1.0, 8.0, tan, crossed) == [(cell, 3)]
    assert cmap.echo_points[cell] == [(30.3, 14.1)] and cmap.echo_hits[cell] == 2
    crossed = cmap.mark_free_ray(30.3, 10.1, 30.3, 18.1)
    assert cmap.clear_points(30.3, 10.1, 0.0, 1.0, 8.0, tan, crossed) == [(cell, 2)]
    assert cell not in cmap.echo_hits


@pytest.mark.parametrize("offset", [0.0, 0.3])
def test_with_blocks_an_echo_cell_is_confirmed_exactly_when_the_echo_memory_confirms_it(
    offset: float,
) -> None:
    """GIVEN the map with ``confirm_blocks`` (an area whose corner lies off the 0.5 m grid, or on
    it) and the mission's echo memory (EchoMap) WHEN both hear the same echoes, scattered and
    in pairs, and lose the same ones to refuting rays THEN after every step the map's confirmed
    cells are exactly those the memory confirms, single echoes alone in their block are not,
    and without ``confirm_blocks`` a cell needs two echoes of its own."""
    area = [(x + offset, y + offset) for x, y in AREA]
    cmap = CoverMap.for_area(area, confirm_blocks=True)
    assert cmap.x0_m % cmap.cell_m == 0.0 and cmap.y0_m % cmap.cell_m == 0.0
    memory = EchoMap(cmap.cell_m, 2)
    rng = random.Random(3)
    for step in range(400):
        if step % 5 == 4:
            x = rng.uniform(40.0, 60.0)
            cmap.refute_ray(x, 5.0, 0.0, 1.0, 40.0)
            memory.refute_ray(x, 5.0, 0.0, 1.0, 40.0)
        else:
            x, y = rng.uniform(40.0, 60.0), rng.uniform(20.0, 40.0)
            if step % 3 == 0:  # a second echo a cell or so away: a repeated return
                x, y = x + rng.uniform(-0.6, 0.6), y + rng.uniform(-0.6, 0.6)
            cmap.mark_echo(x, y)
            memory.add(x, y)
        mine = sorted(cmap.centre_of(i) for i in cmap.echo_cells(2))
        assert mine == [pytest.approx(c) for c in memory.confirmed_cells()], f"step {step}"
    alone = [
        i
        for i, hits in cmap.echo_hits.items()
        if hits == 1 and all(k == i or k not in cmap.echo_hits for k in cmap._block(i))
    ]
    assert alone and not any(cmap.confirmed(i, 2) for i in alone)
    assert len(cmap.echo_cells(2)) > len([h for h in cmap.echo_hits.values() if h >= 2])
    plain = CoverMap.for_area(area)
    for x, y in [(50.1, 30.1), (50.6, 30.1), (45.2, 25.2), (45.3, 25.3)]:
        plain.mark_echo(x, y)
    assert [plain.centre_of(i) for i in plain.echo_cells(2)] == [(45.25, 25.25)]


def _scan_every_sample(
    cmap: CoverMap,
    x_m: float,
    y_m: float,
    course_deg: float,
    near_m: float,
    far_m: float,
    half_width_m: float,
    confirmed: Callable[[int], bool] | None,
) -> tuple[float, float] | None:
    """The corridor rule, sample by sample with no shortcut: every half cell along the course,
    every half cell across it."""
    step = 0.5 * cmap.cell_m
    ux, uy = math.sin(math.radians(course_deg)), math.cos(math.radians(course_deg))
    reach = int(half_width_m / step)
    nearest, widest = None, 0.0
    d = near_m
    while d <= far_m + 1e-9:
        cx, cy = x_m + d * ux, y_m + d * uy
        for offset in [k * step for k in range(-reach, reach + 1)]:
            j = math.floor((cx + offset * uy - cmap.x0_m) / cmap.cell_m)
            i = math.floor((cy - offset * ux - cmap.y0_m) / cmap.cell_m)
            if not (0 <= i < cmap.rows and 0 <= j < cmap.cols):
                continue
            index = i * cmap.cols + j
            if index in cmap.echo_hits:
                if confirmed is None or confirmed(index):
                    return None
            elif cmap.free[index]:
                continue
            nearest = d if nearest is None else nearest
            widest = max(widest, math.degrees(math.atan2(abs(offset), d)))
        d += step
    return None if nearest is None else (nearest, widest)


def _unclear_by_block(cmap: CoverMap) -> bytearray:
    """Per block, the cells that are not known free or hold an echo, counted afresh."""
    counts = bytearray(len(cmap._unclear))
    for index in range(cmap.cols * cmap.rows):
        if not cmap.free[index] or index in cmap.echo_hits:
            i, j = divmod(index, cmap.cols)
            counts[(i // BLOCK_CELLS) * cmap._bcols + j // BLOCK_CELLS] += 1
    return counts


@pytest.mark.parametrize("seed", range(6))
def test_the_corridor_scan_skipping_clear_blocks_answers_as_every_sample_does(seed: int) -> None:
    """GIVEN a 30 x 20 m area swept by a few hundred random rays, with echoes placed, refuted
    and cleared by a cone WHEN corridors of every course, length and width are asked, anywhere
    on and off the grid, with a rule that confirms some echoes, none, or all THEN the map's
    answer is exactly the sample-by-sample one (it skips blocks with every cell clear, which it
    counts as the rays and echoes come), and its block counts equal a recount."""
    rng = random.Random(seed)
    area = [(0.0, 0.0), (30.0, 0.0), (30.0, 20.0), (0.0, 20.0)]
    cmap = CoverMap.for_area(area, cell_m=rng.choice([0.5, 0.3]), margin_m=2.0)
    rules: list[Callable[[int], bool] | None] = [None, lambda i: i % 3 == 0, lambda i: False]
    answered = 0
    for ray in range(400):
        x, y = rng.uniform(-2.0, 32.0), rng.uniform(-2.0, 22.0)
        bearing = math.radians(rng.uniform(0.0, 360.0))
        reach = rng.uniform(1.0, 15.0)
        ux, uy = math.sin(bearing), math.cos(bearing)
        crossed = cmap.mark_free_ray(x, y, x + reach * ux, y + reach * uy)
        if rng.random() < 0.3:
            cmap.mark_echo(x + reach * ux, y + reach * uy)
        if rng.random() < 0.2:
            cmap.refute_ray(x, y, ux, uy, reach)
        if rng.random() < 0.1:
            cmap.clear_points(x, y, ux, uy, reach, 0.1, crossed)
        if ray % 4:
            continue
        for _ in range(10):
            args = (
                rng.uniform(-3.0, 33.0),
                rng.uniform(-3.0, 23.0),
                rng.uniform(-360.0, 360.0),
                rng.uniform(0.5, 3.0),
                rng.uniform(0.0, 8.0),
                rng.uniform(0.0, 2.5),
                rng.choice(rules),
            )
            expected = _scan_every_sample(cmap, *args)
            assert cmap.unseen_in_corridor(*args) == expected, args
            answered += expected is not None
    assert cmap._unclear == _unclear_by_block(cmap)
    # Both answers came up often enough for the comparison to mean something.
    assert 100 < answered < 900
