"""``auh-mission export``: a run in GeoJSON, QGC ``.plan``, KML and GPX (MCAP: :mod:`gis.mcaplog`).

Each holds what the run planned and did, in WGS84: the area and its no-go zones (so the file
imports again), the planned lanes (the waypoints in order), the flown track (simplified to
:data:`TRACK_TOLERANCE_M`), the attempted waypoints, the decisions (position and desired
heading), the uncovered regions and the sensed echo points; a format that has no place for one of
them leaves it out (``.plan`` holds the lanes as NAV_WAYPOINT items, frame 3, lat/lon in params
5-6, and the area and no-go zones as its geofence; GPX the lanes as a route, the track and the
attempted waypoints).
"""

from __future__ import annotations

import argparse
import json
import math
import xml.etree.ElementTree as ET
from collections.abc import Iterator, Sequence
from typing import Any

from shapely import LineString

from gis.area import GisError, LonLat
from gis.output import write_atomically
from gis.projection import Projection
from gis.rundir import Point, RunGeometry, load_run_dir

TRACK_TOLERANCE_M = 0.05
"""The flown track is simplified (Douglas-Peucker) to within 5 cm: far below a GNSS fix, and a
run of hours stays a file that the tools open quickly."""

NAV_WAYPOINT = 16
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3
MAV_TYPE_SUBMARINE = 12
MAV_AUTOPILOT_GENERIC = 0
KML_NS = "http://www.opengis.net/kml/2.2"
GPX_NS = "http://www.topografix.com/GPX/1/1"


class Exporter:
    """A run and its projection, with every layer in (lon, lat)."""

    def __init__(self, run: RunGeometry) -> None:
        if run.datum is None:
            raise GisError(f"{run.directory}: no datum to place the run on the Earth")
        self.run = run
        self.projection = Projection(run.datum)

    def lonlat(self, points: Sequence[Point]) -> list[LonLat]:
        return [(round(lon, 9), round(lat, 9)) for lon, lat in self.projection.to_lonlat(points)]

    def track(self) -> list[LonLat]:
        track = self.run.track
        if len(track) >= 2:
            track = list(LineString(track).simplify(TRACK_TOLERANCE_M).coords)
        return self.lonlat(track)

    def decisions(self) -> Iterator[tuple[LonLat, dict[str, Any]]]:
        d = self.run.decisions
        if d is None:
            return
        points = self.lonlat(list(zip(d.x_m.tolist(), d.y_m.tolist(), strict=True)))
        for i, point in enumerate(points):
            answer = float(d.answer_heading_deg[i])
            yield (
                point,
                {
                    "t_s": float(d.t_s[i]),
                    "heading_deg": float(d.heading_deg[i]),
                    "desired_heading_deg": None if math.isnan(answer) else answer,
                    "mode": d.mode[i],
                },
            )


def _ring(points: list[LonLat]) -> list[list[float]]:
    return [list(p) for p in [*points, points[0]]]


def _feature(geometry: dict[str, Any], **properties: Any) -> dict[str, Any]:
    return {"type": "Feature", "properties": properties, "geometry": geometry}


def geojson_document(ex: Exporter) -> dict[str, Any]:
    """A FeatureCollection (RFC 7946); ``properties.role`` tells the layers apart, and the area
    and no-go zones use the roles ``auh-mission import`` reads."""
    run = ex.run
    features = [
        _feature(
            {"type": "Polygon", "coordinates": [_ring(ex.lonlat(run.area))]},
            name=run.name,
            role="survey",
        )
    ]
    for name, zone in run.nogo:
        polygon = {"type": "Polygon", "coordinates": [_ring(ex.lonlat(zone))]}
        features.append(_feature(polygon, name=name, role="exclusion"))
    for i, obstacle in enumerate(run.obstacles):
        polygon = {"type": "Polygon", "coordinates": [_ring(ex.lonlat(obstacle))]}
        features.append(_feature(polygon, name=f"obstacle {i}", role="obstacle"))
    if len(run.waypoints) >= 2:
        line = {"type": "LineString", "coordinates": [list(p) for p in ex.lonlat(run.waypoints)]}
        features.append(_feature(line, name="planned lanes", role="plan"))
    track = ex.track()
    if len(track) >= 2:
        line = {"type": "LineString", "coordinates": [list(p) for p in track]}
        features.append(_feature(line, name="flown track", role="track"))
    for i, point in enumerate(ex.lonlat(run.attempted)):
        features.append(
            _feature(
                {"type": "Point", "coordinates": list(point)},
                name=f"attempted {i}",
                role="attempted",
            )
        )
    for point, properties in ex.decisions():
        features.append(
            _feature({"type": "Point", "coordinates": list(point)}, role="decision", **properties)
        )
    for i, polygon in enumerate(run.uncovered):
        rings = [_ring(ex.lonlat(list(polygon.exterior.coords)[:-1]))]
        rings += [_ring(ex.lonlat(list(r.coords)[:-1])) for r in polygon.interiors]
        features.append(
            _feature(
                {"type": "Polygon", "coordinates": rings},
                name=f"uncovered {i}",
                role="uncovered",
                area_m2=round(polygon.area, 2),
            )
        )
    echoes = ex.lonlat(run.echo_points())
    if echoes:
        features.append(
            _feature(
                {"type": "MultiPoint", "coordinates": [list(p) for p in echoes]},
                name="sensed echoes",
                role="echoes",
            )
        )
    return {"type": "FeatureCollection", "features": features}


def plan_document(ex: Exporter) -> dict[str, Any]:
    """A QGC plan: the lanes as NAV_WAYPOINT simple items (frame 3, lat/lon in params 5-6), the
    area as the geofence's inclusion polygon, the no-go zones as exclusion polygons."""
    run = ex.run
    items = []
    for i, (lon, lat) in enumerate(ex.lonlat(run.waypoints)):
        items.append(
            {
                "AMSLAltAboveTerrain": None,
                "Altitude": 0,
                "AltitudeMode": 1,
                "autoContinue": True,
                "command": NAV_WAYPOINT,
                "doJumpId": i + 1,
                "frame": MAV_FRAME_GLOBAL_RELATIVE_ALT,
                "params": [0, 0, 0, None, lat, lon, 0],
                "type": "SimpleItem",
            }
        )
    home = ex.lonlat([run.track[0]])[0] if run.track else ex.lonlat([run.area[0]])[0]
    fence = [
        {
            "inclusion": True,
            "polygon": [[lat, lon] for lon, lat in ex.lonlat(run.area)],
            "version": 1,
        }
    ]
    fence += [
        {"inclusion": False, "polygon": [[lat, lon] for lon, lat in ex.lonlat(zone)], "version": 1}
        for _, zone in run.nogo
    ]
    return {
        "fileType": "Plan",
        "groundStation": "auh-mission",
        "version": 1,
        "mission": {
            "cruiseSpeed": 0.8,
            "hoverSpeed": 0.0,
            "firmwareType": MAV_AUTOPILOT_GENERIC,
            "vehicleType": MAV_TYPE_SUBMARINE,
            "globalPlanAltitudeMode": 1,
            "plannedHomePosition": [home[1], home[0], 0],
            "items": items,
            "version": 2,
        },
        "geoFence": {"circles": [], "polygons": fence, "version": 2},
        "rallyPoints": {"points": [], "version": 2},
    }


def _coords(points: list[LonLat], close: bool = False) -> str:
    ring = [*points, points[0]] if close else points
    return " ".join(f"{lon:.9f},{lat:.9f},0" for lon, lat in ring)


def _placemark(parent: ET.Element, name: str, description: str = "") -> ET.Element:
    placemark = ET.SubElement(parent, "Placemark")
    ET.SubElement(placemark, "name").text = name
    if description:
        ET.SubElement(placemark, "description").text = description
    return placemark


def _kml_polygon(parent: ET.Element, outer: list[LonLat], inner: Sequence[list[LonLat]]) -> None:
    polygon = ET.SubElement(parent, "Polygon")
    boundary = ET.SubElement(ET.SubElement(polygon, "outerBoundaryIs"), "LinearRing")
    ET.SubElement(boundary, "coordinates").text = _coords(outer, close=True)
    for ring in inner:
        boundary = ET.SubElement(ET.SubElement(polygon, "innerBoundaryIs"), "LinearRing")
        ET.SubElement(boundary, "coordinates").text = _coords(ring, close=True)


def _kml_line(parent: ET.Element, points: list[LonLat]) -> None:
    ET.SubElement(ET.SubElement(parent, "LineString"), "coordinates").text = _coords(points)


def _kml_point(parent: ET.Element, point: LonLat) -> None:
    ET.SubElement(ET.SubElement(parent, "Point"), "coordinates").text = _coords([point])


def kml_text(ex: Exporter) -> str:
    """KML 2.2, a folder per layer: the area first (its inner boundaries are the no-go zones,
    as the import reads them), then the plan, the track and the rest."""
    run = ex.run
    root = ET.Element("kml", xmlns=KML_NS)
    document = ET.SubElement(root, "Document")
    ET.SubElement(document, "name").text = run.name

    def folder(name: str) -> ET.Element:
        element = ET.SubElement(document, "Folder")
        ET.SubElement(element, "name").text = name
        return element

    area = _placemark(folder("survey"), run.name, "survey area; inner boundaries: no-go zones")
    _kml_polygon(area, ex.lonlat(run.area), [ex.lonlat(zone) for _, zone in run.nogo])

    if len(run.waypoints) >= 2:
        _kml_line(_placemark(folder("plan"), "planned lanes"), ex.lonlat(run.waypoints))
    track = ex.track()
    if len(track) >= 2:
        _kml_line(_placemark(folder("track"), "flown track"), track)
    layer = folder("attempted waypoints")
    for i, point in enumerate(ex.lonlat(run.attempted)):
        _kml_point(_placemark(layer, f"attempted {i}"), point)
    layer = folder("decisions")
    for point, p in ex.decisions():
        desired = p["desired_heading_deg"]
        text = f"t={p['t_s']:.1f} s, {p['mode']}, desired heading " + (
            "none" if desired is None else f"{desired:.1f} deg"
        )
        _kml_point(_placemark(layer, f"decision t={p['t_s']:.1f} s", text), point)
    layer = folder("uncovered")
    for i, polygon in enumerate(run.uncovered):
        _kml_polygon(
            _placemark(layer, f"uncovered {i}", f"{polygon.area:.1f} m^2"),
            ex.lonlat(list(polygon.exterior.coords)[:-1]),
            [ex.lonlat(list(r.coords)[:-1]) for r in polygon.interiors],
        )
    echoes = ex.lonlat(run.echo_points())
    if echoes:
        multi = ET.SubElement(_placemark(folder("echoes"), "sensed echoes"), "MultiGeometry")
        for point in echoes:
            _kml_point(multi, point)
    return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"


def gpx_text(ex: Exporter) -> str:
    """GPX 1.1: the attempted waypoints as waypoints, the lanes as a route, the track."""
    run = ex.run
    root = ET.Element("gpx", version="1.1", creator="auh-mission", xmlns=GPX_NS)
    ET.SubElement(ET.SubElement(root, "metadata"), "name").text = run.name
    for i, (lon, lat) in enumerate(ex.lonlat(run.attempted)):
        wpt = ET.SubElement(root, "wpt", lat=f"{lat:.9f}", lon=f"{lon:.9f}")
        ET.SubElement(wpt, "name").text = f"attempted {i}"
    route = ET.SubElement(root, "rte")
    ET.SubElement(route, "name").text = "planned lanes"
    for lon, lat in ex.lonlat(run.waypoints):
        ET.SubElement(route, "rtept", lat=f"{lat:.9f}", lon=f"{lon:.9f}")
    track = ET.SubElement(root, "trk")
    ET.SubElement(track, "name").text = "flown track"
    segment = ET.SubElement(track, "trkseg")
    for lon, lat in ex.track():
        ET.SubElement(segment, "trkpt", lat=f"{lat:.9f}", lon=f"{lon:.9f}")
    return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"


def export_run(args: argparse.Namespace) -> list[str]:
    """``auh-mission export``: every file asked for; returns the lines to print. Only MCAP can
    do without a datum (its frame is the local one)."""
    wanted = {k: getattr(args, k) for k in ("geojson", "plan", "kml", "gpx", "mcap")}
    if not any(wanted.values()):
        raise GisError("export: nothing to write; give --geojson, --plan, --kml, --gpx or --mcap")
    geographic = any(path for kind, path in wanted.items() if kind != "mcap")
    run = load_run_dir(args.run_dir, args.origin, need_datum=geographic)
    lines = [
        f"run {run.directory}: {len(run.waypoints)} waypoints, {len(run.attempted)} attempted, "
        f"{len(run.uncovered)} uncovered region(s), {len(run.echo_points())} echoes"
    ]
    if run.datum is not None:
        datum = run.datum
        lines.append(
            f"datum: {datum.projection} at lat {datum.lat_deg:.7f}, lon {datum.lon_deg:.7f}"
        )
    if geographic:
        ex = Exporter(run)
        if wanted["geojson"]:
            write_atomically(wanted["geojson"], json.dumps(geojson_document(ex)) + "\n")
        if wanted["plan"]:
            write_atomically(wanted["plan"], json.dumps(plan_document(ex), indent=4) + "\n")
        if wanted["kml"]:
            write_atomically(wanted["kml"], kml_text(ex))
        if wanted["gpx"]:
            write_atomically(wanted["gpx"], gpx_text(ex))
    if wanted["mcap"]:
        from gis.mcaplog import write_run_mcap

        write_run_mcap(args.run_dir, wanted["mcap"], args.origin)
    lines += [f"wrote {path}" for path in wanted.values() if path]
    return lines
