"""The sounder's beam width in B2's certainty grid: an echo raises the cells of the beam's arc
(Moravec and Elfes' sonar model), a beam of width 0 the one cell where its ray ends (the
paper's), and B1's HELLO carries the width to B2."""

from __future__ import annotations

import dataclasses
import math

import msgpack
import numpy as np
import pytest

from avoider_b2 import Avoider
from avoider_b2.config import B2Config
from avoider_b2.grid import CertaintyGrid
from avoider_b2.service import B2Service
from protocol import Decide, Hello, Ranges, Welcome, decode_versioned, encode, float32_array

CELL_M = 0.5
X_M, Y_M = 0.25, 0.25  # the centre of world cell (0, 0)


def _cell(x_m: float, y_m: float) -> tuple[int, int]:
    return math.floor(x_m / CELL_M), math.floor(y_m / CELL_M)


def _raised(grid: CertaintyGrid) -> dict[tuple[int, int], int]:
    """Every non-zero world cell with its certainty."""
    return {
        (math.floor(x / CELL_M), math.floor(y / CELL_M)): value for x, y, value in grid.occupied()
    }


def _arc_cells(range_m: float, bearing_deg: float, width_deg: float) -> set[tuple[int, int]]:
    """The world cells of the arc at ``range_m`` across the beam, sampled a hundred times
    finer than a cell: what the grid's arc may raise, and no more."""
    samples = 20_000
    out = set()
    for k in range(samples + 1):
        theta = math.radians(bearing_deg - width_deg / 2 + width_deg * k / samples)
        x = X_M + range_m * math.sin(theta)
        y = Y_M + range_m * math.cos(theta)
        out.add((math.floor(x / CELL_M), math.floor(y / CELL_M)))
    return out


def _ping(grid: CertaintyGrid, bearing_deg: float, range_m: float, times: int = 1) -> int:
    bearings = np.full(times, bearing_deg, np.float32)
    return grid.fuse(X_M, Y_M, bearings, np.full(times, range_m, np.float32), 15.0)


def test_a_thin_beam_raises_only_the_cell_where_its_ray_ends() -> None:
    """GIVEN beam width 0 WHEN one echo comes back at 8 m due north THEN exactly one cell is
    raised, by one increment: world cell (0, 16), where the ray ends."""
    grid = CertaintyGrid(beam_width_deg=0.0)
    assert _ping(grid, 0.0, 8.0) == 1
    assert _raised(grid) == {(0, 16): 3}


def test_a_wide_beam_raises_every_cell_of_its_arc_once() -> None:
    """GIVEN a 20 deg beam WHEN one echo comes back at 8 m due north THEN the raised cells lie
    on the arc at 8 m from -10 to +10 deg (nothing else, nothing twice: each holds exactly one
    increment), they include both ends of the arc and the ray's own cell, and they are the
    arc's cells but for at most a corner or two it only grazes."""
    grid = CertaintyGrid(beam_width_deg=20.0)
    assert _ping(grid, 0.0, 8.0) == 1
    raised = _raised(grid)
    arc = _arc_cells(8.0, 0.0, 20.0)
    assert set(raised) <= arc
    assert set(raised.values()) == {3}
    ends = {
        (
            math.floor((X_M + 8.0 * math.sin(a)) / CELL_M),
            math.floor((Y_M + 8.0 * math.cos(a)) / CELL_M),
        )
        for a in (math.radians(-10.0), math.radians(10.0))
    }
    assert ends | {(0, 16)} <= set(raised)
    assert len(arc) - len(raised) <= 2
    assert len(raised) >= 6  # 8 m x 20 deg is 2.8 m of arc: six cells and more


def test_without_cone_clearing_a_wide_beam_clears_only_along_its_ray() -> None:
    """GIVEN a grid without cone clearing (its default) and a cell 3 m north-east at 10 deg
    holding two echoes WHEN a 20 deg beam due north echoes at 8 m THEN that cell, inside the
    beam's cone but off its ray, keeps its certainty: the beam lowers only the cells its ray
    crosses, as a thin beam does."""
    grid = CertaintyGrid(beam_width_deg=0.0)
    _ping(grid, 10.0, 3.0, times=2)
    ((cell, value),) = _raised(grid).items()
    wide = CertaintyGrid(beam_width_deg=20.0)
    _ping(wide, 10.0, 3.0, times=1)
    wide.certainty[:] = grid.certainty  # the same start, whatever the arc raised
    _ping(wide, 0.0, 8.0)
    assert _raised(wide)[cell] == value == 6


def _polar_cell(range_m: float, bearing_deg: float) -> tuple[int, int]:
    a = math.radians(bearing_deg)
    return _cell(X_M + range_m * math.sin(a), Y_M + range_m * math.cos(a))


def test_cone_clearing_lowers_the_cells_wholly_in_the_cone_before_the_echo() -> None:
    """GIVEN a grid with cone clearing 1.5 m short of the echo, and cells holding 9 (three
    echoes, nothing confirmed): 5 m out at 3 deg (wholly inside a 20 deg cone, off its axis),
    5 m out at 10 deg (the cone's edge cuts it), 7 m out at 6 deg (part of it beyond 6.5 m)
    and 5 m out at 20 deg (outside) WHEN one 20 deg beam due north echoes at 8 m THEN the
    first drops by exactly one decrement, to 8; the others keep 9: a cell the edge cuts may
    hold an obstacle beside the cone, and one within the tolerance may hold the echo."""
    grid = CertaintyGrid(beam_width_deg=20.0, cone_clear_tol_m=1.5)
    grid.recentre(X_M, Y_M)
    cells = [_polar_cell(*where) for where in ((5.0, 3.0), (5.0, 10.0), (7.0, 6.0), (5.0, 20.0))]
    assert cells == [(1, 10), (2, 10), (1, 14), (3, 9)]
    n = grid.cells
    for i, j in cells:
        grid.certainty[i % n, j % n] = 9
    _ping(grid, 0.0, 8.0)
    raised = _raised(grid)
    assert [raised[cell] for cell in cells] == [8, 9, 9, 9]


def test_cone_clearing_leaves_a_thin_beam_as_the_paper_has_it() -> None:
    """GIVEN the same random cells WHEN one thin beam (width 0) is fused with and without cone
    clearing THEN both grids are identical: the clearing is for a cone, a ray is one ray."""
    rng = np.random.default_rng(7)
    grids = [CertaintyGrid(cone_clear_tol_m=0.5), CertaintyGrid()]
    start = np.where(rng.random((128, 128)) < 0.3, rng.integers(0, 16, (128, 128)), 0)
    for grid in grids:
        grid.recentre(X_M, Y_M)
        grid.certainty[:] = start
        bearings = rng.uniform(0.0, 360.0, 40).astype(np.float32)
        ranges = rng.uniform(0.5, 16.0, 40).astype(np.float32)
        grid.fuse(X_M, Y_M, bearings, ranges, 15.0)
        rng = np.random.default_rng(7)
        rng.random((128, 128)), rng.integers(0, 16, (128, 128))
    assert np.array_equal(grids[0].certainty, grids[1].certainty)


def _corridor_cone_range(x_m: float, bearing_deg: float, half_deg: float) -> float:
    """The nearest return anywhere in a cone from (``x_m``, 0) between the walls y = -4.75 m
    and y = 6.25 m (a corridor 11 m wide, its east end at x = 20 m): each wall's nearest point
    in the cone is along the cone's direction nearest the wall's normal."""
    best = 16.0
    for k in range(-20, 21):
        a = math.radians(bearing_deg + half_deg * k / 20)
        dx, dy = math.sin(a), math.cos(a)
        for wall_y in (-4.75, 6.25):
            if dy * wall_y > 1e-9:
                t = wall_y / dy
                if x_m + t * dx <= 20.0 and t < best:
                    best = t
    return best


def _corridor_water(clearing: bool, depth_m: float) -> int:
    """Cells holding anything more than ``depth_m`` in front of either wall (x = -2-14 m) after
    Table 1's vehicle, under a 10 deg beam, pinged whole-circle fans at 5 deg (half the beam,
    as B1 pings its fans) from x = 0, 2, 4 and 6 m along the corridor's axis."""
    config = dataclasses.replace(
        B2Config(), grid=dataclasses.replace(B2Config().grid, cone_clearing=clearing)
    )
    hello = Hello(0, 0, "test-b1", 1.0, 2.0, 15.0, 360, 30.0, beam_width_deg=10.0)
    avoider = Avoider.from_hello(hello, config)
    bearings = [5.0 * k for k in range(72)]
    for seq, x_m in enumerate((0.0, 2.0, 4.0, 6.0)):
        ranges = [_corridor_cone_range(x_m, b, 5.0) for b in bearings]
        avoider.fuse(
            Ranges(seq + 1, 0, x_m, 0.0, 90.0, 15.0, float32_array(bearings), float32_array(ranges))
        )
    return sum(
        -4.75 + depth_m < y < 6.25 - depth_m and -2.0 <= x <= 14.0
        for x, y, _ in avoider.grid.occupied()
    )


def test_an_oblique_wall_s_arcs_fade_from_the_water_once_the_cone_is_cleared() -> None:
    """GIVEN sweeps along an 11 m corridor under a 10 deg beam, whose oblique pings raise
    their arcs up to metres in front of the walls WHEN the cells wholly inside each cone before
    its echo are cleared THEN at most one cell is left 1.5 m or more in front of a face (5 with
    the axis alone) and a third fewer 1 m or more (10 against 15): the water the vehicle's
    centre needs to pass 3 m (r_rs) from both faces stays open."""
    assert _corridor_water(True, 1.5) <= 1 and _corridor_water(False, 1.5) >= 4
    assert 3 * _corridor_water(True, 1.0) <= 2 * _corridor_water(False, 1.0)


def test_under_a_wide_beam_only_cells_an_axis_met_are_held_at_the_confirmed_level() -> None:
    """GIVEN a 20 deg beam and confirmed_certainty 6, two echoes at 8 m due north (the arc's
    cells, the ray's own cell (0, 16) among them, all reach 6; pings at one bearing say nothing
    of where in the beam the echo lies, so they are placed on the axis)
    WHEN beams at +-8 deg from 1 m to the south (another station, so no neighbours of the
    echoes), each echoing at 13 m, cross the arc's cells off the axis ten times
    THEN those cells fall below 6 towards 0 (free water the arc had put an obstacle in), while
    the cell the axis met keeps 6; with a thin beam the ray's cell is held as before."""
    grid = CertaintyGrid(beam_width_deg=20.0, confirmed_certainty=6)
    _ping(grid, 0.0, 8.0, times=2)
    raised = _raised(grid)
    assert raised[(0, 16)] == 6 and len(raised) >= 6 and set(raised.values()) == {6}
    for _ in range(10):
        for bearing in (-8.0, 8.0):
            bearings = np.full(1, bearing % 360.0, np.float32)
            grid.fuse(X_M, Y_M - 1.0, bearings, np.full(1, 13.0, np.float32), 15.0)
    after = _raised(grid)
    assert after.get((0, 16)) == 6
    crossed = [cell for cell in raised if cell != (0, 16) and after.get(cell, 0) < 6]
    assert len(crossed) >= 2
    thin = CertaintyGrid(beam_width_deg=0.0, confirmed_certainty=6)
    _ping(thin, 0.0, 8.0, times=2)
    for _ in range(10):
        _ping(thin, 0.0, 12.0)
    assert _raised(thin).get((0, 16)) == 6


def _placed_world_cells(grid: CertaintyGrid) -> set[tuple[int, int]]:
    assert grid.ox is not None and grid.oy is not None
    n = grid.cells
    return {
        (grid.ox + (int(a) - grid.ox) % n, grid.oy + (int(b) - grid.oy) % n)
        for a, b in np.argwhere(grid.placed)
    }


def test_b2_places_each_echo_in_the_cell_b1_places_it_in() -> None:
    """GIVEN 600 random pings under a 10 deg beam: fans at 5 deg steps with jumps between
    them, a station that moves 0.5 m now and then, a fifth without an echo, sent to B2 in
    messages of one to four pings
    THEN the cells B2 holds as the echoes' places are exactly those of B1's
    ``controller_b1.arcecho`` (the one rule, in numpy for B2 and the standard library for B1),
    and the rule moved at least a third of them off the axis."""
    from controller_b1.arcecho import ArcPlacer, FanPing

    rng = np.random.default_rng(13)
    max_range_m = 15.0
    grid = CertaintyGrid(beam_width_deg=10.0, confirmed_certainty=6)
    placer = ArcPlacer(10.0)
    b1_cells: set[tuple[int, int]] = set()
    axis_cells: set[tuple[int, int]] = set()
    x, y, bearing, t = 0.25, 0.25, 0.0, 0.0
    sent = 0
    while sent < 600:
        if rng.random() < 0.1:
            x, y = x + 0.5, y - 0.5  # another station
        count = int(rng.integers(1, 5))
        bearings, ranges = [], []
        for _ in range(count):
            bearing = (bearing + (5.0 if rng.random() < 0.85 else 40.0)) % 360.0
            no_echo = rng.random() < 0.2
            range_m = None if no_echo else float(np.float32(rng.uniform(3.0, 12.0)))
            bearings.append(bearing)
            ranges.append(max_range_m + 1.0 if range_m is None else range_m)
            t += 0.1
            ping = FanPing(t, x, y, bearing, range_m)
            for px, py in placer.push(ping):
                b1_cells.add(_cell(px, py))
            if range_m is not None:
                rad = math.radians(bearing)
                axis_cells.add(_cell(x + range_m * math.sin(rad), y + range_m * math.cos(rad)))
        grid.fuse(x, y, np.array(bearings, np.float32), np.array(ranges, np.float32), max_range_m)
        sent += count
    assert _placed_world_cells(grid) == b1_cells
    assert len(b1_cells - axis_cells) >= len(b1_cells) // 3


def test_a_wall_seen_obliquely_is_held_on_the_wall_not_in_the_water_before_it() -> None:
    """GIVEN a 10 deg beam, confirmed_certainty 6, and the wall y = 10.25 m seen twice by a fan
    at half-beam steps from 30 to 70 deg off its normal (cone ranges: the beam's edge nearest
    the normal returns), whose axes met their echoes up to 1.5 m into the water
    WHEN the vehicle then looks square on at the wall from every 0.5 m along x = 2-12 m, three
    times each, its beams crossing the water in front of it
    THEN no cell of that water is held at the confirmed level: the fan's echoes were held where
    they came from, on the wall's row, not on their axes (which the old axis rule held)."""
    grid = CertaintyGrid(beam_width_deg=10.0, confirmed_certainty=6)
    fan = np.arange(30.0, 75.0, 5.0)
    cone = 10.0 / np.cos(np.radians(np.maximum(0.0, fan - 5.0)))
    for _ in range(2):
        for bearing, range_m in zip(fan, cone, strict=True):
            _ping(grid, float(bearing), float(range_m))
    wall_row = _cell(0.0, 10.25)[1]
    rad = np.radians(fan)
    axes = {
        _cell(X_M + r * math.sin(a), Y_M + r * math.cos(a)) for a, r in zip(rad, cone, strict=True)
    }
    in_water = {(i, j) for i, j in axes if j < wall_row - 1 and 4 <= i <= 24}
    assert len(in_water) >= 2 and all(_raised(grid)[cell] >= 6 for cell in in_water)
    for _ in range(3):
        for k in range(21):
            x_m = 2.25 + 0.5 * k
            grid.fuse(x_m, Y_M, np.zeros(1, np.float32), np.full(1, 10.0, np.float32), 15.0)
    raised = _raised(grid)
    water = {cell: v for cell, v in raised.items() if cell[1] < wall_row - 1 and 4 <= cell[0] <= 24}
    assert all(v < 6 for v in water.values()), water
    assert all(raised.get(cell, 0) < 6 for cell in in_water)


def _blocked_after_two_echoes(width_deg: float) -> set[int]:
    """Blocked sectors (H^B) of a fresh session of Table 1's vehicle (r_rs = 3 m) after two
    echoes at 8 m due north, hovering at the origin, target straight ahead."""
    hello = Hello(0, 0, "test-b1", 1.0, 2.0, 15.0, 360, 30.0, beam_width_deg=width_deg)
    avoider = Avoider.from_hello(hello, B2Config())
    bearings, ranges = float32_array([0.0, 0.0]), float32_array([8.0, 8.0])
    avoider.fuse(Ranges(1, 0, X_M, Y_M, 0.0, 15.0, bearings, ranges))
    heading = avoider.decide(Decide(2, 0, X_M, Y_M, 0.0, X_M, 40.0, 0.0, True))
    assert heading.binary is not None
    return set(np.flatnonzero(np.frombuffer(heading.binary, np.uint8)).tolist())


def test_the_arc_blocks_a_sector_beside_the_ray_that_a_thin_beam_leaves_free() -> None:
    """GIVEN two echoes at 8 m due north (enough to block: one stray echo never does)
    WHEN the beam is 0 wide THEN the obstacle, enlarged by asin(3/8) = 22 deg, blocks north
    +-22 deg and sectors 28 and 332 are free; WHEN it is 20 wide THEN the echo lies anywhere
    on +-10 deg, so north +-32 deg is blocked, 28 and 332 included."""
    thin = _blocked_after_two_echoes(0.0)
    wide = _blocked_after_two_echoes(20.0)
    assert {0, 20, 340} <= thin and not {28, 332} & thin
    assert {0, 20, 28, 332, 340} <= wide
    assert thin < wide


@pytest.mark.parametrize(("width", "expected"), [(10.0, 10.0), (None, 0.0)])
def test_the_hello_brings_the_width_to_the_session(width: float | None, expected: float) -> None:
    """GIVEN B2's frame handler WHEN a v4 HELLO says 10 deg, or a v2 HELLO says nothing THEN the
    WELCOME, in the HELLO's own version, reports the width the session's grid uses: 10, and 0
    (one ray)."""
    service = B2Service(B2Config())
    hello = Hello(3, 0, "test-b1", 1.0, 2.0, 15.0, 360, 30.0, beam_width_deg=width or 0.0)
    frame = encode(hello)
    if width is None:
        raw = msgpack.unpackb(frame)
        raw["v"] = 2
        del raw["beam_width_deg"]
        frame = msgpack.packb(raw)
    reply = service.handle(b"b1", [frame], 0.0, 0)
    assert reply is not None
    version, welcome = decode_versioned(reply)
    assert version == (2 if width is None else 4)
    assert isinstance(welcome, Welcome) and welcome.params["beam_width_deg"] == expected
    session = service.sessions.get(b"b1", 0.0)
    assert session is not None and session.avoider.grid.beam_width_deg == expected
