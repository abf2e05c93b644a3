"""B1's mission file: a survey in local metres relative to a datum, read with the stdlib only.

A hardware backend has no simulator scenario to say what to do, so the mission comes from this
file; the host's ``auh-mission import`` writes it from GeoJSON, QGC ``.plan`` or KML, and
``auh-sil run mission.toml`` flies it in simulation. The frame is the runtime's own: x east,
y north, metres, from the datum's origin; headings clockwise from north in degrees::

    name = "harbour-north"
    swath_m = 5.0            # the one-side swath w
    overlap = 0.2            # eta: lanes are 2 (1 - eta) w apart
    lane_heading_deg = 90.0  # optional: along the area's longer side when absent
    area = [[0.0, 0.0], [300.0, 0.0], [300.0, 200.0], [0.0, 200.0]]
    start = [5.0, 5.0]       # optional: the area's first vertex when absent
    start_heading_deg = 0.0  # optional
    target = [150.0, 190.0]  # optional: a point-to-point leg from the start instead of lanes

    [datum]                  # optional: where (0, 0) is on the Earth
    lat_deg = 59.9
    lon_deg = 10.7
    projection = "ltp"       # "ltp" (local tangent plane at the origin) or "utm"
    utm_zone = ""            # for "utm": e.g. "32N"

    [[nogo]]                 # known no-go zones, any number
    name = "pier"
    polygon = [[120.0, 80.0], [140.0, 80.0], [140.0, 120.0], [120.0, 120.0]]

Every key is checked: an unknown key, a wrong type, a polygon with fewer than 3 points or a no-go
zone outside the area is a :class:`ConfigError` naming the file and the key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from controller_b1.drivers import MissionSpec
from controller_b1.planar import Point, point_in_polygon, segments_cross, signed_area
from protocol.tomlconf import ConfigError, read_toml

PROJECTIONS = ("ltp", "utm")
_TOP_KEYS = frozenset(
    {
        "name",
        "swath_m",
        "overlap",
        "lane_heading_deg",
        "area",
        "start",
        "start_heading_deg",
        "target",
        "datum",
        "nogo",
    }
)
_DATUM_KEYS = frozenset({"lat_deg", "lon_deg", "projection", "utm_zone"})
_NOGO_KEYS = frozenset({"name", "polygon"})


@dataclass(frozen=True)
class Datum:
    """Where the mission frame's origin is: WGS84 latitude and longitude in degrees, and the
    projection the local metres came from (so the host can project back)."""

    lat_deg: float
    lon_deg: float
    projection: str = "ltp"
    utm_zone: str = ""


@dataclass(frozen=True)
class NoGoZone:
    """A known area the vehicle must not enter, world metres."""

    name: str
    polygon: tuple[Point, ...]


@dataclass(frozen=True)
class MissionFile:
    """A parsed mission file: what to fly, where on the Earth, and what to keep out of."""

    spec: MissionSpec
    datum: Datum | None
    nogo: tuple[NoGoZone, ...]


def load_mission_file(path: str | Path) -> MissionFile:
    """Read and check the mission file at ``path``. Raises ConfigError naming file and key."""
    return parse_mission(read_toml(path), str(path))


def parse_mission(table: dict[str, Any], source: str) -> MissionFile:
    """Check a parsed mission table (see the module docstring). Raises ConfigError."""
    _reject_unknown(table, _TOP_KEYS, source, "")
    name = _string(table.get("name", Path(source).stem), source, "name")
    swath_m = _number(table, "swath_m", source, required=True)
    if swath_m <= 0:
        raise ConfigError(f"{source}: swath_m: must be > 0, got {swath_m}")
    overlap = _number(table, "overlap", source, default=0.2)
    if not 0.0 <= overlap < 1.0:
        raise ConfigError(f"{source}: overlap: must be in [0, 1), got {overlap}")
    lane_heading = table.get("lane_heading_deg")
    lane_heading_deg = None if lane_heading is None else _number(table, "lane_heading_deg", source)
    area = _polygon(table.get("area"), source, "area")
    start = _point(table.get("start", list(area[0])), source, "start")
    start_heading_deg = _number(table, "start_heading_deg", source, default=0.0)
    target = _point(table["target"], source, "target") if "target" in table else None
    nogo = _nogo_zones(table.get("nogo", []), area, source)
    spec = MissionSpec(
        name=name,
        area_points=area,
        start_x_m=start[0],
        start_y_m=start[1],
        start_heading_deg=start_heading_deg % 360.0,
        target=target,
        swath_m=swath_m,
        overlap=overlap,
        lane_heading_deg=lane_heading_deg,
        nogo_zones=tuple(zone.polygon for zone in nogo),
    )
    datum = _datum(table["datum"], source) if "datum" in table else None
    return MissionFile(spec=spec, datum=datum, nogo=nogo)


def _reject_unknown(table: dict[str, Any], known: frozenset[str], source: str, where: str) -> None:
    for key in table:
        if key not in known:
            raise ConfigError(f"{source}: {where}{key}: unknown key")


def _string(value: Any, source: str, where: str) -> str:
    if not isinstance(value, str):
        raise ConfigError(f"{source}: {where}: expected a string, got {value!r}")
    return value


def _finite(value: Any, source: str, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"{source}: {where}: expected a finite number, got {value!r}")
    return float(value)


def _number(
    table: dict[str, Any],
    key: str,
    source: str,
    default: float | None = None,
    required: bool = False,
) -> float:
    if key not in table:
        if required or default is None:
            raise ConfigError(f"{source}: {key}: missing")
        return default
    return _finite(table[key], source, key)


def _point(value: Any, source: str, where: str) -> Point:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ConfigError(f"{source}: {where}: expected [x, y] in metres, got {value!r}")
    return (_finite(value[0], source, where), _finite(value[1], source, where))


def _polygon(value: Any, source: str, where: str) -> tuple[Point, ...]:
    if value is None:
        raise ConfigError(f"{source}: {where}: missing")
    if not isinstance(value, list):
        raise ConfigError(f"{source}: {where}: expected a list of [x, y] points")
    points = [_point(p, source, f"{where}[{i}]") for i, p in enumerate(value)]
    if len(points) > 3 and points[0] == points[-1]:
        points.pop()  # a closed ring, as GeoJSON writes it
    if len(points) < 3:
        raise ConfigError(f"{source}: {where}: needs at least 3 points, got {len(points)}")
    n = len(points)
    for i in range(n):
        for j in range(i + 2, n):
            if i == 0 and j == n - 1:
                continue  # neighbours through the closing edge
            if segments_cross(points[i], points[(i + 1) % n], points[j], points[(j + 1) % n]):
                raise ConfigError(f"{source}: {where}: edges {i} and {j} cross (self-intersecting)")
    if abs(signed_area(points)) <= 0.0:
        raise ConfigError(f"{source}: {where}: has no area")
    return tuple(points)


def _nogo_zones(value: Any, area: tuple[Point, ...], source: str) -> tuple[NoGoZone, ...]:
    if not isinstance(value, list):
        raise ConfigError(f"{source}: nogo: expected [[nogo]] tables")
    zones = []
    for i, entry in enumerate(value):
        where = f"nogo[{i}]"
        if not isinstance(entry, dict):
            raise ConfigError(f"{source}: {where}: expected a table")
        _reject_unknown(entry, _NOGO_KEYS, source, f"{where}.")
        name = _string(entry.get("name", f"nogo-{i}"), source, f"{where}.name")
        polygon = _polygon(entry.get("polygon"), source, f"{where}.polygon")
        if not any(point_in_polygon(p[0], p[1], area) for p in polygon):
            raise ConfigError(f"{source}: {where}.polygon: zone {name!r} lies outside the area")
        zones.append(NoGoZone(name=name, polygon=polygon))
    return tuple(zones)


def _datum(value: Any, source: str) -> Datum:
    if not isinstance(value, dict):
        raise ConfigError(f"{source}: datum: expected a table")
    _reject_unknown(value, _DATUM_KEYS, source, "datum.")
    lat = _number(value, "lat_deg", source, required=True)
    lon = _number(value, "lon_deg", source, required=True)
    if not -90.0 <= lat <= 90.0:
        raise ConfigError(f"{source}: datum.lat_deg: must be in [-90, 90], got {lat}")
    if not -180.0 <= lon <= 180.0:
        raise ConfigError(f"{source}: datum.lon_deg: must be in [-180, 180], got {lon}")
    projection = _string(value.get("projection", "ltp"), source, "datum.projection")
    if projection not in PROJECTIONS:
        raise ConfigError(
            f"{source}: datum.projection: expected one of {', '.join(PROJECTIONS)}, "
            f"got {projection!r}"
        )
    utm_zone = _string(value.get("utm_zone", ""), source, "datum.utm_zone")
    if projection == "utm" and not utm_zone:
        raise ConfigError(f"{source}: datum.utm_zone: required for projection 'utm'")
    return Datum(lat_deg=lat, lon_deg=lon, projection=projection, utm_zone=utm_zone)


__all__ = ["Datum", "MissionFile", "NoGoZone", "load_mission_file", "parse_mission"]
