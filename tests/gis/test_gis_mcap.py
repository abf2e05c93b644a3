"""The MCAP log: read back with mcap's own reader, every Foxglove message checked against the
Foxglove JSON schema its channel names, topics, counts and mission-time order."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest
from geo_helpers import FIXTURES
from mcap.reader import make_reader
from run_fixture import make_run_dir

from gis.cli import main
from gis.mcaplog import POSE_PERIOD_S

TYPES = {"object": dict, "array": list, "string": str, "boolean": bool}


def conforms(value: Any, schema: dict[str, Any], where: str = "") -> list[str]:
    """The ways ``value`` breaks ``schema`` (the JSON Schema subset Foxglove's schemas use:
    type, properties, items, oneOf of consts)."""
    if "oneOf" in schema:
        consts = [option.get("const") for option in schema["oneOf"]]
        return [] if value in consts else [f"{where}: {value!r} not one of {consts}"]
    kind = schema.get("type")
    if kind in ("number", "integer"):
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        ok = ok and (kind == "number" or isinstance(value, int)) and math.isfinite(value)
        return [] if ok else [f"{where}: {value!r} is not a finite {kind}"]
    if kind in TYPES and not isinstance(value, TYPES[kind]):
        return [f"{where}: {type(value).__name__} is not {kind}"]
    problems = []
    if kind == "object":
        properties = schema.get("properties", {})
        for key, item in value.items():
            if key not in properties:
                problems.append(f"{where}.{key}: not in the schema")
            else:
                problems += conforms(item, properties[key], f"{where}.{key}")
    if kind == "array":
        for i, item in enumerate(value):
            problems += conforms(item, schema.get("items", {}), f"{where}[{i}]")
    return problems


@pytest.fixture(scope="module")
def log(tmp_path_factory: pytest.TempPathFactory) -> dict:
    root = tmp_path_factory.mktemp("mcap")
    argv = ["import", str(FIXTURES / "harbour.plan"), "--swath", "5"]
    assert main([*argv, "-o", str(root / "harbour.toml")]) == 0
    run = make_run_dir(root / "harbour.toml", root / "run")
    assert main(["export", str(root / "run"), "--mcap", str(root / "run.mcap")]) == 0
    messages = []
    with open(root / "run.mcap", "rb") as handle:
        reader = make_reader(handle)
        summary = reader.get_summary()
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            messages.append((schema, channel, message, json.loads(message.data)))
    return {"run": run, "messages": messages, "summary": summary}


def _topic(log: dict, topic: str) -> list[dict]:
    return [payload for _, channel, _, payload in log["messages"] if channel.topic == topic]


def test_topics_schemas_and_order(log: dict) -> None:
    """GIVEN the exported MCAP WHEN it is read back THEN every topic has its schema, every
    Foxglove message conforms to it, and the messages run in mission-time order."""
    channels = {
        c.topic: log["summary"].schemas[c.schema_id].name for c in log["summary"].channels.values()
    }
    assert channels == {
        "/vehicle/pose": "foxglove.PoseInFrame",
        "/vehicle/track": "foxglove.PosesInFrame",
        "/vehicle/fix": "foxglove.LocationFix",
        "/scene": "foxglove.SceneUpdate",
        "/sonar/fan": "foxglove.LaserScan",
        "/b1/log": "foxglove.Log",
        "/b2/log": "foxglove.Log",
        "/decisions": "auh.Decision",
        "/mode": "auh.Mode",
    }
    times = [message.log_time for _, _, message, _ in log["messages"]]
    assert times == sorted(times)
    for schema, channel, message, payload in log["messages"]:
        assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
        if schema.name.startswith("foxglove."):
            assert conforms(payload, json.loads(schema.data), channel.topic) == []
            stamp = payload.get("timestamp") or payload["entities"][0]["timestamp"]
            assert stamp["sec"] * 10**9 + stamp["nsec"] == message.log_time


def test_counts_match_the_run(log: dict) -> None:
    run = log["run"]
    track = run["track"]
    poses = _topic(log, "/vehicle/pose")
    duration = 0.1 * len(track)
    assert abs(len(poses) - duration / POSE_PERIOD_S) <= 2
    assert len(_topic(log, "/vehicle/fix")) == len(poses)
    (fan,) = _topic(log, "/sonar/fan")
    assert len(fan["ranges"]) == run["fan"]
    assert sum(fan["intensities"]) == 15  # every other ping of the fan echoed
    assert math.degrees(fan["end_angle"] - fan["start_angle"]) == pytest.approx(28.0)
    assert [d["desired_heading_deg"] for d in _topic(log, "/decisions")] == [90.0, None]
    assert [m["mode"] for m in _topic(log, "/mode")] == ["cruise", "sweep", "cruise"]
    b1 = _topic(log, "/b1/log")
    assert [(m["level"], m["timestamp"]["sec"]) for m in b1] == [(2, 0), (2, 10), (3, 12), (2, 12)]
    assert len(_topic(log, "/b2/log")) == 1
    scene = _topic(log, "/scene")
    first = [e["id"] for e in scene[0]["entities"]]
    assert first == ["area", "nogo/geoFence.polygons[0]", "plan"]
    pieces = [e for update in scene[1:] for e in update["entities"] if e["id"].startswith("track")]
    drawn = sum(len(e["lines"][0]["points"]) - 1 for e in pieces)
    assert drawn == len(track) - 1  # the pieces join end to end, every step drawn once
    assert [e["id"] for e in scene[-1]["entities"]] == ["attempted/0"]


def test_sil_run_without_a_datum_still_writes_mcap(tmp_path: Path, log: dict) -> None:
    """GIVEN a run without a datum WHEN it is exported to MCAP THEN it is written without the
    WGS84 fix, everything else as before."""
    run_dir = tmp_path / "run"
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
    make_run_dir(tmp_path / "m.toml", run_dir)
    (run_dir / "mission.toml").unlink()
    assert main(["export", str(run_dir), "--mcap", str(tmp_path / "a.mcap")]) == 0
    with open(tmp_path / "a.mcap", "rb") as handle:
        topics = {c.topic for c in make_reader(handle).get_summary().channels.values()}
    assert "/vehicle/fix" not in topics and "/vehicle/pose" in topics
