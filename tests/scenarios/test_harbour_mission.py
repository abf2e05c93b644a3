"""End to end in world coordinates: a QGC plan over a real harbour (300 x 200 m at Horten, one
geofence exclusion: the pier) is imported, flown in SIL with both real processes, and exported to
GeoJSON, .plan, KML, GPX and MCAP, each read back by its own format's reader."""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import geojson
import gpxpy
import pytest
from mcap.reader import make_reader
from shapely import Point, Polygon
from silrun import fly

from controller_b1.missionfile import load_mission_file
from gis.cli import main as mission_main
from gis.projection import Projection
from gis.readers import read_area
from gis.rundir import load_run_dir

with warnings.catch_warnings():
    warnings.filterwarnings("ignore", message="Package `lxml` missing", category=UserWarning)
    from fastkml import kml

FIXTURE = Path(__file__).resolve().parent.parent / "gis" / "fixtures" / "harbour.plan"

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def harbour(tmp_path_factory: pytest.TempPathFactory) -> dict:
    root = tmp_path_factory.mktemp("harbour")
    mission = root / "harbour.toml"
    # A 10 m swath (lanes 16 m apart) halves the flight against 5 m; the geometry is the same.
    assert mission_main(["import", str(FIXTURE), "--swath", "10", "-o", str(mission)]) == 0
    run = fly([str(mission), "--no-plots", "--mcap"], root / "run")
    run.require_ok()
    out = {kind: root / f"harbour.{kind}" for kind in ("geojson", "plan", "kml", "gpx")}
    argv = ["export", str(root / "run")]
    for kind, path in out.items():
        argv += [f"--{kind}", str(path)]
    assert mission_main(argv) == 0
    return {"root": root, "mission": load_mission_file(mission), "run": run, "files": out}


def test_the_flown_run_keeps_its_mission_and_senses_the_pier(harbour: dict) -> None:
    """GIVEN the harbour flown from its mission file
    WHEN the run directory is read
    THEN it holds the mission file with its datum, the mission completes, and the sonar's echoes
    off the pier (the known no-go zone, an obstacle in the simulated world) lie on its edge."""
    run_dir = harbour["root"] / "run"
    assert load_mission_file(run_dir / "mission.toml") == harbour["mission"]
    report = harbour["run"].report
    assert report["completed"] is True
    assert report["coverage_fraction"] > 0.9
    geometry = load_run_dir(run_dir)
    (pier,) = geometry.nogo
    edge = Polygon(pier[1]).exterior
    near_pier = [p for p in geometry.echo_points() if edge.distance(Point(p)) < 5.0]
    assert len(near_pier) > 50
    assert max(edge.distance(Point(p)) for p in near_pier) < 0.05


def test_every_export_passes_its_reader_and_gives_back_the_area(harbour: dict) -> None:
    files = harbour["files"]
    mission = harbour["mission"]
    document = geojson.loads(files["geojson"].read_text())
    assert document.is_valid, document.errors()
    plan = json.loads(files["plan"].read_text())
    assert plan["fileType"] == "Plan" and plan["version"] == 1
    record = json.loads((harbour["root"] / "run" / "mission.json").read_text())
    assert len(plan["mission"]["items"]) == len(record["waypoints"])
    assert all(i["command"] == 16 and i["frame"] == 3 for i in plan["mission"]["items"])
    (doc,) = kml.KML.from_string(files["kml"].read_bytes()).features
    assert doc.name == "harbour"
    gpx = gpxpy.parse(files["gpx"].read_text())
    assert len(gpx.routes[0].points) == len(record["waypoints"])
    projection = Projection(mission.datum)
    for kind in ("geojson", "plan", "kml"):
        again = read_area(files[kind])
        area = Polygon(projection.to_local(again.area.ring))
        assert area.hausdorff_distance(Polygon(mission.spec.area_points)) < 0.002, kind
        assert len(again.nogo) == 1, kind
    track = gpx.tracks[0].segments[0].points
    end = projection.to_local([(track[-1].longitude, track[-1].latitude)])[0]
    trajectory = harbour["run"].trajectory()
    assert math.dist(end, (trajectory.x_m[-1], trajectory.y_m[-1])) < 0.001


def test_the_mcap_of_the_run_reads_back_in_order(harbour: dict) -> None:
    with open(harbour["root"] / "run" / "run.mcap", "rb") as handle:
        reader = make_reader(handle)
        summary = reader.get_summary()
        counts = {
            summary.channels[k].topic: v
            for k, v in summary.statistics.channel_message_counts.items()
        }
        times, with_histograms = [], 0
        for _, channel, message in reader.iter_messages(log_time_order=False):
            times.append(message.log_time)
            if channel.topic == "/decisions":
                with_histograms += "histograms" in json.loads(message.data)
    assert times == sorted(times)
    report = harbour["run"].report
    assert times[-1] == pytest.approx(report["mission_time_s"] * 1e9, abs=0.2e9)
    assert counts["/decisions"] == report["decisions"]
    recorded = (harbour["root"] / "run" / "histograms.jsonl").read_text().splitlines()
    assert with_histograms == len(recorded) > 0
    assert counts["/sonar/fan"] > 0 and counts["/vehicle/fix"] == counts["/vehicle/pose"]
    assert counts["/vehicle/track"] == 1 and counts["/b1/log"] > 10
