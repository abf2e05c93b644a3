"""``auh-mission export``: each file accepted by its format's own reader, its layers matching the
run, and the round trip import -> export -> import giving back the area within the projection
error."""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import geojson
import gpxpy
import pytest
from geo_helpers import FIXTURES
from run_fixture import make_run_dir
from shapely import Polygon

from controller_b1.missionfile import load_mission_file
from gis.cli import main
from gis.importer import ImportOptions, import_area
from gis.projection import Projection
from gis.readers import read_area

with warnings.catch_warnings():
    warnings.filterwarnings("ignore", message="Package `lxml` missing", category=UserWarning)
    from fastkml import kml

PLAN_TOP_KEYS = {"fileType", "geoFence", "groundStation", "mission", "rallyPoints", "version"}
PLAN_MISSION_KEYS = {
    "cruiseSpeed",
    "firmwareType",
    "hoverSpeed",
    "items",
    "plannedHomePosition",
    "vehicleType",
    "version",
}
SIMPLE_ITEM_KEYS = {"autoContinue", "command", "doJumpId", "frame", "params", "type"}
"""QGC's documented keys of a plan, its mission and a SimpleItem (QGC dev guide, Plan File
Format)."""


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory) -> dict:
    root = tmp_path_factory.mktemp("export")
    assert (
        main(
            [
                "import",
                str(FIXTURES / "harbour.plan"),
                "--swath",
                "5",
                "-o",
                str(root / "harbour.toml"),
            ]
        )
        == 0
    )
    run = make_run_dir(root / "harbour.toml", root / "run")
    out = {kind: root / f"run.{kind}" for kind in ("geojson", "plan", "kml", "gpx")}
    argv = ["export", str(root / "run")]
    for kind, path in out.items():
        argv += [f"--{kind}", str(path)]
    assert main(argv) == 0
    return {
        "root": root,
        "run": run,
        "files": out,
        "mission": load_mission_file(root / "harbour.toml"),
    }


def _hausdorff_m(exported: dict, path: Path) -> float:
    """How far the re-imported area lies from the imported one, metres in the mission's frame."""
    mission = exported["mission"]
    again = read_area(path)
    local = Projection(mission.datum).to_local(again.area.ring)
    return Polygon(local).hausdorff_distance(Polygon(mission.spec.area_points))


@pytest.mark.parametrize("kind", ["geojson", "plan", "kml"])
def test_round_trip_gives_back_the_area(exported: dict, kind: str) -> None:
    """GIVEN the harbour plan imported and a run of it exported
    WHEN the exported file is imported again
    THEN its area lies within 2 mm of the imported one (the projection error, 1e-5 m here, plus
    the millimetre rounding of the mission file) and the pier is its one no-go zone."""
    assert _hausdorff_m(exported, exported["files"][kind]) < 0.002
    again = read_area(exported["files"][kind])
    assert len(again.nogo) == 1


def test_an_exported_plan_imports_again_from_the_runs_start(exported: dict) -> None:
    """GIVEN the exported .plan, whose first item is a lane end on the area's edge
    WHEN it is imported again
    THEN the start is its planned home, the run's own start, the edge point being refused."""
    again = import_area(read_area(exported["files"]["plan"]), ImportOptions(swath_m=5.0))
    projection = Projection(exported["mission"].datum)
    home = Projection(again.mission.datum).to_lonlat(
        [(again.mission.spec.start_x_m, again.mission.spec.start_y_m)]
    )
    start = projection.to_local(home)[0]
    assert math.dist(start, exported["run"]["track"][0]) < 0.002


def test_geojson_is_valid_and_holds_every_layer(exported: dict) -> None:
    document = geojson.loads(exported["files"]["geojson"].read_text())
    assert document.is_valid, document.errors()
    roles = [f["properties"]["role"] for f in document["features"]]
    run = exported["run"]
    assert roles.count("survey") == 1 and roles.count("exclusion") == 1
    assert roles.count("plan") == 1 and roles.count("track") == 1
    assert roles.count("attempted") == len(run["attempted"]) == 1
    decisions = [f for f in document["features"] if f["properties"]["role"] == "decision"]
    assert [d["properties"]["desired_heading_deg"] for d in decisions] == [90.0, None]
    (echoes,) = [f for f in document["features"] if f["properties"]["role"] == "echoes"]
    assert len(echoes["geometry"]["coordinates"]) == run["pings"]
    uncovered = [f for f in document["features"] if f["properties"]["role"] == "uncovered"]
    # Skipping the lane end (attempted) leaves the corner beyond it uncovered, and the pier
    # itself is not free area.
    assert len(uncovered) >= 1
    assert all(f["properties"]["area_m2"] >= 1.0 for f in uncovered)


def test_plan_has_qgc_keys_and_the_lanes_as_waypoints(exported: dict) -> None:
    plan = json.loads(exported["files"]["plan"].read_text())
    assert set(plan) == PLAN_TOP_KEYS and plan["fileType"] == "Plan"
    assert set(plan["mission"]) >= PLAN_MISSION_KEYS
    items = plan["mission"]["items"]
    waypoints = exported["run"]["waypoints"]
    assert len(items) == len(waypoints)
    projection = Projection(exported["mission"].datum)
    for i, (item, waypoint) in enumerate(zip(items, waypoints, strict=True)):
        assert set(item) >= SIMPLE_ITEM_KEYS
        assert (item["type"], item["command"], item["frame"], item["doJumpId"]) == (
            "SimpleItem",
            16,
            3,
            i + 1,
        )
        assert len(item["params"]) == 7
        x, y = projection.to_local([(item["params"][5], item["params"][4])])[0]
        assert math.dist((x, y), waypoint) < 0.001
    fences = plan["geoFence"]["polygons"]
    assert [f["inclusion"] for f in fences] == [True, False]


def test_kml_reads_back_with_fastkml(exported: dict) -> None:
    document = kml.KML.from_string(exported["files"]["kml"].read_bytes())
    (doc,) = document.features
    names = [folder.name for folder in doc.features]
    assert names == [
        "survey",
        "plan",
        "track",
        "attempted waypoints",
        "decisions",
        "uncovered",
        "echoes",
    ]
    (area,) = doc.features[0].features
    assert len(list(area.geometry.interiors)) == 1
    assert len(doc.features[4].features) == 2


def test_gpx_parses_with_gpxpy(exported: dict) -> None:
    gpx = gpxpy.parse(exported["files"]["gpx"].read_text())
    run = exported["run"]
    assert len(gpx.routes[0].points) == len(run["waypoints"])
    assert len(gpx.waypoints) == 1
    points = gpx.tracks[0].segments[0].points
    assert 2 <= len(points) <= len(run["track"])
    projection = Projection(exported["mission"].datum)
    first = projection.to_local([(points[0].longitude, points[0].latitude)])[0]
    assert math.dist(first, run["track"][0]) < 0.001


def test_a_run_without_a_datum_says_so(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    """GIVEN a run flown from a scenario in local metres (no mission.toml)
    WHEN it is exported without --origin, then with it
    THEN the first exits 2 saying there is no datum, the second writes the file."""
    exported_root = tmp_path / "x"
    assert (
        main(
            [
                "import",
                str(FIXTURES / "harbour.plan"),
                "--swath",
                "5",
                "-o",
                str(tmp_path / "m.toml"),
            ]
        )
        == 0
    )
    make_run_dir(tmp_path / "m.toml", exported_root)
    (exported_root / "mission.toml").unlink()
    capsys.readouterr()
    code = main(["export", str(exported_root), "--geojson", str(tmp_path / "a.geojson")])
    assert code == 2
    assert capsys.readouterr().err == (
        f"auh-mission: error: {exported_root}: no datum (no mission.toml: the run was flown in "
        "local metres only); give --origin LAT,LON to place its (0, 0)\n"
    )
    assert not (tmp_path / "a.geojson").exists()
    code = main(
        [
            "export",
            str(exported_root),
            "--origin",
            "59.41,10.49",
            "--geojson",
            str(tmp_path / "a.geojson"),
        ]
    )
    assert code == 0 and geojson.loads((tmp_path / "a.geojson").read_text()).is_valid
