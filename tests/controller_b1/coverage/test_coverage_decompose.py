"""controller_b1.coverage.decompose: concave areas, rectilinear and random, are split into
cells that are covered and never left."""

from __future__ import annotations

import math
import random

import pytest
from coverage_cases import (
    L_AREA,
    U_AREA,
    Point,
    assert_inside,
    comb,
    crossings,
    path_of,
    worst_excursion_m,
    worst_gap_m,
)

from controller_b1.coverage import plan_coverage


@pytest.mark.parametrize(
    ("area", "heading_deg", "cells"),
    [
        (L_AREA, None, 2),
        (L_AREA, 0.0, 2),
        (L_AREA, 45.0, None),
        (U_AREA, None, 3),
        (U_AREA, 0.0, 3),
        (U_AREA, 20.0, None),
        (comb(5), None, 6),
        (comb(5), 0.0, 9),
        (comb(5), 33.0, None),
    ],
    ids=["L", "L-north", "L-45", "U", "U-north", "U-20", "comb", "comb-north", "comb-33"],
)
def test_concave_areas_are_covered_and_never_left(
    area: list[Point], heading_deg: float | None, cells: int | None
) -> None:
    """GIVEN an L, a U or a comb WHEN planning THEN the area splits into cells, every grid point
    lies within w of the path, and no lane or connecting move leaves the area."""
    plan = plan_coverage(area, 4.0, (0.0, 0.0), lane_heading_deg=heading_deg)
    if cells is not None:
        assert plan.cell_count == cells
    assert worst_gap_m(area, path_of(plan), 0.4) <= 4.0 + 1e-9
    assert_inside(area, plan)


def test_random_star_polygons_are_covered_and_never_left() -> None:
    """GIVEN seeded random star-shaped areas (convex and concave), swaths, overlaps and lane
    headings WHEN planning THEN every grid point lies within w and the path stays inside."""
    seed = 20240611
    rng = random.Random(seed)
    for trial in range(12):
        n = rng.randint(3, 11)
        area = [
            (50 + r * math.cos(a), 50 + r * math.sin(a))
            for k in range(n)
            for a, r in [(2 * math.pi * (k + rng.uniform(-0.4, 0.4)) / n, rng.uniform(10, 45))]
        ]
        swath_m = rng.uniform(2.5, 8.0)
        overlap = rng.choice([0.0, 0.2, 0.5])
        heading = rng.choice([None, rng.uniform(0.0, 360.0)])
        plan = plan_coverage(area, swath_m, (0.0, 0.0), overlap=overlap, lane_heading_deg=heading)
        context = f"seed={seed} trial={trial} area={area} w={swath_m} eta={overlap} h={heading}"
        assert worst_gap_m(area, path_of(plan), 0.5) <= swath_m + 1e-9, context
        assert crossings(area, path_of(plan), 1e-6) == 0, context
        assert worst_excursion_m(area, path_of(plan), 0.5) <= 1e-6, context
