"""sim.geometry and the numpy twins of B1's planar helpers: one copy of each helper, and the
twins give the stdlib version's answers on seeded random polygons and points."""

from __future__ import annotations

import math

import numpy as np
import pytest

import controller_b1.geo
import controller_b1.planar
from sim import geometry, metrics


def star(rng: np.random.Generator, n: int) -> list[tuple[float, float]]:
    """A random star-shaped polygon around (50, 50), counter-clockwise."""
    angles = 2 * math.pi * (np.arange(n) + rng.uniform(-0.4, 0.4, n)) / n
    radii = rng.uniform(10.0, 45.0, n)
    return [
        (50.0 + r * math.cos(a), 50.0 + r * math.sin(a)) for a, r in zip(angles, radii, strict=True)
    ]


def probes(rng: np.random.Generator, points: list[tuple[float, float]]) -> np.ndarray:
    """Random points over the polygon's box, plus points at its vertices' heights and on its
    vertices, where a crossing test is most fragile."""
    xs = rng.uniform(0.0, 100.0, 400)
    ys = rng.uniform(0.0, 100.0, 400)
    at_heights = [(rng.uniform(0.0, 100.0), y) for _, y in points]
    return np.array([*zip(xs, ys, strict=True), *at_heights, *points])


@pytest.mark.parametrize(
    "name",
    ["Point", "Edge", "edges_of", "point_in_polygon", "segment_distance", "segments_cross",
     "signed_area"],
)  # fmt: skip
def test_planar_helpers_are_b1s_one_copy(name: str) -> None:
    """GIVEN a planar helper sim.geometry offers WHEN looked up THEN it is the very object in
    controller_b1.planar, not a copy."""
    assert getattr(geometry, name) is getattr(controller_b1.planar, name)


@pytest.mark.parametrize("name", ["bearing_vector", "wrap_deg", "signed_diff_deg"])
def test_angle_helpers_are_b1s_one_copy(name: str) -> None:
    """GIVEN an angle helper sim.geometry offers WHEN looked up THEN it is controller_b1.geo's."""
    assert getattr(geometry, name) is getattr(controller_b1.geo, name)


def test_inside_polygon_twin_matches_point_in_polygon() -> None:
    """GIVEN seeded random star polygons and points (some at vertex heights and on vertices)
    WHEN sim.metrics.inside_polygon tests them all at once THEN every answer is the one
    controller_b1.planar.point_in_polygon gives for that point."""
    seed = 20261217
    rng = np.random.default_rng(seed)
    for trial in range(30):
        points = star(rng, int(rng.integers(3, 16)))
        pts = probes(rng, points)
        twin = metrics.inside_polygon(pts[:, 0], pts[:, 1], points)
        plain = [controller_b1.planar.point_in_polygon(x, y, points) for x, y in pts.tolist()]
        assert twin.tolist() == plain, f"seed={seed} trial={trial}"


def test_boundary_distance_twin_matches_segment_distance() -> None:
    """GIVEN seeded random star polygons and points WHEN sim.metrics.boundary_distance
    measures them all at once THEN each distance is the smallest
    controller_b1.planar.segment_distance over the edges, to the last bit or two (numpy's
    hypot is the C library's, Python's its own)."""
    seed = 20261218
    rng = np.random.default_rng(seed)
    for trial in range(30):
        points = star(rng, int(rng.integers(3, 16)))
        edges = controller_b1.planar.edges_of(points)
        pts = probes(rng, points)
        twin = metrics.boundary_distance(pts[:, 0], pts[:, 1], points)
        plain = [
            min(controller_b1.planar.segment_distance(x, y, e) for e in edges)
            for x, y in pts.tolist()
        ]
        np.testing.assert_allclose(
            twin, plain, rtol=5e-16, atol=0.0, err_msg=f"seed={seed} trial={trial}"
        )


def test_ray_hits_an_edge_given_by_its_end_points() -> None:
    """GIVEN the edge from (10, -5) to (10, 5) as planar's (ax, ay, bx, by)
    WHEN rays from the origin go east, at its end, and north-east THEN they hit at 10 m, at the
    end point's distance, and miss."""
    edge = controller_b1.planar.edges_of([(10.0, -5.0), (10.0, 5.0), (20.0, 0.0)])[0]
    assert edge == (10.0, -5.0, 10.0, 5.0)
    assert geometry.ray_segment(0.0, 0.0, 1.0, 0.0, edge) == 10.0
    ux, uy = 10.0 / math.hypot(10.0, 5.0), 5.0 / math.hypot(10.0, 5.0)
    assert geometry.ray_segment(0.0, 0.0, ux, uy, edge) == pytest.approx(math.hypot(10.0, 5.0))
    dx, dy = geometry.bearing_vector(45.0)
    assert geometry.ray_segment(0.0, 0.0, dx, dy, edge) == math.inf
