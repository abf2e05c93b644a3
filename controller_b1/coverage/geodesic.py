"""Shortest moves inside the area between the cells' corners, for the cell order (:mod:`.order`)
and the moves between cells. Moves between cells never leave the area: they take the shortest
path inside it.

Pure and standard library only (it runs on B1). Lane frame: s along the lanes, t across, metres.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from itertools import pairwise
from typing import NamedTuple

from controller_b1.geo import distance_m
from controller_b1.planar import Edge, Point, edges_of, point_in_polygon, segment_distance


class Boundary(NamedTuple):
    """The area's boundary in the two forms the inside tests read."""

    edges: tuple[Edge, ...]
    """Edge i from vertex i to vertex i + 1, counter-clockwise."""
    clockwise: tuple[Point, ...]
    """The vertices walked backwards. :func:`point_in_polygon` computes each crossing from the
    edge's later vertex, which on this walk is the edge's counter-clockwise start: the rounding
    the planner was written with, so plans stay reproducible to the bit."""

    @staticmethod
    def of(polygon: Sequence[Point]) -> Boundary:
        """The boundary of ``polygon`` (counter-clockwise vertices)."""
        return Boundary(edges_of(polygon), tuple(polygon[::-1]))


class Geodesic:
    """Shortest paths inside the area between the cells' corners (lane frame).

    A shortest path inside a simple polygon bends only at its vertices, so it is found on the
    visibility graph of the vertices: Floyd-Warshall between vertices, then the best first and
    last vertex for each pair of corners."""

    def __init__(self, polygon: list[Point], corners: list[Point], tol: float) -> None:
        self.polygon = polygon
        self.corners = corners
        self._pairs: dict[tuple[int, int], tuple[float, list[Point]]] = {}
        self._reach: dict[int, tuple[list[float], list[int]]] = {}
        self._boundary = Boundary.of(polygon)
        if len(corners) <= 4:
            return
        n = len(polygon)
        inf = math.inf
        dist = [[0.0 if i == j else inf for j in range(n)] for i in range(n)]
        hop = [[j for j in range(n)] for _ in range(n)]
        for i in range(n):
            for j in range(i + 1, n):
                if _segment_inside(polygon[i], polygon[j], self._boundary, tol):
                    dist[i][j] = dist[j][i] = distance_m(*polygon[i], *polygon[j])
        for m in range(n):
            row_m = dist[m]
            for i in range(n):
                d_im = dist[i][m]
                if d_im == inf:
                    continue
                row_i = dist[i]
                hop_i = hop[i]
                hop_im = hop[i][m]
                for j in range(n):
                    candidate = d_im + row_m[j]
                    if candidate < row_i[j]:
                        row_i[j] = candidate
                        hop_i[j] = hop_im
        self._dist = dist
        self._hop = hop
        self._tol = tol
        self._seen_from: dict[int, list[int]] = {}

    def distance(self, a: int, b: int) -> float:
        """Length of the shortest path inside the area from corner a to corner b."""
        return self._path(a, b)[0]

    def via(self, a: int, b: int) -> list[Point]:
        """The area vertices the shortest path from corner a to corner b bends at, in order."""
        return self._path(a, b)[1]

    def _path(self, a: int, b: int) -> tuple[float, list[Point]]:
        if a == b:
            return 0.0, []
        if (a, b) in self._pairs:
            return self._pairs[(a, b)]
        pa, pb = self.corners[a], self.corners[b]
        direct = _segment_inside(pa, pb, self._boundary, self._tol)
        best = (distance_m(*pa, *pb), -1) if direct else (math.inf, -1)
        reach, first_hop = self._from(a)
        for v in self._seen(b):
            candidate = reach[v] + distance_m(*self.polygon[v], *pb)
            if candidate < best[0]:
                best = (candidate, v)
        length, v = best
        bends: list[Point] = []
        if v >= 0:
            chain = [first_hop[v]]
            while chain[-1] != v:
                chain.append(self._hop[chain[-1]][v])
            bends = [self.polygon[i] for i in chain]
        self._pairs[(a, b)] = (length, bends)
        self._pairs[(b, a)] = (length, bends[::-1])
        return length, bends

    def _seen(self, a: int) -> list[int]:
        """The area vertices in straight view of corner a inside the area."""
        if a not in self._seen_from:
            pa = self.corners[a]
            self._seen_from[a] = [
                v
                for v, pv in enumerate(self.polygon)
                if _segment_inside(pa, pv, self._boundary, self._tol)
            ]
        return self._seen_from[a]

    def _from(self, a: int) -> tuple[list[float], list[int]]:
        """From corner a to each vertex v: the shortest length, and the first vertex seen from a
        on the way."""
        if a not in self._reach:
            pa = self.corners[a]
            n = len(self.polygon)
            reach = [math.inf] * n
            first_hop = [-1] * n
            for u in self._seen(a):
                head = distance_m(*pa, *self.polygon[u])
                row = self._dist[u]
                for v in range(n):
                    candidate = head + row[v]
                    if candidate < reach[v]:
                        reach[v] = candidate
                        first_hop[v] = u
            self._reach[a] = (reach, first_hop)
        return self._reach[a]


def inside_or_on(p: Point, boundary: Boundary, tol: float) -> bool:
    """``p`` is inside the area or within ``tol`` of its boundary."""
    px, py = p
    for edge in boundary.edges:
        ax, ay, bx, by = edge
        if (
            min(ax, bx) - tol <= px <= max(ax, bx) + tol
            and min(ay, by) - tol <= py <= max(ay, by) + tol
            and segment_distance(px, py, edge) <= tol
        ):
            return True
    return point_in_polygon(px, py, boundary.clockwise)


def _segment_inside(p: Point, q: Point, boundary: Boundary, tol: float) -> bool:
    """The closed segment pq lies inside the polygon or on its boundary (within ``tol``).

    The segment is cut wherever it meets the boundary. Between two cuts it is wholly inside or
    wholly outside, so the midpoint of each piece decides. A clean crossing of an edge (more
    than ``tol`` from both segments' ends, at an angle) answers at once: one side is outside."""
    px, py = p
    dx, dy = q[0] - px, q[1] - py
    length2 = dx * dx + dy * dy
    if length2 == 0.0:
        return inside_or_on(p, boundary, tol)
    length = math.sqrt(length2)
    lo_x, hi_x = min(px, q[0]) - tol, max(px, q[0]) + tol
    lo_y, hi_y = min(py, q[1]) - tol, max(py, q[1]) + tol
    cuts = [0.0, 1.0]
    for ax, ay, bx, by in boundary.edges:
        if max(ax, bx) < lo_x or min(ax, bx) > hi_x or max(ay, by) < lo_y or min(ay, by) > hi_y:
            continue
        ex, ey = bx - ax, by - ay
        denom = dx * ey - dy * ex
        wx, wy = ax - px, ay - py
        edge_length = math.hypot(ex, ey)
        if abs(denom) > 1e-12 * length * edge_length:
            lam = (wx * ey - wy * ex) / denom
            mu = (wx * dy - wy * dx) / denom
            if -1e-12 <= lam <= 1 + 1e-12 and -1e-12 <= mu <= 1 + 1e-12:
                sine = abs(denom) / (length * edge_length)
                if (
                    min(lam, 1.0 - lam) * length * sine > 2.0 * tol
                    and min(mu, 1.0 - mu) * edge_length * sine > 2.0 * tol
                ):
                    return False
                cuts.append(min(1.0, max(0.0, lam)))
        elif abs(dx * wy - dy * wx) <= tol * length:
            for cx, cy in ((ax, ay), (bx, by)):
                lam = ((cx - px) * dx + (cy - py) * dy) / length2
                if 0.0 < lam < 1.0:
                    cuts.append(lam)
    cuts.sort()
    for lam0, lam1 in pairwise(cuts):
        if lam1 - lam0 > 1e-12:
            mid = 0.5 * (lam0 + lam1)
            if not inside_or_on((px + mid * dx, py + mid * dy), boundary, tol):
                return False
    return True
