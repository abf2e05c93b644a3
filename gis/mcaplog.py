"""A run as one MCAP file that Foxglove shows without plugins, timestamped by the mission clock.

Channels, all JSON; the Foxglove ones carry Foxglove's own JSON schemas (``gis/foxglove/``, from
github.com/foxglove/schemas, MIT), so Foxglove's 3D, Map, Log and Plot panels read them as they
are. Frame ``world``: x east, y north, z up, metres from the datum's origin.

========================  =========================  ===========================================
topic                     schema                     what
========================  =========================  ===========================================
``/vehicle/pose``         ``foxglove.PoseInFrame``   B1's pose, every :data:`POSE_PERIOD_S`
``/vehicle/track``        ``foxglove.PosesInFrame``  the whole flown track, once at the end
``/vehicle/fix``          ``foxglove.LocationFix``   the pose in WGS84 (only with a datum)
``/scene``                ``foxglove.SceneUpdate``   area, no-go zones, obstacles, plan (at the
                                                     start), the track as it grows (every
                                                     :data:`TRACK_PERIOD_S`), attempted waypoints
``/sonar/fan``            ``foxglove.LaserScan``     one per sweep fan (no echo: the maximum
                                                     range with intensity 0)
``/b1/log``, ``/b2/log``  ``foxglove.Log``           the logs' lines (B2's at t = 0: its lines
                                                     carry no mission time)
``/decisions``            ``auh.Decision``           each DECIDE and B2's answer, with the VFH+
                                                     histograms where B1 recorded them
``/mode``                 ``auh.Mode``               the pilot's mode, at each change
========================  =========================  ===========================================

Messages are written in mission-time order.
"""

from __future__ import annotations

import bisect
import itertools
import json
import math
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from mcap.writer import Writer

from gis.area import LonLat
from gis.output import write_atomically
from gis.projection import Projection
from gis.rundir import Echo, Point, RunGeometry, load_run_dir

SCHEMA_DIR = Path(__file__).with_name("foxglove")
FRAME = "world"
POSE_PERIOD_S = 0.5
"""The pose topic's spacing: 4 cm of path at survey speed, and an hours-long run stays small."""
TRACK_PERIOD_S = 10.0
"""Each track piece in the scene covers this much of the mission."""
SWEEP_MODES = ("survey", "sweep", "blocked")
"""The pilot's modes whose pings sweep a fan."""
FAN_MAX_PINGS = 360
FAN_MAX_MOVE_M = 1.0
LEVELS = {"DEBUG": 1, "INFO": 2, "WARNING": 3, "ERROR": 4, "CRITICAL": 5}
MISSION_TIME = re.compile(r"\bt_s=([0-9]+(?:\.[0-9]+)?)")

Message = tuple[float, str, dict[str, Any]]
"""(mission seconds, topic, payload)."""

DECISION_SCHEMA = {
    "title": "auh.Decision",
    "description": "One DECIDE of B1 and B2's answer (decisions.csv), with the VFH+ stage "
    "histograms where B1 recorded them (histograms.jsonl)",
    "type": "object",
}
MODE_SCHEMA = {"title": "auh.Mode", "description": "The pilot's mode", "type": "object"}


def _time(t_s: float) -> dict[str, int]:
    ns = max(0, round(t_s * 1e9))
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _pose(x: float, y: float, heading_deg: float = 0.0) -> dict[str, Any]:
    """A foxglove.Pose; heading clockwise from north becomes a yaw counter-clockwise from x."""
    yaw = math.radians(90.0 - heading_deg)
    return {
        "position": {"x": x, "y": y, "z": 0.0},
        "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(yaw / 2), "w": math.cos(yaw / 2)},
    }


def _line(points: list[Point], loop: bool, color: tuple[float, ...], thickness: float) -> dict:
    r, g, b, a = color
    return {
        "type": 1 if loop else 0,
        "pose": _pose(0.0, 0.0, 90.0),
        "thickness": thickness,
        "scale_invariant": True,
        "points": [{"x": x, "y": y, "z": 0.0} for x, y in points],
        "color": {"r": r, "g": g, "b": b, "a": a},
        "colors": [],
        "indices": [],
    }


def _entity(t_s: float, entity_id: str, lines: list[dict]) -> dict[str, Any]:
    empty: list[Any] = []
    return {
        "timestamp": _time(t_s),
        "frame_id": FRAME,
        "id": entity_id,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": False,
        "metadata": empty,
        "arrows": empty,
        "cubes": empty,
        "spheres": empty,
        "cylinders": empty,
        "lines": lines,
        "triangles": empty,
        "texts": empty,
        "models": empty,
    }


def scene_messages(run: RunGeometry) -> Iterator[Message]:
    """The fixed layers at the start, the track as it grows, the attempted waypoints at the end."""
    entities = [_entity(0.0, "area", [_line(list(run.area), True, (1, 1, 1, 1), 3)])]
    entities += [
        _entity(0.0, f"nogo/{name}", [_line(list(zone), True, (1, 0.2, 0.2, 1), 3)])
        for name, zone in run.nogo
    ]
    entities += [
        _entity(0.0, f"obstacle/{i}", [_line(list(o), True, (0.6, 0.6, 0.6, 1), 2)])
        for i, o in enumerate(run.obstacles)
    ]
    if len(run.waypoints) >= 2:
        entities.append(
            _entity(0.0, "plan", [_line(list(run.waypoints), False, (0.3, 0.5, 1, 1), 2)])
        )
    yield 0.0, "/scene", {"deletions": [], "entities": entities}
    t, track = run.trajectory.t_s.tolist(), run.track
    start = 0
    while start < len(track) - 1:
        end = bisect.bisect_right(t, t[start] + TRACK_PERIOD_S, lo=start + 1)
        end = min(max(end, start + 2), len(track))
        piece = _entity(
            t[end - 1],
            f"track/{t[start]:.1f}",
            [_line(track[start:end], False, (0.2, 1, 0.4, 1), 2)],
        )
        yield t[end - 1], "/scene", {"deletions": [], "entities": [piece]}
        start = end - 1
    if run.attempted:
        end_t = t[-1] if t else 0.0
        marks = [
            _entity(
                end_t,
                f"attempted/{i}",
                [
                    _line(
                        [(x - 1, y - 1), (x + 1, y + 1), (x, y), (x - 1, y + 1), (x + 1, y - 1)],
                        False,
                        (1, 0.6, 0, 1),
                        3,
                    )
                ],
            )
            for i, (x, y) in enumerate(run.attempted)
        ]
        yield end_t, "/scene", {"deletions": [], "entities": marks}


def pose_messages(run: RunGeometry) -> Iterator[Message]:
    traj = run.trajectory
    projection = Projection(run.datum) if run.datum is not None else None
    last = -math.inf
    t, x, y, h = (
        traj.t_s.tolist(),
        traj.x_m.tolist(),
        traj.y_m.tolist(),
        traj.heading_deg.tolist(),
    )
    for i in range(len(t)):
        if t[i] - last < POSE_PERIOD_S - 1e-9 and i != len(t) - 1:
            continue
        last = t[i]
        yield (
            t[i],
            "/vehicle/pose",
            {"timestamp": _time(t[i]), "frame_id": FRAME, "pose": _pose(x[i], y[i], h[i])},
        )
        if projection is not None:
            lon, lat = projection.to_lonlat([(x[i], y[i])])[0]
            yield (
                t[i],
                "/vehicle/fix",
                {
                    "timestamp": _time(t[i]),
                    "frame_id": FRAME,
                    "latitude": lat,
                    "longitude": lon,
                    "altitude": 0.0,
                    "position_covariance": [0.0] * 9,
                    "position_covariance_type": 0,
                },
            )
    if t:
        poses = [_pose(px, py, ph) for px, py, ph in zip(x, y, h, strict=True)][
            :: max(1, len(t) // 5000)
        ]
        yield (
            t[-1],
            "/vehicle/track",
            {"timestamp": _time(t[-1]), "frame_id": FRAME, "poses": poses},
        )


def fans(run: RunGeometry) -> list[list[Echo]]:
    """The pings of each sweep fan: consecutive pings in a sweeping mode, split where the
    vehicle moved more than :data:`FAN_MAX_MOVE_M` or after :data:`FAN_MAX_PINGS`."""
    traj = run.trajectory
    times = traj.t_s.tolist()
    out: list[list[Echo]] = []
    current: list[Echo] = []
    for echo in run.pings:
        k = min(len(times) - 1, bisect.bisect_left(times, echo.t_s - 1e-6))
        sweeping = bool(times) and traj.mode[k] in SWEEP_MODES
        if current and (
            not sweeping
            or len(current) >= FAN_MAX_PINGS
            or echo.t_s - current[-1].t_s > 1.0
            or math.dist((echo.x_m, echo.y_m), (current[0].x_m, current[0].y_m)) > FAN_MAX_MOVE_M
        ):
            out.append(current)
            current = []
        if sweeping:
            current.append(echo)
    if current:
        out.append(current)
    return out


def laser_scan(fan: list[Echo], max_range_m: float) -> dict[str, Any]:
    """A foxglove.LaserScan of one fan: bearings on a uniform grid of the fan's step."""
    angles = sorted({round(90.0 - e.bearing_deg, 6) % 360.0 for e in fan})
    # Unwrap across 0/360 so a fan through east stays one interval.
    gaps = [(angles[(i + 1) % len(angles)] - a) % 360.0 for i, a in enumerate(angles)]
    first = angles[(gaps.index(max(gaps)) + 1) % len(angles)] if len(angles) > 1 else angles[0]
    offsets = sorted(((a - first) % 360.0) for a in angles)
    diffs = [b - a for a, b in itertools.pairwise(offsets) if b - a > 1e-6]
    step = max(0.5, min(diffs)) if diffs else 1.0
    n = round(offsets[-1] / step) + 1
    ranges = [max_range_m] * n
    intensities = [0.0] * n
    for e in fan:
        k = round(((90.0 - e.bearing_deg - first) % 360.0) / step)
        if 0 <= k < n and e.range_m is not None:
            ranges[k] = min(e.range_m, ranges[k]) if intensities[k] else e.range_m
            intensities[k] = 1.0
    return {
        "timestamp": _time(fan[-1].t_s),
        "frame_id": FRAME,
        "pose": _pose(fan[0].x_m, fan[0].y_m, 90.0),
        "start_angle": math.radians(first),
        "end_angle": math.radians(first + step * (n - 1)),
        "ranges": ranges,
        "intensities": intensities,
    }


def fan_messages(run: RunGeometry, max_range_m: float) -> Iterator[Message]:
    for fan in fans(run):
        yield fan[-1].t_s, "/sonar/fan", laser_scan(fan, max_range_m)


def log_messages(run: RunGeometry) -> Iterator[Message]:
    """Each log line, at the latest mission time a B1 line named before it (``t_s=``)."""
    for board, lines in run.logs.items():
        t_s = 0.0
        for line in lines:
            found = MISSION_TIME.search(line)
            if found and board == "b1":
                t_s = float(found.group(1))
            parts = line.split(" ", 2)
            level = LEVELS.get(parts[1], 0) if len(parts) > 2 else 0
            message = parts[2] if len(parts) > 2 and level else line
            yield (
                t_s,
                f"/{board}/log",
                {
                    "timestamp": _time(t_s),
                    "level": level,
                    "message": message,
                    "name": f"auh-{board}",
                    "file": f"{board}.log",
                    "line": 0,
                },
            )


def decision_messages(run: RunGeometry) -> Iterator[Message]:
    d = run.decisions
    if d is not None:
        histograms = {int(h["seq"]): h for h in run.histograms if "seq" in h}
        for i in range(len(d)):
            seq = int(d.seq[i])
            answer = float(d.answer_heading_deg[i])
            payload: dict[str, Any] = {
                "seq": seq,
                "t_s": float(d.t_s[i]),
                "x_m": float(d.x_m[i]),
                "y_m": float(d.y_m[i]),
                "heading_deg": float(d.heading_deg[i]),
                "target_x_m": float(d.target_x_m[i]),
                "target_y_m": float(d.target_y_m[i]),
                "desired_heading_deg": None if math.isnan(answer) else answer,
                "mode": d.mode[i],
            }
            hist = histograms.get(seq)
            if hist is not None:
                payload["histograms"] = {
                    k: hist[k] for k in ("primary", "binary", "masked") if k in hist
                }
            yield float(d.t_s[i]), "/decisions", payload
    traj = run.trajectory
    previous = None
    for i, mode in enumerate(traj.mode):
        if mode != previous:
            previous = mode
            yield float(traj.t_s[i]), "/mode", {"t_s": float(traj.t_s[i]), "mode": mode}


SCHEMAS = {
    "/vehicle/pose": "PoseInFrame",
    "/vehicle/track": "PosesInFrame",
    "/vehicle/fix": "LocationFix",
    "/scene": "SceneUpdate",
    "/sonar/fan": "LaserScan",
    "/b1/log": "Log",
    "/b2/log": "Log",
}


def run_messages(run: RunGeometry, max_range_m: float = 15.0) -> list[Message]:
    """Every message of the run, in mission-time order (ties keep their topic's order)."""
    messages = [
        *scene_messages(run),
        *pose_messages(run),
        *fan_messages(run, max_range_m),
        *log_messages(run),
        *decision_messages(run),
    ]
    return sorted(messages, key=lambda m: m[0])


def mcap_bytes(run: RunGeometry, max_range_m: float = 15.0) -> bytes:
    """The MCAP file of a run."""
    import io

    buffer = io.BytesIO()
    writer = Writer(buffer)
    writer.start(profile="", library="auh-mission")
    schema_ids: dict[str, int] = {}
    channel_ids: dict[str, int] = {}

    def channel(topic: str) -> int:
        if topic not in channel_ids:
            if topic in SCHEMAS:
                name = f"foxglove.{SCHEMAS[topic]}"
                data = (SCHEMA_DIR / f"{SCHEMAS[topic]}.json").read_bytes()
            else:
                schema = DECISION_SCHEMA if topic == "/decisions" else MODE_SCHEMA
                name, data = str(schema["title"]), json.dumps(schema).encode()
            if name not in schema_ids:
                schema_ids[name] = writer.register_schema(name, "jsonschema", data)
            channel_ids[topic] = writer.register_channel(topic, "json", schema_ids[name])
        return channel_ids[topic]

    for sequence, (t_s, topic, payload) in enumerate(run_messages(run, max_range_m)):
        ns = max(0, round(t_s * 1e9))
        writer.add_message(channel(topic), ns, json.dumps(payload).encode(), ns, sequence)
    writer.finish()
    return buffer.getvalue()


def write_run_mcap(run_dir: Path, out: Path, origin: LonLat | None = None) -> None:
    """``auh-sil run --mcap`` and ``auh-mission export --mcap``: the run directory as MCAP
    (``/vehicle/fix`` only when the run has a datum, or an origin is given)."""
    run = load_run_dir(run_dir, origin, need_datum=False)
    max_range_m = 15.0
    sim_json = run_dir / "sim.json"
    if sim_json.exists():
        max_range_m = float(json.loads(sim_json.read_text())["sonar"]["max_range_m"])
    write_atomically(out, mcap_bytes(run, max_range_m))
