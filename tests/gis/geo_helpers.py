"""Test helpers: positions a given number of metres from a reference point, and GeoJSON files."""

from __future__ import annotations

import json
import math
from pathlib import Path

from pyproj import Geod

GEOD = Geod(ellps="WGS84")
HORTEN = (10.4880, 59.4125)
"""(lon, lat) of the harbour fixture's south-west corner (Horten, Oslofjord)."""
FIXTURES = Path(__file__).with_name("fixtures")


def offset(east_m: float, north_m: float, origin: tuple[float, float] = HORTEN) -> list[float]:
    """[lon, lat] of the point ``east_m``, ``north_m`` from ``origin`` along a geodesic."""
    distance = math.hypot(east_m, north_m)
    azimuth = math.degrees(math.atan2(east_m, north_m))
    lon, lat, _ = GEOD.fwd(origin[0], origin[1], azimuth, distance)
    return [lon, lat]


def ring(points_m: list[tuple[float, float]], origin: tuple[float, float] = HORTEN) -> list:
    """A closed GeoJSON ring of the points given in metres from ``origin``."""
    out = [offset(e, n, origin) for e, n in points_m]
    return [*out, out[0]]


def feature(geometry: dict, **properties: object) -> dict:
    return {"type": "Feature", "properties": properties, "geometry": geometry}


def polygon(*rings: list) -> dict:
    return {"type": "Polygon", "coordinates": list(rings)}


def write_geojson(path: Path, document: dict) -> Path:
    path.write_text(json.dumps(document), encoding="utf-8")
    return path


def collection(*features: dict) -> dict:
    return {"type": "FeatureCollection", "features": list(features)}
