"""controller_b1.planar: areas, edges, point in polygon, segment distance and crossing, against
analytic answers and at the boundaries where such tests break."""

from __future__ import annotations

import math
import random

import pytest

from controller_b1.planar import (
    cross,
    edges_of,
    point_in_polygon,
    segment_distance,
    segments_cross,
    signed_area,
)

SQUARE = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)]
U_SHAPE = [(0.0, 0.0), (30.0, 0.0), (30.0, 20.0), (20.0, 20.0), (20.0, 5.0), (10.0, 5.0),
           (10.0, 20.0), (0.0, 20.0)]  # fmt: skip


def star(rng: random.Random, n: int) -> list[tuple[float, float]]:
    """A random star-shaped polygon around (50, 50), counter-clockwise."""
    return [
        (50 + r * math.cos(a), 50 + r * math.sin(a))
        for k in range(n)
        for a, r in [(2 * math.pi * (k + rng.uniform(-0.4, 0.4)) / n, rng.uniform(10, 45))]
    ]


def test_cross_is_positive_for_a_left_turn() -> None:
    """GIVEN o, a, b WHEN they turn left, right or lie on a line THEN cross is > 0, < 0, 0 and
    twice the triangle's area."""
    assert cross((0.0, 0.0), (4.0, 0.0), (0.0, 3.0)) == 12.0
    assert cross((0.0, 0.0), (0.0, 3.0), (4.0, 0.0)) == -12.0
    assert cross((1.0, 1.0), (2.0, 2.0), (5.0, 5.0)) == 0.0


def test_signed_area_is_positive_counter_clockwise() -> None:
    """GIVEN a 10 m square and the U WHEN walked either way THEN the area is +-100 m^2 and
    +-450 m^2, and where the walk starts does not matter."""
    assert signed_area(SQUARE) == 100.0
    assert signed_area(SQUARE[::-1]) == -100.0
    assert signed_area(U_SHAPE) == 30 * 20 - 10 * 15
    assert signed_area(U_SHAPE[3:] + U_SHAPE[:3]) == signed_area(U_SHAPE)


def test_signed_area_matches_an_exact_sum_on_random_polygons() -> None:
    """GIVEN seeded random star polygons WHEN their area is taken THEN it agrees with the
    correctly rounded shoelace sum to 1e-12 relative, and is positive (they run
    counter-clockwise)."""
    seed = 20261215
    rng = random.Random(seed)
    for trial in range(50):
        points = star(rng, rng.randint(3, 20))
        n = len(points)
        exact = 0.5 * math.fsum(
            points[i][0] * points[(i + 1) % n][1] - points[(i + 1) % n][0] * points[i][1]
            for i in range(n)
        )
        area = signed_area(points)
        assert area > 0.0, f"seed={seed} trial={trial}"
        assert area == pytest.approx(exact, rel=1e-12), f"seed={seed} trial={trial}"


def test_edges_run_from_each_vertex_to_the_next_and_close_the_ring() -> None:
    """GIVEN a triangle WHEN its edges are taken THEN edge i joins vertex i to vertex i + 1 by
    its end points, and the last edge returns to vertex 0."""
    assert edges_of([(0.0, 0.0), (4.0, 0.0), (0.0, 3.0)]) == (
        (0.0, 0.0, 4.0, 0.0),
        (4.0, 0.0, 0.0, 3.0),
        (0.0, 3.0, 0.0, 0.0),
    )


@pytest.mark.parametrize(
    ("point", "inside"),
    [
        ((5.0, 2.0), True),  # the U's base
        ((25.0, 15.0), True),  # its right arm
        ((15.0, 10.0), False),  # the notch between the arms
        ((15.0, 4.999999), True),  # just below the notch's floor
        ((15.0, 5.000001), False),  # just above it
        ((-0.000001, 10.0), False),  # just west of the area
        ((35.0, 10.0), False),
    ],
)
def test_point_in_a_concave_polygon(point: tuple[float, float], inside: bool) -> None:
    """GIVEN the U WHEN a point lies in its base, an arm, the notch or 1 um either side of an
    edge THEN the crossing number says inside exactly for the base and the arms."""
    assert point_in_polygon(*point, U_SHAPE) is inside


def test_point_in_polygon_does_not_depend_on_the_walk_away_from_edges() -> None:
    """GIVEN seeded random star polygons and points at least 1e-6 m from their boundary
    WHEN tested against the polygon walked both ways THEN both answers agree."""
    seed = 20261216
    rng = random.Random(seed)
    checked = 0
    for trial in range(40):
        points = star(rng, rng.randint(3, 15))
        edges = edges_of(points)
        for _ in range(100):
            x, y = rng.uniform(0.0, 100.0), rng.uniform(0.0, 100.0)
            if min(segment_distance(x, y, e) for e in edges) < 1e-6:
                continue
            forward = point_in_polygon(x, y, points)
            assert point_in_polygon(x, y, points[::-1]) == forward, (seed, trial, x, y)
            checked += 1
    assert checked > 3900


@pytest.mark.parametrize(
    ("point", "distance"),
    [
        ((5.0, 3.0), 3.0),  # above the middle: the perpendicular
        ((-3.0, 4.0), 5.0),  # beyond the start: to the start
        ((13.0, -4.0), 5.0),  # beyond the end: to the end
        ((7.5, 0.0), 0.0),  # on the edge
    ],
)
def test_segment_distance(point: tuple[float, float], distance: float) -> None:
    """GIVEN the edge from (0, 0) to (10, 0) WHEN a point lies beside it, beyond either end or
    on it THEN the distance is the perpendicular, to the nearer end, or 0."""
    assert segment_distance(*point, (0.0, 0.0, 10.0, 0.0)) == distance


def test_segment_distance_of_a_point_edge_is_the_distance_to_the_point() -> None:
    """GIVEN an edge of zero length WHEN measuring to it THEN it is the distance to its point."""
    assert segment_distance(4.0, 5.0, (1.0, 1.0, 1.0, 1.0)) == 5.0


@pytest.mark.parametrize(
    ("c", "d", "crossing"),
    [
        ((0.0, -1.0), (1.0, 1.0), True),  # a clean X
        ((0.0, 0.0), (1.0, 1.0), False),  # touching at a's end
        ((1.0, 0.0), (1.0, 1.0), False),  # a T: c on ab
        ((1.0, 0.0), (3.0, 0.0), False),  # collinear, overlapping
        ((3.0, -1.0), (3.0, 1.0), False),  # beyond b
    ],
)
def test_segments_cross_only_at_a_single_interior_point(
    c: tuple[float, float], d: tuple[float, float], crossing: bool
) -> None:
    """GIVEN the segment from (0, 0) to (2, 0) WHEN another segment crosses it, touches it at
    an end, meets it in a T, overlaps it or passes beyond it THEN only the clean crossing counts,
    either way round."""
    a, b = (0.0, 0.0), (2.0, 0.0)
    assert segments_cross(a, b, c, d) is crossing
    assert segments_cross(c, d, a, b) is crossing


def test_segments_cross_at_tiny_scale() -> None:
    """GIVEN a clean X 1e-100 m across (its orientations' products underflow to 0)
    WHEN tested THEN it still crosses."""
    s = 1e-100
    assert cross((0.0, -s), (s, s), (0.0, 0.0)) * cross((0.0, -s), (s, s), (2 * s, 0.0)) == 0.0
    assert segments_cross((0.0, 0.0), (2 * s, 0.0), (0.0, -s), (s, s))
