"""Coverage metrics against analytic areas: F, swept, the two sides, path length, clearance."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from sim import metrics, report
from sim.world import CircleObstacle, PolygonObstacle, World

STRIP = ((0.0, 0.0), (60.0, 0.0), (60.0, 20.0), (0.0, 20.0))
RADIUS_M = 1.0
SWATH_M = 5.0
ERODED_STRIP_M2 = (60.0 - 2.0) * (20.0 - 2.0)


def box(x0: float, y0: float, x1: float, y1: float) -> PolygonObstacle:
    return PolygonObstacle(((x0, y0), (x1, y0), (x1, y1), (x0, y1)))


def test_straight_pass_over_an_open_strip() -> None:
    """GIVEN an empty 60 x 20 m strip (F = 58 x 18 m after the 1 m erosion) and a 30 m straight
    pass along its middle with w = 5 m
    WHEN coverage is measured at 0.25 m and at 0.5 m
    THEN the covered area is the stadium 30 * 10 + pi 5^2 and the fraction 378.5 / 1044 within
    0.2 %; larboard and starboard each hold half of it, on their own sides."""
    world = World(STRIP)
    path = [(10.0, 10.0), (40.0, 10.0)]
    stadium_m2 = 30.0 * 2 * SWATH_M + math.pi * SWATH_M**2
    for resolution in (0.25, 0.5):
        result = metrics.coverage(world, path, (10.0, 10.0), SWATH_M, RADIUS_M, resolution)
        assert result.free_m2 == pytest.approx(ERODED_STRIP_M2, rel=1e-9)
        assert result.covered_m2 == pytest.approx(stadium_m2, rel=0.005)
        assert result.fraction == pytest.approx(stadium_m2 / ERODED_STRIP_M2, abs=0.002)
    _x, y = result.raster.centres()
    assert np.all(y[result.larboard] >= 10.0) and np.all(y[result.starboard] <= 10.0)
    assert result.larboard.sum() == pytest.approx(result.starboard.sum(), rel=0.01)
    assert np.array_equal(result.larboard | result.starboard, result.swept)


def test_obstacle_footprint_is_excluded_from_f() -> None:
    """GIVEN the strip with a round rock of radius 3 m and a 4 x 4 m square rock
    WHEN F is built
    THEN it loses each rock grown by the vehicle radius (pi 4^2 and 6^2 - (4 - pi) 1^2) and no
    cell of F lies within 1 m of a rock."""
    world = World(STRIP, (CircleObstacle((20.0, 10.0), 3.0), box(38.0, 8.0, 42.0, 12.0)))
    result = metrics.coverage(world, [(5.0, 5.0)], (5.0, 5.0), SWATH_M, RADIUS_M)
    grown_m2 = math.pi * 4.0**2 + (6.0**2 - (4.0 - math.pi))
    assert result.free_m2 == pytest.approx(ERODED_STRIP_M2 - grown_m2, rel=0.002)
    x, y = result.raster.centres()
    distance = metrics.obstacle_distance(world, x[result.free], y[result.free])
    assert distance.min() >= RADIUS_M


def test_unreachable_pocket_is_excluded() -> None:
    """GIVEN the strip with a walled box (walls 1 m thick, inside 10 x 10 m) and a start outside
    WHEN F is built
    THEN the 8 x 8 m inside (after erosion) is not in F; from a start inside the box, F is
    exactly that inside."""
    walls = (
        box(20.0, 4.0, 32.0, 5.0),
        box(20.0, 15.0, 32.0, 16.0),
        box(20.0, 5.0, 21.0, 15.0),
        box(31.0, 5.0, 32.0, 15.0),
    )
    world = World(STRIP, walls)
    outside = metrics.coverage(world, [(5.0, 10.0)], (5.0, 10.0), SWATH_M, RADIUS_M)
    grown_box_m2 = 14.0 * 14.0 - (4.0 - math.pi)
    assert outside.free_m2 == pytest.approx(ERODED_STRIP_M2 - grown_box_m2, rel=0.002)
    row, col = outside.raster.cell_of(26.0, 10.0)
    assert not outside.free[row, col]
    inside = metrics.coverage(world, [(26.0, 10.0)], (26.0, 10.0), 6.0, RADIUS_M)
    assert inside.free_m2 == pytest.approx(8.0 * 8.0, rel=1e-9)
    assert inside.fraction == 1.0


def test_narrow_neck_of_a_concave_area_cuts_off_what_lies_beyond() -> None:
    """GIVEN an area of two 20 x 20 m rooms joined by a 1.5 m wide neck (the vehicle is 2 m)
    WHEN F is built from a start in the west room, with the area's edge eroded or not
    THEN eroded, F is the west room's 18 x 18 m (plus the sliver the neck's mouth lets through,
    computed here) and nothing east of it; without eroding the edge, both rooms and the neck."""
    area = (
        (0.0, 0.0),
        (20.0, 0.0),
        (20.0, 9.25),
        (25.0, 9.25),
        (25.0, 0.0),
        (45.0, 0.0),
        (45.0, 20.0),
        (25.0, 20.0),
        (25.0, 10.75),
        (20.0, 10.75),
        (20.0, 20.0),
        (0.0, 20.0),
    )
    world = World(area)
    eroded = metrics.coverage(world, [(5.0, 5.0)], (5.0, 5.0), SWATH_M, RADIUS_M)
    # At depth u into the mouth, a strip of 1.5 - 2 sqrt(1 - u^2) stays 1 m from both corners.
    u = (np.arange(100_000) + 0.5) / 100_000
    sliver_m2 = float(np.clip(1.5 - 2.0 * np.sqrt(1.0 - u**2), 0.0, None).mean())
    assert eroded.free_m2 == pytest.approx(18.0 * 18.0 + sliver_m2, abs=0.05)
    x, _ = eroded.raster.centres()
    assert not np.any(eroded.free & (x > 20.0))
    whole = metrics.coverage(
        world, [(5.0, 5.0)], (5.0, 5.0), SWATH_M, RADIUS_M, erode_area_edge=False
    )
    assert whole.free_m2 == pytest.approx(2 * 20.0 * 20.0 + 5.0 * 1.5, rel=1e-9)


def test_lawnmower_sides_alternate() -> None:
    """GIVEN a northbound lane at x = 6 and a southbound one at x = 14 in a 20 x 40 m area
    WHEN the swept sides are measured along the lanes' middle
    THEN west of the northbound lane and east of the southbound lane are larboard only, and the
    band between the lanes (right of both) is starboard only, as the paper's Figure 5b shades."""
    world = World(((0.0, 0.0), (20.0, 0.0), (20.0, 40.0), (0.0, 40.0)))
    path = [(6.0, 5.0), (6.0, 35.0), (14.0, 35.0), (14.0, 5.0)]
    result = metrics.coverage(world, path, (6.0, 5.0), SWATH_M, RADIUS_M)
    x, y = result.raster.centres()
    middle = np.abs(y - 20.0) < 5.0
    west, between, east = middle & (x < 6.0), middle & (x > 6.0) & (x < 14.0), middle & (x > 14.0)
    assert np.all(result.larboard[west & (x > 1.0)]) and not np.any(result.starboard[west])
    assert np.all(result.larboard[east & (x < 19.0)]) and not np.any(result.starboard[east])
    assert np.all(result.starboard[between]) and not np.any(result.larboard[between])
    assert result.fraction == pytest.approx(
        1.0 - result.free[~result.swept].sum() / result.free.sum()
    )


def test_path_length_and_clearance_along_a_trajectory() -> None:
    """GIVEN a 3-4-5 polyline and a trajectory that grazes a rock twice
    WHEN path length, clearance and contact episodes are computed
    THEN the length is 12 m, clearances are exact, and there are 2 separate contacts."""
    assert metrics.path_length_m([(0.0, 0.0), (3.0, 0.0), (3.0, 4.0), (0.0, 0.0)]) == 12.0
    assert metrics.path_length_m([(1.0, 1.0)]) == 0.0
    world = World(STRIP, (CircleObstacle((30.0, 10.0), 2.0),))
    xs = np.linspace(20.0, 40.0, 201)
    path = np.c_[xs, np.full_like(xs, 13.5)]
    clearance = metrics.trajectory_clearance_m(world, path, RADIUS_M)
    assert clearance.min() == pytest.approx(3.5 - 2.0 - 1.0)
    assert clearance[0] == pytest.approx(math.hypot(10.0, 3.5) - 3.0)
    assert metrics.contact_episodes(clearance) == 0
    dipping = np.c_[xs, 12.5 + 2.0 * np.abs(np.sin((xs - 20.0) / 20.0 * 2.0 * math.pi))]
    assert metrics.contact_episodes(metrics.trajectory_clearance_m(world, dipping, RADIUS_M)) >= 1
    assert metrics.contact_episodes([1.0, -0.1, -0.2, 0.5, -0.1, 0.3]) == 2
    assert metrics.contact_episodes([-1.0, 1.0]) == 1
    assert metrics.contact_episodes([]) == 0


def test_no_free_space_is_an_error() -> None:
    """GIVEN an area filled by an obstacle
    WHEN coverage is asked
    THEN it raises, since there is nothing to cover."""
    world = World(STRIP, (box(-1.0, -1.0, 61.0, 21.0),))
    with pytest.raises(ValueError, match="F is empty"):
        metrics.coverage(world, [(5.0, 5.0)], (5.0, 5.0), SWATH_M, RADIUS_M)


def test_the_coverage_definition_the_docstrings_cite_is_in_the_readme() -> None:
    """GIVEN the README sections that sim.metrics and sim.report cite for the coverage definition
    WHEN looked up THEN each is a heading of README.md and defines |F n swept| / |F|."""
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8")
    cited = set()
    for module in (metrics, report):
        source = re.sub(r"\s+", " ", Path(module.__file__ or "").read_text(encoding="utf-8"))
        cited |= set(re.findall(r'README(?:, |\'s section )"([^"]+)"', source))
    assert cited == {"SIL runs and what they leave"}
    for title in cited:
        section = readme.split(f"\n## {title}\n", 1)[1].split("\n## ", 1)[0]
        assert "Coverage is |F n swept| / |F|" in section
