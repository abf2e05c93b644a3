"""The three input formats, each read into a :class:`gis.area.SurveyArea` in WGS84 degrees.

* GeoJSON (RFC 7946): a Polygon, a Feature, or a FeatureCollection with one survey polygon;
  interior rings, and features whose ``properties.role`` is ``"exclusion"``, are no-go zones; a
  Point feature with ``"role": "start"`` is the start; features of other roles (the layers of an
  export) are left alone.
* QGC ``.plan`` (QGroundControl's documented JSON): the polygon of the first survey complex item,
  else the first geofence inclusion polygon (else inclusion circle), is the area; geofence
  exclusion polygons and circles are no-go zones (a circle as a polygon that contains it); the
  first NAV_WAYPOINT simple item, else ``plannedHomePosition`` (often on the quay), whichever
  lies in the free area first, is the start.
* KML: the first Polygon (in document order), its inner boundaries as no-go zones.

Positions are checked here (numbers, finite, inside [-180, 180] x [-90, 90]); the geometry is
checked by :mod:`gis.validate`. Every error names the file and the feature.
"""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from gis.area import GisError, LonLat, SurveyArea, Zone, open_ring

NAV_WAYPOINT = 16
"""MAV_CMD_NAV_WAYPOINT."""

CIRCLE_SIDES = 36
"""Sides of the polygon a geofence circle becomes: its edges lie at most 0.4 % of the radius
outside the circle (the polygon is circumscribed, so it always contains the circle)."""

SURVEY_ROLES = (None, "survey", "area")
"""GeoJSON ``properties.role`` values of the survey polygon; ``exclusion`` marks a no-go zone,
``start`` the start Point, and features with any other role are other layers, not read."""

SUFFIXES = {".geojson": "geojson", ".json": "geojson", ".plan": "plan", ".kml": "kml"}


def read_area(path: str | Path) -> SurveyArea:
    """Read ``path`` by its suffix (``.geojson``/``.json``, ``.plan``, ``.kml``)."""
    path = Path(path)
    kind = SUFFIXES.get(path.suffix.lower())
    if kind is None:
        known = ", ".join(sorted(SUFFIXES))
        raise GisError(f"{path}: unknown format {path.suffix!r} (expected one of {known})")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise GisError(f"{path}: cannot read it ({exc})") from None
    if kind == "kml":
        return read_kml(text, str(path))
    try:
        document = json.loads(text)
    except json.JSONDecodeError as exc:
        raise GisError(f"{path}: not valid JSON ({exc})") from None
    if kind == "plan":
        return read_plan(document, str(path))
    return read_geojson(document, str(path))


def _position(value: Any, source: str, where: str, lat_first: bool = False) -> LonLat:
    if not isinstance(value, (list, tuple)) or len(value) < 2:
        raise GisError(f"{source}: {where}: expected a position, got {value!r}")
    a, b = value[0], value[1]
    for number in (a, b):
        if isinstance(number, bool) or not isinstance(number, (int, float)):
            raise GisError(f"{source}: {where}: expected numbers, got {value!r}")
        if not math.isfinite(number):
            raise GisError(f"{source}: {where}: not finite: {value!r}")
    lon, lat = (float(b), float(a)) if lat_first else (float(a), float(b))
    if not -90.0 <= lat <= 90.0:
        raise GisError(f"{source}: {where}: latitude {lat} outside [-90, 90]")
    if not -180.0 <= lon <= 180.0:
        raise GisError(f"{source}: {where}: longitude {lon} outside [-180, 180]")
    return (lon, lat)


def _ring(value: Any, source: str, where: str, lat_first: bool = False) -> tuple[LonLat, ...]:
    if not isinstance(value, list):
        raise GisError(f"{source}: {where}: expected a list of positions")
    points = [_position(p, source, f"{where}[{i}]", lat_first) for i, p in enumerate(value)]
    return open_ring(points)


# -- GeoJSON ----------------------------------------------------------------------------------


def _feature_name(feature: dict[str, Any], index: int | None) -> str:
    properties = feature.get("properties") or {}
    name = properties.get("name") if isinstance(properties, dict) else None
    label = f"features[{index}]" if index is not None else "feature"
    return f"{label} {name!r}" if isinstance(name, str) and name else label


def _polygon_zones(
    geometry: Any, source: str, label: str, name: str
) -> tuple[Zone, tuple[Zone, ...]]:
    """A GeoJSON Polygon geometry: its outer ring, and its holes as no-go zones."""
    if not isinstance(geometry, dict) or geometry.get("type") != "Polygon":
        kind = geometry.get("type") if isinstance(geometry, dict) else type(geometry).__name__
        raise GisError(f"{source}: {label}: expected a Polygon, got {kind}")
    rings = geometry.get("coordinates")
    if not isinstance(rings, list) or not rings:
        raise GisError(f"{source}: {label}: a Polygon needs coordinates (its rings)")
    outer = Zone(name, _ring(rings[0], source, f"{label} coordinates[0]"))
    holes = tuple(
        Zone(f"{name} hole {i}", _ring(ring, source, f"{label} coordinates[{i}]"))
        for i, ring in enumerate(rings[1:], start=1)
    )
    return outer, holes


def read_geojson(document: Any, source: str) -> SurveyArea:
    """A GeoJSON document (already parsed) as a survey area."""
    if not isinstance(document, dict):
        raise GisError(f"{source}: expected a GeoJSON object")
    kind = document.get("type")
    if kind == "Polygon":
        area, holes = _polygon_zones(document, source, "Polygon", Path(source).stem)
        return SurveyArea(source, Path(source).stem, area, holes)
    if kind == "Feature":
        document = {"type": "FeatureCollection", "features": [document]}
    elif kind != "FeatureCollection":
        raise GisError(
            f"{source}: expected a Polygon or a FeatureCollection with one survey polygon, "
            f"got {kind!r}"
        )
    features = document.get("features")
    if not isinstance(features, list):
        raise GisError(f"{source}: FeatureCollection: features: expected a list")
    surveys: list[tuple[str, Zone, tuple[Zone, ...]]] = []
    nogo: list[Zone] = []
    starts: list[tuple[str, LonLat]] = []
    for index, feature in enumerate(features):
        if not isinstance(feature, dict) or feature.get("type") != "Feature":
            raise GisError(f"{source}: features[{index}]: expected a Feature")
        label = _feature_name(feature, index)
        properties = feature.get("properties") or {}
        role = properties.get("role") if isinstance(properties, dict) else None
        name = properties.get("name") if isinstance(properties, dict) else None
        name = name if isinstance(name, str) and name else f"features[{index}]"
        geometry = feature.get("geometry")
        if role == "start":
            if not isinstance(geometry, dict) or geometry.get("type") != "Point":
                raise GisError(f"{source}: {label}: a start must be a Point")
            starts.append((label, _position(geometry.get("coordinates"), source, label)))
            continue
        if isinstance(geometry, dict) and geometry.get("type") == "MultiPolygon":
            raise GisError(
                f"{source}: {label}: a MultiPolygon; give each part as its own Polygon feature"
            )
        if role not in SURVEY_ROLES and role != "exclusion":
            continue  # another layer (an export's track, decisions, uncovered regions)
        if isinstance(geometry, dict) and geometry.get("type") != "Polygon" and role is None:
            continue  # lines and points beside the area (labels, tracks) are not the survey's
        outer, holes = _polygon_zones(geometry, source, label, name)
        if role == "exclusion":
            nogo.extend((outer, *holes))
        else:
            surveys.append((label, outer, holes))
    if len(surveys) != 1:
        found = ", ".join(label for label, _, _ in surveys) or "none"
        raise GisError(
            f"{source}: expected exactly one survey polygon, found {len(surveys)} ({found}); "
            'mark no-go zones with "role": "exclusion"'
        )
    _, area, holes = surveys[0]
    return SurveyArea(source, area.name, area, (*holes, *nogo), tuple(starts))


# -- QGC .plan --------------------------------------------------------------------------------


def _circle_ring(center: LonLat, radius_m: float) -> tuple[LonLat, ...]:
    """A geodesic polygon of :data:`CIRCLE_SIDES` sides circumscribing the circle."""
    from pyproj import Geod

    geod = Geod(ellps="WGS84")
    reach_m = radius_m / math.cos(math.pi / CIRCLE_SIDES)
    ring = []
    for k in range(CIRCLE_SIDES):
        lon, lat, _ = geod.fwd(center[0], center[1], 360.0 * k / CIRCLE_SIDES, reach_m)
        ring.append((float(lon), float(lat)))
    return tuple(reversed(ring))  # azimuths run clockwise; rings run counter-clockwise


def _fence_circle(entry: Any, source: str, where: str) -> tuple[bool, tuple[LonLat, ...]]:
    if not isinstance(entry, dict) or not isinstance(entry.get("circle"), dict):
        raise GisError(f"{source}: {where}: expected {{circle: {{center, radius}}, inclusion}}")
    circle = entry["circle"]
    center = _position(circle.get("center"), source, f"{where}.circle.center", lat_first=True)
    radius = circle.get("radius")
    if isinstance(radius, bool) or not isinstance(radius, (int, float)) or not radius > 0:
        raise GisError(f"{source}: {where}.circle.radius: expected metres > 0, got {radius!r}")
    return bool(entry.get("inclusion", True)), _circle_ring(center, float(radius))


def _survey_items(items: list[Any]) -> Iterator[tuple[int, dict[str, Any]]]:
    for index, item in enumerate(items):
        is_complex = isinstance(item, dict) and item.get("type") == "ComplexItem"
        if is_complex and item.get("complexItemType") == "survey":
            yield index, item


def _first_waypoint(items: list[Any], source: str) -> list[tuple[str, LonLat]]:
    for index, item in enumerate(items):
        if not isinstance(item, dict) or item.get("type") != "SimpleItem":
            continue
        params = item.get("params")
        if item.get("command") != NAV_WAYPOINT or not isinstance(params, list) or len(params) < 6:
            continue
        if params[4] is None or params[5] is None or (params[4] == 0 and params[5] == 0):
            continue
        where = f"mission.items[{index}]"
        return [(where, _position([params[4], params[5]], source, where, lat_first=True))]
    return []


def read_plan(document: Any, source: str) -> SurveyArea:
    """A QGC ``.plan`` document (already parsed) as a survey area."""
    if not isinstance(document, dict) or document.get("fileType") != "Plan":
        raise GisError(f'{source}: not a QGC plan (fileType must be "Plan")')
    mission = document.get("mission") or {}
    fence = document.get("geoFence") or {}
    if not isinstance(mission, dict) or not isinstance(fence, dict):
        raise GisError(f"{source}: mission and geoFence must be objects")
    items = mission.get("items") or []
    if not isinstance(items, list):
        raise GisError(f"{source}: mission.items: expected a list")
    name = Path(source).stem
    area: Zone | None = None
    for index, item in _survey_items(items):
        where = f"mission.items[{index}].polygon"
        area = Zone(name, _ring(item.get("polygon"), source, where, lat_first=True))
        break
    nogo: list[Zone] = []
    polygons = fence.get("polygons") or []
    circles = fence.get("circles") or []
    if not isinstance(polygons, list) or not isinstance(circles, list):
        raise GisError(f"{source}: geoFence.polygons and geoFence.circles must be lists")
    for index, entry in enumerate(polygons):
        where = f"geoFence.polygons[{index}]"
        if not isinstance(entry, dict):
            raise GisError(f"{source}: {where}: expected {{polygon, inclusion}}")
        ring = _ring(entry.get("polygon"), source, f"{where}.polygon", lat_first=True)
        if not entry.get("inclusion", True):
            nogo.append(Zone(where, ring))
        elif area is None:
            area = Zone(name, ring)
    for index, entry in enumerate(circles):
        where = f"geoFence.circles[{index}]"
        inclusion, ring = _fence_circle(entry, source, where)
        if not inclusion:
            nogo.append(Zone(where, ring))
        elif area is None:
            area = Zone(name, ring)
    if area is None:
        raise GisError(
            f"{source}: no survey area: the plan has no survey complex item and no geofence "
            "inclusion polygon or circle"
        )
    starts = list(_first_waypoint(items, source))
    home = mission.get("plannedHomePosition")
    if home is not None:
        where = "mission.plannedHomePosition"
        starts.append((where, _position(home, source, where, lat_first=True)))
    return SurveyArea(source, name, area, tuple(nogo), tuple(starts))


# -- KML --------------------------------------------------------------------------------------


def _kml_polygons(features: Any) -> Iterator[tuple[str, Any]]:
    """(placemark name, pygeoif Polygon) for every polygon, in document order."""
    for feature in features or ():
        geometry = getattr(feature, "geometry", None)
        name = getattr(feature, "name", None) or "Placemark"
        if geometry is not None:
            parts = getattr(geometry, "geoms", None)
            for part in parts if parts is not None else (geometry,):
                if type(part).__name__ == "Polygon":
                    yield name, part
        yield from _kml_polygons(getattr(feature, "features", None))


def read_kml(text: str, source: str) -> SurveyArea:
    """KML text as a survey area: its first Polygon, inner boundaries as no-go zones."""
    with warnings.catch_warnings():
        # fastkml says it pretty-prints only with lxml; we neither need one nor the other.
        warnings.filterwarnings("ignore", message="Package `lxml` missing", category=UserWarning)
        from fastkml import kml

    try:
        document = kml.KML.from_string(text.encode("utf-8"))
    except Exception as exc:  # fastkml raises a variety of parser errors
        raise GisError(f"{source}: not valid KML ({exc})") from None
    for name, polygon in _kml_polygons(document.features):
        label = f"Placemark {name!r}"
        outer = Zone(name, _ring([list(p) for p in polygon.exterior.coords], source, label))
        holes = tuple(
            Zone(
                f"{name} inner {i}",
                _ring([list(p) for p in ring.coords], source, f"{label} innerBoundaryIs[{i}]"),
            )
            for i, ring in enumerate(polygon.interiors, start=1)
        )
        return SurveyArea(source, name, outer, holes)
    raise GisError(f"{source}: no Polygon in the KML")
