"""controller_b1.coverage.geodesic: moves between cells are short and stay inside the area."""

from __future__ import annotations

import math
import random

import pytest
from coverage_cases import U_AREA, comb

from controller_b1.coverage import LANE_END, TRANSIT, plan_coverage, planned_length_m
from controller_b1.coverage.geodesic import Boundary, Geodesic, inside_or_on
from controller_b1.planar import point_in_polygon, segment_distance

CORNERS = [(5.0, 45.0), (55.0, 45.0), (0.0, 0.0), (0.0, 50.0), (10.0, 10.0)]
"""Corners in the U: the tops of its west and east arms, two of its vertices and a point in its
base."""


def test_moves_between_cells_are_short() -> None:
    """GIVEN the comb WHEN planning THEN each move between cells stays within its own tooth and
    the neighbouring one: no move is longer than the tooth height plus a tooth pitch."""
    area = comb(5)
    plan = plan_coverage(area, 5.0, (0.0, 0.0))
    waypoints = plan.waypoints
    longest = 0.0
    index = 0
    while index < len(waypoints):
        if waypoints[index].kind == LANE_END:
            nxt = index + 1
            while nxt < len(waypoints) and waypoints[nxt].kind == TRANSIT:
                nxt += 1
            if nxt < len(waypoints):
                legs = waypoints[index : nxt + 1]
                longest = max(longest, planned_length_m(legs[1:], (legs[0].x_m, legs[0].y_m)))
            index = nxt
        else:
            index += 1
    assert longest <= 60.0 + 20.0


def test_shortest_move_between_the_arms_bends_round_the_notch() -> None:
    """GIVEN the U (notch from x 20 to 40, down to y 20) and corners at the tops of its arms
    WHEN asking for the move from the west arm to the east arm THEN it bends at the notch's two
    floor corners, 2 |(15, 25)| + 20 m long, and the way back is the same bends reversed."""
    geodesic = Geodesic(U_AREA, CORNERS, 1e-9 * math.hypot(60.0, 50.0))
    assert geodesic.via(0, 1) == [(20.0, 20.0), (40.0, 20.0)]
    assert geodesic.distance(0, 1) == pytest.approx(2 * math.hypot(15.0, 25.0) + 20.0, abs=1e-12)
    assert geodesic.via(1, 0) == [(40.0, 20.0), (20.0, 20.0)]
    assert geodesic.distance(0, 0) == 0.0


def test_a_move_along_the_boundary_is_inside() -> None:
    """GIVEN two vertices joined by the U's west edge, and a point in the base below the west arm
    WHEN asking for the moves along the edge and up the arm THEN both are straight (no bends):
    the boundary counts as inside."""
    geodesic = Geodesic(U_AREA, CORNERS, 1e-9 * math.hypot(60.0, 50.0))
    assert geodesic.via(2, 3) == []
    assert geodesic.distance(2, 3) == 50.0
    assert geodesic.via(4, 0) == []
    assert geodesic.distance(4, 0) == pytest.approx(math.hypot(5.0, 35.0), abs=1e-12)


def test_inside_or_on_counts_the_boundary_within_the_tolerance() -> None:
    """GIVEN seeded random star areas, points near their edges and anywhere
    WHEN testing inside-or-on with tolerance tol THEN a point within tol/2 of an edge is in,
    and one farther than 2 tol from every edge is in exactly when the crossing number says so."""
    seed = 20261219
    rng = random.Random(seed)
    tol = 1e-6
    for trial in range(30):
        n = rng.randint(3, 12)
        polygon = [
            (50 + r * math.cos(a), 50 + r * math.sin(a))
            for k in range(n)
            for a, r in [(2 * math.pi * (k + rng.uniform(-0.4, 0.4)) / n, rng.uniform(10, 45))]
        ]
        area = Boundary.of(polygon)
        for ax, ay, bx, by in area.edges:
            u, side = rng.random(), rng.choice([-1.0, 1.0])
            length = math.hypot(bx - ax, by - ay)
            nx, ny = -(by - ay) / length, (bx - ax) / length
            near = (
                ax + u * (bx - ax) + side * 0.5 * tol * nx,
                ay + u * (by - ay) + side * 0.5 * tol * ny,
            )
            assert inside_or_on(near, area, tol), f"seed={seed} trial={trial}"
        for _ in range(100):
            x, y = rng.uniform(0.0, 100.0), rng.uniform(0.0, 100.0)
            if min(segment_distance(x, y, e) for e in area.edges) <= 2 * tol:
                continue
            expected = point_in_polygon(x, y, polygon)
            assert inside_or_on((x, y), area, tol) == expected, f"seed={seed} trial={trial}"
