"""Mission progress that survives a B1 restart: which waypoint the vehicle was on, which are
reached or attempted, and where the vehicle was.

Written atomically (a temporary file in the same directory, fsync, rename, fsync of the
directory), so a kill at any moment leaves either the old record or the new one, never a torn
file. A record is bound to its mission by a fingerprint of the waypoints: a record of another
mission, or one that does not parse, is refused with a message saying so, and the mission starts
over only when the user asks for it (``auh-b1 --fresh``).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from controller_b1.mission import Progress


def _sha256(data: bytes) -> Any:
    """SHA-256 from CPython's own implementation where it has one (3.10 and 3.11, the boards'
    Pythons): ``hashlib`` loads OpenSSL's libcrypto, about 3.5 MB of B1's resident memory for one
    digest per mission. The digest is the same either way."""
    try:
        from _sha256 import sha256  # type: ignore[import-not-found]
    except ImportError:
        from hashlib import sha256
    return sha256(data)


FORMAT = "auh-b1-progress"
VERSION = 1
FILE_NAME = "progress.json"


class ProgressError(ValueError):
    """A progress record that cannot be used; the message names the file and the problem."""


@dataclass(frozen=True)
class Saved:
    """A persisted record: the mission's progress and the vehicle's last pose and time."""

    progress: Progress
    pose: tuple[float, float, float]
    t_s: float


def fingerprint(name: str, waypoints: tuple[tuple[float, float], ...]) -> str:
    """Identifies a mission by its name and its waypoints (to the millimetre)."""
    text = name + ";" + ";".join(f"{x:.3f},{y:.3f}" for x, y in waypoints)
    return _sha256(text.encode()).hexdigest()[:16]


def encode(saved: Saved, mission_id: str) -> bytes:
    p = saved.progress
    record: dict[str, Any] = {
        "format": FORMAT,
        "version": VERSION,
        "mission": mission_id,
        "index": p.index,
        "reached": list(p.reached),
        "attempted": list(p.attempted),
        "leg_started_s": p.leg_started_s,
        "leg_from": list(p.leg_from),
        "pose": list(saved.pose),
        "t_s": saved.t_s,
    }
    return (json.dumps(record, sort_keys=True) + "\n").encode()


def write(path: Path, saved: Saved, mission_id: str) -> None:
    """Replace ``path`` atomically with this record."""
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(temporary, "wb") as handle:
        handle.write(encode(saved, mission_id))
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(temporary, path)
    directory = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(directory)
    finally:
        os.close(directory)


def _number(record: dict[str, Any], key: str, source: str) -> float:
    value = record.get(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ProgressError(f"{source}: {key}: expected a number, got {value!r}")
    return float(value)


def _indices(record: dict[str, Any], key: str, source: str, count: int) -> tuple[int, ...]:
    value = record.get(key)
    if not isinstance(value, list) or not all(
        isinstance(i, int) and not isinstance(i, bool) and 0 <= i < count for i in value
    ):
        raise ProgressError(f"{source}: {key}: expected waypoint indices below {count}")
    return tuple(value)


def _pair(record: dict[str, Any], key: str, source: str, size: int) -> tuple[float, ...]:
    value = record.get(key)
    if not isinstance(value, list) or len(value) != size:
        raise ProgressError(f"{source}: {key}: expected {size} numbers, got {value!r}")
    return tuple(_number({key: v}, key, source) for v in value)


def read(path: Path, mission_id: str, waypoint_count: int) -> Saved | None:
    """The record at ``path`` (None when there is none). Raises ProgressError for a corrupt or
    foreign record."""
    source = str(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        return None
    try:
        record = json.loads(data)
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ProgressError(f"{source}: corrupt progress record ({exc})") from None
    if not isinstance(record, dict) or record.get("format") != FORMAT:
        raise ProgressError(f"{source}: not a B1 progress record")
    if record.get("version") != VERSION:
        raise ProgressError(
            f"{source}: progress version {record.get('version')!r}, this B1 reads {VERSION}"
        )
    if record.get("mission") != mission_id:
        raise ProgressError(
            f"{source}: progress of another mission ({record.get('mission')!r}, this mission is "
            f"{mission_id!r}); start over with --fresh"
        )
    index = record.get("index")
    if not isinstance(index, int) or isinstance(index, bool) or not 0 <= index <= waypoint_count:
        raise ProgressError(f"{source}: index: expected 0..{waypoint_count}, got {index!r}")
    reached = _indices(record, "reached", source, waypoint_count)
    attempted = _indices(record, "attempted", source, waypoint_count)
    if sorted(reached + attempted) != list(range(index)):
        raise ProgressError(f"{source}: reached and attempted do not add up to index {index}")
    leg_from = _pair(record, "leg_from", source, 2)
    pose = _pair(record, "pose", source, 3)
    progress = Progress(
        index,
        reached,
        attempted,
        _number(record, "leg_started_s", source),
        (leg_from[0], leg_from[1]),
    )
    return Saved(progress, (pose[0], pose[1], pose[2]), _number(record, "t_s", source))
