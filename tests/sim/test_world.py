"""Ray casting and distances in the simulated world, against analytic answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.world import CircleObstacle, PolygonObstacle, World

AREA = ((-50.0, -50.0), (50.0, -50.0), (50.0, 50.0), (-50.0, 50.0))


def box(x0: float, y0: float, x1: float, y1: float) -> PolygonObstacle:
    return PolygonObstacle(((x0, y0), (x1, y0), (x1, y1), (x0, y1)))


def test_perpendicular_hit() -> None:
    """GIVEN a square whose west face is 10 m east of the sounder
    WHEN a ray goes due east (90 deg), perpendicular to that face
    THEN it reports 10 m."""
    world = World(AREA, (box(10.0, -1.0, 12.0, 1.0),))
    assert world.ray_m(0.0, 0.0, 90.0, 15.0) == pytest.approx(10.0, abs=1e-12)


def test_grazing_hits_on_a_circle_and_a_vertex() -> None:
    """GIVEN a circle whose top is tangent to the ray, and a square whose corner the ray touches
    WHEN the ray passes exactly along the tangent / through the corner
    THEN it hits at the tangent point / the corner; a ray 1 um further out misses."""
    circle = World(AREA, (CircleObstacle((10.0, 0.0), 2.0),))
    assert circle.ray_m(0.0, 2.0, 90.0, 15.0) == pytest.approx(10.0, abs=1e-9)
    assert circle.ray_m(0.0, 2.000001, 90.0, 15.0) is None

    corner = World(AREA, (PolygonObstacle(((5.0, 3.0), (7.0, 3.0), (7.0, 5.0), (5.0, 5.0))),))
    assert corner.ray_m(0.0, 0.0, 45.0, 15.0) == pytest.approx(5.0 * math.sqrt(2.0), abs=1e-9)
    assert corner.ray_m(-1e-6, 1e-6, 45.0, 15.0) is None


def test_ray_along_an_edge_hits_its_near_end() -> None:
    """GIVEN a square whose south edge lies on the line y = 0
    WHEN a ray runs east along y = 0 from 10 m before the square
    THEN it reports the edge's near end, 10 m; starting on the edge it reports 0."""
    world = World(AREA, (box(10.0, 0.0, 12.0, 2.0),))
    assert world.ray_m(0.0, 0.0, 90.0, 15.0) == pytest.approx(10.0, abs=1e-12)
    assert world.ray_m(11.0, 0.0, 90.0, 15.0) == 0.0
    assert world.ray_m(0.0, 0.0, 270.0, 15.0) is None


def test_ray_starting_inside_an_obstacle_reports_zero() -> None:
    """GIVEN a sounder inside a square and inside a circle
    WHEN it pings in any direction
    THEN the range is 0 (touching), never the distance to the far side."""
    world = World(AREA, (box(10.0, -1.0, 12.0, 1.0), CircleObstacle((-20.0, 0.0), 3.0)))
    for bearing in (0.0, 90.0, 180.0, 270.0, 33.0):
        assert world.ray_m(11.0, 0.5, bearing, 15.0) == 0.0
        assert world.ray_m(-21.0, 1.0, bearing, 15.0) == 0.0


def test_nearest_of_several_obstacles_wins() -> None:
    """GIVEN three obstacles on one bearing at 10, 6 and 8 m, listed in that order
    WHEN a ray is cast along it
    THEN it reports the nearest, 6 m."""
    world = World(
        AREA,
        (
            box(-1.0, 10.0, 1.0, 11.0),
            CircleObstacle((0.0, 7.0), 1.0),
            PolygonObstacle(((-1.0, 8.0), (1.0, 8.0), (0.0, 9.0))),
        ),
    )
    assert world.ray_m(0.0, 0.0, 0.0, 15.0) == pytest.approx(6.0, abs=1e-12)


def test_circle_hit_and_miss() -> None:
    """GIVEN a circle of radius 2 m centred 10 m north
    WHEN rays go north, east, and south (away from it)
    THEN north hits at 8 m; east and south report no echo."""
    world = World(AREA, (CircleObstacle((0.0, 10.0), 2.0),))
    assert world.ray_m(0.0, 0.0, 0.0, 15.0) == pytest.approx(8.0, abs=1e-12)
    assert world.ray_m(0.0, 0.0, 90.0, 15.0) is None
    assert world.ray_m(0.0, 0.0, 180.0, 15.0) is None


def test_maximum_range_cut_off() -> None:
    """GIVEN an obstacle face exactly 15 m away and another 15.001 m away
    WHEN rays with a 15 m maximum range reach them
    THEN the first echoes at 15 m (the limit counts) and the second is no echo."""
    world = World(AREA, (box(15.0, -1.0, 16.0, 1.0), box(-16.0, -1.0, -15.001, 1.0)))
    assert world.ray_m(0.0, 0.0, 90.0, 15.0) == pytest.approx(15.0, abs=1e-12)
    assert world.ray_m(0.0, 0.0, 270.0, 15.0) is None
    assert world.ray_m(0.0, 0.0, 270.0, 15.002) == pytest.approx(15.001, abs=1e-9)


def test_concave_polygon() -> None:
    """GIVEN a U-shaped rock open to the north (arms x 0-3 and 6-9, floor y 0-3)
    WHEN rays go down into the notch, into an arm from outside, and across the notch
    THEN they hit the notch floor (y = 3), the arm's outer face, the other arm's inner face."""
    u_shape = PolygonObstacle(
        (
            (0.0, 0.0),
            (9.0, 0.0),
            (9.0, 9.0),
            (6.0, 9.0),
            (6.0, 3.0),
            (3.0, 3.0),
            (3.0, 9.0),
            (0.0, 9.0),
        )
    )
    world = World(AREA, (u_shape,))
    assert world.ray_m(4.5, 12.0, 180.0, 15.0) == pytest.approx(9.0, abs=1e-12)
    assert world.ray_m(-5.0, 6.0, 90.0, 15.0) == pytest.approx(5.0, abs=1e-12)
    assert world.ray_m(4.5, 6.0, 90.0, 15.0) == pytest.approx(1.5, abs=1e-12)
    assert world.ray_m(4.5, 6.0, 270.0, 15.0) == pytest.approx(1.5, abs=1e-12)
    assert world.signed_distance_m(4.5, 6.0) == pytest.approx(1.5)
    assert world.signed_distance_m(1.5, 6.0) == pytest.approx(-1.5)


def test_area_edge_echoes_only_when_asked() -> None:
    """GIVEN an empty 20 m square area and a sounder 5 m from its west edge
    WHEN it pings west with and without boundary echoes
    THEN only the boundary setting reports the 5 m edge."""
    world = World(((0.0, 0.0), (20.0, 0.0), (20.0, 20.0), (0.0, 20.0)))
    assert world.ray_m(5.0, 10.0, 270.0, 15.0) is None
    assert world.ray_m(5.0, 10.0, 270.0, 15.0, boundary=True) == pytest.approx(5.0, abs=1e-12)


def test_distances_and_clearance() -> None:
    """GIVEN a square and a circle
    WHEN signed distances and a 1 m disk's clearance are asked at known points
    THEN they match: positive outside, negative inside, clearance = distance - radius."""
    world = World(AREA, (box(10.0, -1.0, 12.0, 1.0), CircleObstacle((-20.0, 0.0), 3.0)))
    assert world.signed_distance_m(7.0, 0.0) == pytest.approx(3.0)
    assert world.signed_distance_m(13.0, 5.0) == pytest.approx(math.hypot(1.0, 4.0))
    assert world.signed_distance_m(11.0, 0.5) == pytest.approx(-0.5)
    assert world.signed_distance_m(-20.0, 5.0) == pytest.approx(2.0)
    assert world.obstacle_distances_m(-20.0, 1.0) == pytest.approx((math.hypot(30.0, 0.0), -2.0))
    assert world.clearance_m(8.0, 0.0, 1.0) == pytest.approx(1.0)
    assert world.clearance_m(9.0 - 1e-9, 0.0, 1.0) > 0.0
    assert world.clearance_m(9.0 + 1e-9, 0.0, 1.0) < 0.0
    assert World(AREA).signed_distance_m(0.0, 0.0) == math.inf


def test_rays_agree_with_distances_on_random_casts() -> None:
    """GIVEN a world of polygons and circles and 1000 seeded random rays (seed 20240601)
    WHEN each ray's echo is checked against the distance field
    THEN every echo point lies on an obstacle's boundary and the ray is clear before it."""
    world = World(
        AREA,
        (
            PolygonObstacle(((26.0, 21.0), (31.0, 20.0), (32.5, 24.0), (30.0, 27.5), (26.5, 26.0))),
            CircleObstacle((23.25, 23.5), 1.25),
            PolygonObstacle(((10.0, 10.0), (18.0, 10.0), (18.0, 18.0), (15.0, 12.0), (10.0, 18.0))),
        ),
    )
    rng = np.random.default_rng(20240601)
    hits = 0
    for _ in range(1000):
        x, y = rng.uniform(5.0, 40.0, 2)
        if world.signed_distance_m(x, y) <= 0.0:
            continue
        bearing = rng.uniform(0.0, 360.0)
        echo = world.ray_m(x, y, bearing, 15.0)
        dx, dy = math.sin(math.radians(bearing)), math.cos(math.radians(bearing))
        reach = 15.0 if echo is None else echo
        for k in range(50):
            t = reach * k / 50.0
            assert world.signed_distance_m(x + t * dx, y + t * dy) > -1e-9, (x, y, bearing, t)
        if echo is not None:
            hits += 1
            assert abs(world.signed_distance_m(x + echo * dx, y + echo * dy)) < 1e-9
    assert hits > 100
