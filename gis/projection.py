"""WGS84 degrees to the runtime's local metres (x east, y north from the datum's origin) and back.

Two projections, as :class:`controller_b1.missionfile.Datum` names them:

* ``ltp``: the local tangent plane at the origin, PROJ's ellipsoidal orthographic projection
  (``+proj=ortho``): the point's east and north components in the plane that touches the WGS84
  ellipsoid at the origin. Its distances are shorter than the geodesic ones by about
  d^3 / (6 R^2): 0.2 mm at 3.5 km from the origin, far below a GNSS fix.
* ``utm``: the UTM zone's easting and northing minus the origin's. UTM's scale factor (0.9996 on
  the central meridian, growing away from it) makes its distances up to several hundred ppm off
  (a few decimetres across a kilometre), and its grid north differs from true north by the
  meridian convergence: a choice for working beside other UTM data, not for accuracy.

:func:`projection_error_m` measures what the frame does to distances over an area: the largest
difference between a planar distance and the geodesic one (pyproj's ``Geod``) over pairs of
points spread over the area.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from pyproj import CRS, Geod, Transformer

from controller_b1.missionfile import Datum
from gis.area import GisError, LonLat

Point = tuple[float, float]
_GEOD = Geod(ellps="WGS84")


def utm_zone_of(lon_deg: float, lat_deg: float) -> str:
    """The standard UTM zone at a position, e.g. ``"32N"`` (no Norway or Svalbard exceptions)."""
    number = min(60, math.floor((lon_deg + 180.0) / 6.0) + 1)
    return f"{number}{'N' if lat_deg >= 0.0 else 'S'}"


def _crs(datum: Datum) -> CRS:
    if datum.projection == "ltp":
        return CRS.from_proj4(
            f"+proj=ortho +lat_0={datum.lat_deg!r} +lon_0={datum.lon_deg!r} +ellps=WGS84 "
            "+units=m +no_defs"
        )
    zone = datum.utm_zone.strip().upper()
    if not zone[:-1].isdigit() or zone[-1:] not in ("N", "S") or not 1 <= int(zone[:-1]) <= 60:
        raise GisError(f"datum.utm_zone: expected a zone like 32N or 19S, got {datum.utm_zone!r}")
    south = " +south" if zone.endswith("S") else ""
    return CRS.from_proj4(f"+proj=utm +zone={int(zone[:-1])}{south} +ellps=WGS84 +units=m +no_defs")


@dataclass
class Projection:
    """A datum's forward and inverse maps between (lon, lat) degrees and local (x, y) metres."""

    datum: Datum

    def __post_init__(self) -> None:
        crs = _crs(self.datum)
        self._forward = Transformer.from_crs("EPSG:4326", crs, always_xy=True)
        self._x0, self._y0 = 0.0, 0.0
        if self.datum.projection == "utm":
            self._x0, self._y0 = self._forward.transform(self.datum.lon_deg, self.datum.lat_deg)

    def to_local(self, points: Sequence[LonLat]) -> list[Point]:
        """(lon, lat) degrees to (x east, y north) metres from the origin."""
        if not points:
            return []
        lons, lats = zip(*points, strict=True)
        xs, ys = self._forward.transform(lons, lats)
        return [(float(x) - self._x0, float(y) - self._y0) for x, y in zip(xs, ys, strict=True)]

    def to_lonlat(self, points: Sequence[Point]) -> list[LonLat]:
        """(x, y) metres from the origin back to (lon, lat) degrees."""
        if not points:
            return []
        xs = [p[0] + self._x0 for p in points]
        ys = [p[1] + self._y0 for p in points]
        lons, lats = self._forward.transform(xs, ys, direction="INVERSE")
        return [(float(lon), float(lat)) for lon, lat in zip(lons, lats, strict=True)]


def sample_points(ring: Sequence[LonLat], per_side: int = 8) -> list[LonLat]:
    """The ring's vertices and a ``per_side`` x ``per_side`` grid over its bounding box."""
    lons = [p[0] for p in ring]
    lats = [p[1] for p in ring]
    grid = [
        (
            min(lons) + (max(lons) - min(lons)) * i / (per_side - 1),
            min(lats) + (max(lats) - min(lats)) * j / (per_side - 1),
        )
        for i in range(per_side)
        for j in range(per_side)
    ]
    return [*ring, *grid]


def projection_error_m(projection: Projection, ring: Sequence[LonLat]) -> float:
    """The largest |planar distance - geodesic distance| in metres over every pair of
    :func:`sample_points` of the area, plus the round trip's largest position error."""
    points = sample_points(ring)
    local = projection.to_local(points)
    back = projection.to_lonlat(local)
    worst = 0.0
    for (lon, lat), (blon, blat) in zip(points, back, strict=True):
        worst = max(worst, _GEOD.inv(lon, lat, blon, blat)[2])
    lons1, lats1, lons2, lats2, planar = [], [], [], [], []
    for i in range(len(points)):
        for j in range(i + 1, len(points)):
            lons1.append(points[i][0])
            lats1.append(points[i][1])
            lons2.append(points[j][0])
            lats2.append(points[j][1])
            planar.append(math.dist(local[i], local[j]))
    _, _, geodesic = _GEOD.inv(lons1, lats1, lons2, lats2)
    distance_error = max((abs(p - g) for p, g in zip(planar, geodesic, strict=True)), default=0.0)
    return max(worst, float(distance_error))


def geodesic_size_m(ring: Sequence[LonLat]) -> float:
    """The area's largest extent: the longest geodesic between two of its vertices, metres."""
    best = 0.0
    for i in range(len(ring)):
        for j in range(i + 1, len(ring)):
            best = max(best, _GEOD.inv(ring[i][0], ring[i][1], ring[j][0], ring[j][1])[2])
    return best


def format_error_m(error_m: float) -> str:
    """An error for people: millimetres as ``0.113``, anything smaller in two digits."""
    return f"{error_m:.3f}" if error_m >= 0.01 else f"{error_m:.2g}"
