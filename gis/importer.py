"""``auh-mission import``: a survey area in WGS84 to B1's mission file in local metres.

The stages: the checks on the degrees (:func:`gis.validate.check_geographic`), the datum (the
origin given, else the area's centroid; ``ltp`` unless UTM is asked for), the projection, the
checks on the metres, the start, the projection error over the area, and the mission file's text
(:func:`mission_text`), which is read back with B1's own loader before anything is written.
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass

from shapely import Point as ShapelyPoint
from shapely import Polygon
from shapely.geometry.polygon import orient
from shapely.ops import nearest_points

from controller_b1.missionfile import Datum, MissionFile, parse_mission
from gis.area import GisError, LonLat, SurveyArea, Zone
from gis.projection import (
    Projection,
    format_error_m,
    geodesic_size_m,
    projection_error_m,
    utm_zone_of,
)
from gis.validate import (
    check_geographic,
    check_lane,
    check_nogo_inside,
    check_simple,
    start_label,
    start_problem,
)
from protocol.tomlconf import ConfigError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

START_CLEARANCE_M = 3.0
"""A start the file does not give is placed this far inside the area and from every no-go zone:
r_rs = r_r + d_s of the default vehicle (1 m radius, 2 m safety distance)."""

Point = tuple[float, float]


@dataclass(frozen=True)
class ImportOptions:
    """``auh-mission import``'s settings. ``origin`` is (lon, lat) degrees, None for the area's
    centroid; ``projection`` is ``ltp`` or ``utm``."""

    swath_m: float
    overlap: float = 0.2
    origin: LonLat | None = None
    lane_heading_deg: float | None = None
    projection: str = "ltp"


@dataclass(frozen=True)
class Imported:
    """The mission file's text, the same parsed back, and figures for the operator."""

    text: str
    mission: MissionFile
    projection_error_m: float
    size_m: float
    area_m2: float


def _check_options(options: ImportOptions) -> None:
    if not (math.isfinite(options.swath_m) and options.swath_m > 0.0):
        raise GisError(f"--swath: must be > 0 metres, got {options.swath_m}")
    if not 0.0 <= options.overlap < 1.0:
        raise GisError(f"--overlap: must be in [0, 1), got {options.overlap}")
    heading = options.lane_heading_deg
    if heading is not None and not 0.0 <= heading < 360.0:
        raise GisError(f"--lane-heading: must be in [0, 360), got {heading}")
    if options.projection not in ("ltp", "utm"):
        raise GisError(f"--projection: expected ltp or utm, got {options.projection!r}")


def choose_datum(survey: SurveyArea, options: ImportOptions) -> Datum:
    """The origin given, else the area's centroid (found in a tangent plane at its mean vertex)."""
    if options.origin is not None:
        lon, lat = options.origin
    else:
        ring = survey.area.ring
        mean = (sum(p[0] for p in ring) / len(ring), sum(p[1] for p in ring) / len(ring))
        provisional = Projection(Datum(lat_deg=mean[1], lon_deg=mean[0]))
        shape = Polygon(provisional.to_local(ring))
        lon, lat = mean
        if shape.is_valid and shape.area > 0.0:  # else check_simple refuses it, at any origin
            centroid = shape.centroid
            lon, lat = provisional.to_lonlat([(centroid.x, centroid.y)])[0]
    zone = utm_zone_of(lon, lat) if options.projection == "utm" else ""
    return Datum(lat_deg=lat, lon_deg=lon, projection=options.projection, utm_zone=zone)


def _nogo_polygons(
    survey: SurveyArea, area: Polygon, projection: Projection
) -> list[tuple[Zone, Polygon]]:
    """Each no-go zone in metres, checked; one with no vertex inside the area is clipped to it
    (B1's loader wants a zone to reach into the area by a vertex)."""
    out: list[tuple[Zone, Polygon]] = []
    for zone in survey.nogo:
        polygon = check_simple(
            zone, projection.to_local(zone.ring), projection, False, survey.source
        )
        check_nogo_inside(area, polygon, zone, survey.source)
        if not any(area.contains(_point(p)) for p in polygon.exterior.coords):
            clipped = area.intersection(polygon)
            parts = [g for g in getattr(clipped, "geoms", [clipped]) if g.geom_type == "Polygon"]
            for k, part in enumerate(parts):
                name = zone.name if len(parts) == 1 else f"{zone.name} part {k + 1}"
                out.append((Zone(name, zone.ring), orient(part, 1.0)))
            continue
        out.append((zone, orient(polygon, 1.0)))
    return out


def _point(xy: tuple[float, ...]) -> ShapelyPoint:
    return ShapelyPoint(xy[0], xy[1])


def default_start(area: Polygon, nogo: list[tuple[Zone, Polygon]]) -> Point:
    """The free point nearest the area's first vertex, :data:`START_CLEARANCE_M` inside."""
    free = area.buffer(-START_CLEARANCE_M)
    for _, polygon in nogo:
        free = free.difference(polygon.buffer(START_CLEARANCE_M))
    if free.is_empty:
        free = area
        for _, polygon in nogo:
            free = free.difference(polygon)
        point = free.representative_point()
        return (point.x, point.y)
    first = _point(area.exterior.coords[0])
    point = nearest_points(free, first)[0]
    return (point.x, point.y)


def choose_start(
    survey: SurveyArea, projection: Projection, area: Polygon, nogo: list[tuple[Zone, Polygon]]
) -> Point:
    """The first of the file's start candidates in the free area; without candidates,
    :func:`default_start`. Candidates that all fail are an error naming each and why."""
    if not survey.starts:
        return default_start(area, nogo)
    problems = []
    for label, position in survey.starts:
        local = projection.to_local([position])[0]
        problem = start_problem(local, area, nogo)
        if not problem:
            return local
        problems.append(f"{start_label(label, position)} {problem}")
    raise GisError(f"{survey.source}: no start: {'; '.join(problems)}")


def import_area(survey: SurveyArea, options: ImportOptions) -> Imported:
    """The whole import of one survey area. Raises GisError naming the feature and problem."""
    _check_options(options)
    source = survey.source
    check_geographic(survey.area, True, source)
    for zone in survey.nogo:
        check_geographic(zone, False, source)
    datum = choose_datum(survey, options)
    projection = Projection(datum)
    area = orient(
        check_simple(survey.area, projection.to_local(survey.area.ring), projection, True, source),
        1.0,
    )
    check_lane(area, survey.area, 2.0 * (1.0 - options.overlap) * options.swath_m, source)
    nogo = _nogo_polygons(survey, area, projection)
    start = choose_start(survey, projection, area, nogo)
    error_m = projection_error_m(projection, survey.area.ring)
    text = mission_text(survey, options, datum, area, nogo, start, error_m)
    try:
        mission = parse_mission(tomllib.loads(text), source)
    except ConfigError as exc:
        raise GisError(f"{source}: the mission file would not load on B1: {exc}") from None
    return Imported(text, mission, error_m, geodesic_size_m(survey.area.ring), area.area)


def _ring_text(polygon: Polygon) -> str:
    coords = list(polygon.exterior.coords)[:-1]
    return "[" + ", ".join(f"[{x:.3f}, {y:.3f}]" for x, y in coords) + "]"


def mission_text(
    survey: SurveyArea,
    options: ImportOptions,
    datum: Datum,
    area: Polygon,
    nogo: list[tuple[Zone, Polygon]],
    start: Point,
    error_m: float,
) -> str:
    """The mission file (:mod:`controller_b1.missionfile`'s format), millimetre precision."""
    lines = [
        f"# Imported by auh-mission from {survey.source}.",
        f"# Local metres, x east and y north of lat {datum.lat_deg:.7f}, lon {datum.lon_deg:.7f}"
        f" ({datum.projection}{' ' + datum.utm_zone if datum.utm_zone else ''}, WGS84);",
        f"# projection error over the area: {format_error_m(error_m)} m.",
        f"name = {json.dumps(survey.name)}",
        f"swath_m = {options.swath_m!r}",
        f"overlap = {options.overlap!r}",
    ]
    if options.lane_heading_deg is not None:
        lines.append(f"lane_heading_deg = {options.lane_heading_deg!r}")
    lines += [
        f"area = {_ring_text(area)}",
        f"start = [{start[0]:.3f}, {start[1]:.3f}]",
        "",
        "[datum]",
        f"lat_deg = {datum.lat_deg!r}",
        f"lon_deg = {datum.lon_deg!r}",
        f"projection = {json.dumps(datum.projection)}",
        f"utm_zone = {json.dumps(datum.utm_zone)}",
    ]
    for zone, polygon in nogo:
        lines += [
            "",
            "[[nogo]]",
            f"name = {json.dumps(zone.name)}",
            f"polygon = {_ring_text(polygon)}",
        ]
    return "\n".join(lines) + "\n"
