"""``auh-mission import``: what each format yields, the projection error, and the exact error and
exit status 2 (with nothing written) for each bad input."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from geo_helpers import (
    FIXTURES,
    HORTEN,
    collection,
    feature,
    offset,
    polygon,
    ring,
    write_geojson,
)
from shapely import Point, Polygon

from controller_b1.missionfile import load_mission_file
from gis.cli import main
from gis.importer import ImportOptions, import_area
from gis.projection import Projection, projection_error_m
from gis.readers import read_area

SQUARE = [(0, 0), (100, 0), (100, 60), (0, 60)]


def run_import(capsys: pytest.CaptureFixture[str], source: Path, out: Path, *extra: str):
    code = main(["import", str(source), "--swath", "5", "-o", str(out), *extra])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_harbour_plan_becomes_a_mission_b1_loads(tmp_path: Path, capsys) -> None:
    """GIVEN the QGC plan of a 300 x 200 m harbour with a survey item, one geofence exclusion
    and a first waypoint
    WHEN it is imported
    THEN B1's loader reads the file: a 300 x 200 m area about the centroid, the pier as a no-go
    zone 25 x 50 m, the start 6 m in from the south-west corner, and the datum at the centroid."""
    out = tmp_path / "harbour.toml"
    code, stdout, _ = run_import(capsys, FIXTURES / "harbour.plan", out)
    assert code == 0
    mission = load_mission_file(out)
    area = Polygon(mission.spec.area_points)
    assert area.area == pytest.approx(60000.0, rel=1e-4)
    assert area.centroid.distance(Point(0, 0)) < 0.01
    (pier,) = mission.nogo
    assert pier.name == "geoFence.polygons[0]"
    assert Polygon(pier.polygon).area == pytest.approx(25 * 50, rel=1e-3)
    corner = min(mission.spec.area_points, key=lambda p: p[0] + p[1])
    assert math.dist((mission.spec.start_x_m, mission.spec.start_y_m), corner) == pytest.approx(
        math.hypot(6, 6), abs=0.01
    )
    assert mission.datum is not None and mission.datum.projection == "ltp"
    reported = stdout.split("projection error over the area: ")[1].split(" m")[0]
    assert 0.0 < float(reported) < 1e-4  # geodesic and planar distances agree to 0.1 mm
    assert mission.spec.nogo_zones == (pier.polygon,)


def test_geojson_holes_and_exclusions_are_nogo_and_kml_inner_boundaries(tmp_path: Path) -> None:
    """GIVEN a GeoJSON FeatureCollection (a survey polygon with a hole, an exclusion feature, a
    start point) and a KML polygon with an inner boundary
    WHEN each is read and imported
    THEN the hole and the exclusion are no-go zones, the start is the start point, and KML's
    inner boundary is a no-go zone."""
    document = collection(
        feature(polygon(ring(SQUARE), ring([(10, 10), (20, 10), (20, 20)])), name="bay"),
        feature(
            polygon(ring([(60, 30), (70, 30), (70, 40), (60, 40)])), role="exclusion", name="wreck"
        ),
        feature({"type": "Point", "coordinates": offset(5, 50)}, role="start"),
    )
    survey = read_area(write_geojson(tmp_path / "bay.geojson", document))
    assert [zone.name for zone in survey.nogo] == ["bay hole 1", "wreck"]
    imported = import_area(survey, ImportOptions(swath_m=5.0, origin=tuple(HORTEN)))
    spec = imported.mission.spec
    assert (spec.start_x_m, spec.start_y_m) == pytest.approx((5.0, 50.0), abs=0.01)
    assert Polygon(spec.nogo_zones[1]).area == pytest.approx(100.0, rel=1e-3)

    coordinates = " ".join(f"{lon},{lat},0" for lon, lat in ring(SQUARE))
    inner = " ".join(f"{lon},{lat}" for lon, lat in ring([(40, 20), (50, 20), (50, 30)]))
    kml = (
        '<?xml version="1.0" encoding="UTF-8"?><kml xmlns="http://www.opengis.net/kml/2.2">'
        "<Document><Folder><Placemark><name>basin</name><Polygon><outerBoundaryIs><LinearRing>"
        f"<coordinates>{coordinates}</coordinates></LinearRing></outerBoundaryIs>"
        f"<innerBoundaryIs><LinearRing><coordinates>{inner}</coordinates></LinearRing>"
        "</innerBoundaryIs></Polygon></Placemark></Folder></Document></kml>"
    )
    (tmp_path / "basin.kml").write_text(kml)
    survey = read_area(tmp_path / "basin.kml")
    assert survey.name == "basin"
    assert [zone.name for zone in survey.nogo] == ["basin inner 1"]
    imported = import_area(survey, ImportOptions(swath_m=5.0))
    assert Polygon(imported.mission.spec.nogo_zones[0]).area == pytest.approx(50.0, rel=1e-3)


def test_a_geofence_circle_becomes_a_polygon_containing_it(tmp_path: Path) -> None:
    """GIVEN a plan whose inclusion polygon is the area and an exclusion circle of 8 m
    WHEN it is imported
    THEN the no-go polygon contains the whole circle and exceeds it by under 1 %."""
    center = offset(50, 30)
    plan = {
        "fileType": "Plan",
        "version": 1,
        "groundStation": "QGroundControl",
        "mission": {"items": [], "plannedHomePosition": [*offset(5, 5)[::-1], 0], "version": 2},
        "geoFence": {
            "version": 2,
            "polygons": [
                {"inclusion": True, "polygon": [p[::-1] for p in ring(SQUARE)[:-1]], "version": 1}
            ],
            "circles": [
                {
                    "inclusion": False,
                    "version": 1,
                    "circle": {"center": center[::-1], "radius": 8.0},
                }
            ],
        },
        "rallyPoints": {"points": [], "version": 2},
    }
    (tmp_path / "fence.plan").write_text(json.dumps(plan))
    imported = import_area(read_area(tmp_path / "fence.plan"), ImportOptions(swath_m=5.0))
    spec = imported.mission.spec
    assert (
        spec.start_x_m - spec.area_points[0][0],
        spec.start_y_m - spec.area_points[0][1],
    ) == pytest.approx((5.0, 5.0), abs=0.01)
    zone = Polygon(spec.nogo_zones[0])
    local_center = Projection(imported.mission.datum).to_local([tuple(center)])[0]
    circle = Point(local_center).buffer(8.0, quad_segs=64)
    assert zone.contains(circle.buffer(-0.001))
    assert math.pi * 64 < zone.area < math.pi * 64 * 1.01


@pytest.mark.parametrize("projection", ["ltp", "utm"])
def test_projection_error_over_a_5_km_area(projection: str) -> None:
    """GIVEN a 5 x 5 km area at 60 deg north (fixtures/square-5km.geojson)
    WHEN it is projected to the local tangent plane at its centroid (and to UTM)
    THEN planar distances match geodesic ones within 0.1 m in the tangent plane; UTM, scaled
    by up to 0.9996 near its central meridian, is reported as it is, far above that."""
    survey = read_area(FIXTURES / "square-5km.geojson")
    imported = import_area(survey, ImportOptions(swath_m=5.0, projection=projection))
    assert imported.size_m == pytest.approx(5000 * math.sqrt(2), rel=1e-3)
    error = projection_error_m(Projection(imported.mission.datum), survey.area.ring)
    assert error == pytest.approx(imported.projection_error_m)
    if projection == "ltp":
        assert error < 0.1
    else:
        assert imported.mission.datum.utm_zone == "32N"
        assert error > 0.5


def _bad(tmp_path: Path, document: dict) -> Path:
    return write_geojson(tmp_path / "bad.geojson", document)


BAD = {
    "self-intersecting": (
        polygon(ring([(0, 0), (100, 60), (100, 0), (0, 60)])),
        "area 'bad': self-intersecting near lat 59.412769, lon 10.488881",
    ),
    "two points": (
        polygon([offset(0, 0), offset(100, 0), offset(0, 0)]),
        "area 'bad': a polygon needs at least 3 points, got 2",
    ),
    "smaller than one lane": (
        polygon(ring([(0, 0), (7, 0), (7, 7), (0, 7)])),
        "area 'bad': 49.0 m^2 is smaller than one lane (8 m x 8 m = 64.0 m^2)",
    ),
    "no-go outside": (
        collection(
            feature(polygon(ring(SQUARE)), name="bay"),
            feature(polygon(ring([(200, 0), (210, 0), (210, 10)])), role="exclusion", name="rock"),
        ),
        "no-go zone 'rock': lies outside the area",
    ),
    "antimeridian": (
        polygon(
            [
                [179.999, -17.0],
                [-179.999, -17.0],
                [-179.999, -16.999],
                [179.999, -16.999],
                [179.999, -17.0],
            ]
        ),
        "area 'bad': crosses the antimeridian (an edge jumps from longitude 179.999 to "
        "-179.999); split it at 180 degrees",
    ),
    "polar": (
        polygon([[10.0, 85.0], [10.01, 85.0], [10.01, 85.001], [10.0, 85.001], [10.0, 85.0]]),
        "area 'bad': reaches latitude 85.001, beyond +-84 degrees: polar areas are not "
        "supported (north, the heading reference, turns too fast there)",
    ),
    "start outside": (
        collection(
            feature(polygon(ring(SQUARE)), name="bay"),
            feature({"type": "Point", "coordinates": [10.0, 59.0]}, role="start"),
        ),
        "no start: features[1] (lat 59.0, lon 10.0) outside the area",
    ),
    "two surveys": (
        collection(
            feature(polygon(ring(SQUARE)), name="a"), feature(polygon(ring(SQUARE)), name="b")
        ),
        "expected exactly one survey polygon, found 2 (features[0] 'a', features[1] 'b'); "
        'mark no-go zones with "role": "exclusion"',
    ),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_each_bad_input_exits_2_naming_feature_and_problem(
    case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """GIVEN a bad area (see BAD)
    WHEN it is imported
    THEN the exit status is 2, stderr holds the exact message, and no mission file exists."""
    document, message = BAD[case]
    source = _bad(tmp_path, document)
    out = tmp_path / "mission.toml"
    code, stdout, stderr = run_import(capsys, source, out)
    assert (code, stdout) == (2, "")
    assert stderr == f"auh-mission: error: {source}: {message}\n"
    assert not out.exists()
    assert list(tmp_path.iterdir()) == [source]


def test_a_plan_whose_waypoint_and_home_both_lie_outside_has_no_start(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """GIVEN the harbour plan with its first waypoint moved onto the pier and its home on the
    quay WHEN it is imported THEN exit 2 naming both candidates and why each fails."""
    plan = json.loads((FIXTURES / "harbour.plan").read_text())
    pier = plan["geoFence"]["polygons"][0]["polygon"]
    inside_pier = [sum(p[0] for p in pier) / 4, sum(p[1] for p in pier) / 4]
    plan["mission"]["items"][0]["params"][4:6] = inside_pier
    source = tmp_path / "quay.plan"
    source.write_text(json.dumps(plan))
    code, _, stderr = run_import(capsys, source, tmp_path / "m.toml")
    home = plan["mission"]["plannedHomePosition"]
    assert code == 2
    assert stderr == (
        f"auh-mission: error: {source}: no start: mission.items[0] (lat {inside_pier[0]}, "
        f"lon {inside_pier[1]}) inside no-go zone 'geoFence.polygons[0]'; "
        f"mission.plannedHomePosition (lat {home[0]}, lon {home[1]}) outside the area\n"
    )


def test_bad_files_and_arguments_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """GIVEN a file of an unknown suffix, a plan that is not a plan, and a bad --overlap
    WHEN each is imported
    THEN each exits 2 naming the file or the option."""
    (tmp_path / "a.shp").write_text("")
    assert run_import(capsys, tmp_path / "a.shp", tmp_path / "m.toml")[2] == (
        f"auh-mission: error: {tmp_path / 'a.shp'}: unknown format '.shp' (expected one of "
        ".geojson, .json, .kml, .plan)\n"
    )
    (tmp_path / "x.plan").write_text('{"fileType": "Mission"}')
    assert run_import(capsys, tmp_path / "x.plan", tmp_path / "m.toml")[2] == (
        f'auh-mission: error: {tmp_path / "x.plan"}: not a QGC plan (fileType must be "Plan")\n'
    )
    source = write_geojson(tmp_path / "ok.geojson", polygon(ring(SQUARE)))
    code, _, stderr = run_import(capsys, source, tmp_path / "m.toml", "--overlap", "1.5")
    assert (code, stderr) == (2, "auh-mission: error: --overlap: must be in [0, 1), got 1.5\n")
    assert not (tmp_path / "m.toml").exists()
