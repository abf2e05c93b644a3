"""The checks an imported area must pass, each a :class:`gis.area.GisError` naming the file, the
feature and the problem (``auh-mission`` exits 2 on it and writes nothing).

On the degrees, before projecting: fewer than 3 points, an edge across the antimeridian, a
latitude beyond :data:`POLAR_LIMIT_DEG`. On the local metres, with shapely: a self-intersecting
ring, an area smaller than one lane, a no-go zone outside the area, and no start candidate of
the file inside the free area.
"""

from __future__ import annotations

from collections.abc import Sequence

from shapely import Point as ShapelyPoint
from shapely import Polygon
from shapely.validation import explain_validity

from gis.area import GisError, LonLat, Zone
from gis.projection import Projection

POLAR_LIMIT_DEG = 84.0
"""UTM's northern limit, and far enough from the pole that north (the runtime's heading
reference) turns by under a tenth of a degree per 100 m east; beyond it an area is refused."""


def zone_label(zone: Zone, is_area: bool) -> str:
    """How messages name a zone: ``area 'harbour'`` or ``no-go zone 'pier'``."""
    return f"{'area' if is_area else 'no-go zone'} {zone.name!r}"


def check_geographic(zone: Zone, is_area: bool, source: str) -> None:
    """Checks on the degrees: at least 3 distinct points, no antimeridian, not polar."""
    label = zone_label(zone, is_area)
    distinct = len(set(zone.ring))
    if distinct < 3:
        raise GisError(f"{source}: {label}: a polygon needs at least 3 points, got {distinct}")
    ring = zone.ring
    for i, (lon, _) in enumerate(ring):
        next_lon = ring[(i + 1) % len(ring)][0]
        if abs(next_lon - lon) > 180.0:
            raise GisError(
                f"{source}: {label}: crosses the antimeridian (an edge jumps from longitude "
                f"{lon} to {next_lon}); split it at 180 degrees"
            )
    worst = max(ring, key=lambda p: abs(p[1]))[1]
    if abs(worst) > POLAR_LIMIT_DEG:
        raise GisError(
            f"{source}: {label}: reaches latitude {worst}, beyond +-{POLAR_LIMIT_DEG:g} degrees: "
            "polar areas are not supported (north, the heading reference, turns too fast there)"
        )


def check_simple(
    zone: Zone,
    local: Sequence[tuple[float, float]],
    projection: Projection,
    is_area: bool,
    source: str,
) -> Polygon:
    """The zone as a shapely polygon in metres; a self-intersecting ring is refused, naming
    where its edges cross (lat, lon)."""
    polygon = Polygon(local)
    if not polygon.is_valid or polygon.area <= 0.0:
        reason = explain_validity(polygon)
        where = ""
        if "[" in reason:
            x, y = (float(v) for v in reason.split("[", 1)[1].rstrip("]").split()[:2])
            lon, lat = projection.to_lonlat([(x, y)])[0]
            where = f" near lat {lat:.6f}, lon {lon:.6f}"
        problem = "self-intersecting" if "Self-intersection" in reason else f"invalid ({reason})"
        if polygon.area <= 0.0 and polygon.is_valid:
            problem = "has no area (its points are collinear)"
        raise GisError(f"{source}: {zone_label(zone, is_area)}: {problem}{where}")
    return polygon


def check_lane(area: Polygon, zone: Zone, lane_spacing_m: float, source: str) -> None:
    """An area smaller than one lane's square (w_t x w_t) cannot be swept lane by lane."""
    square = lane_spacing_m * lane_spacing_m
    if area.area < square:
        raise GisError(
            f"{source}: {zone_label(zone, True)}: {area.area:.1f} m^2 is smaller than one lane "
            f"({lane_spacing_m:g} m x {lane_spacing_m:g} m = {square:.1f} m^2)"
        )


def check_nogo_inside(area: Polygon, nogo: Polygon, zone: Zone, source: str) -> None:
    """A no-go zone must reach into the area (one that only straddles its edge is kept)."""
    if not area.intersects(nogo) or area.intersection(nogo).area <= 0.0:
        raise GisError(f"{source}: {zone_label(zone, False)}: lies outside the area")


def start_problem(
    local: tuple[float, float], area: Polygon, nogo: Sequence[tuple[Zone, Polygon]]
) -> str:
    """Why the vehicle cannot start at ``local`` (metres): outside the area, or inside a no-go
    zone; "" when it can."""
    point = ShapelyPoint(local)
    if not area.contains(point):
        return "outside the area"
    for zone, polygon in nogo:
        if polygon.intersects(point):
            return f"inside {zone_label(zone, False)}"
    return ""


def start_label(label: str, start: LonLat) -> str:
    return f"{label} (lat {start[1]}, lon {start[0]})"
