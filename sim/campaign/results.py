"""A campaign's files: ``campaign.json`` (its parameters, checked on resume), one
``missions/<id>/result.json`` per mission (written by rename, so a mission is either complete or
not there), and ``campaign.csv`` (one row per mission, in the plan's order)."""

from __future__ import annotations

import csv
import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from protocol.tomlconf import ConfigError
from sim.campaign.mission import COLUMNS

CAMPAIGN_FILE = "campaign.json"
RESULT_FILE = "result.json"
CSV_FILE = "campaign.csv"
SUMMARY_FILE = "summary.json"
MISSIONS_DIR = "missions"


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename: a reader (or a resume
    after SIGKILL) sees the old file or the whole new one, never half of it."""
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    with open(tmp, "w", encoding="utf-8") as handle:
        handle.write(text)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)


def dumps(data: Any) -> str:
    return json.dumps(data, indent=2, sort_keys=True, allow_nan=False) + "\n"


def mission_dir(out: Path, mission_id: str) -> Path:
    return out / MISSIONS_DIR / mission_id


def start(out: Path, parameters: Mapping[str, Any]) -> None:
    """Create ``out`` with its ``campaign.json``, or check that the one there was made by the
    same campaign (same missions, profile and settings); a different one is a
    :class:`ConfigError` naming what differs."""
    path = out / CAMPAIGN_FILE
    if path.exists():
        try:
            previous = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise ConfigError(f"{path}: unreadable ({exc}); not resuming into it") from None
        if previous != dict(parameters):
            keys = sorted(
                k for k in set(previous) | set(parameters) if previous.get(k) != parameters.get(k)
            )
            raise ConfigError(
                f"{out}: made by a different campaign command (differs in: {', '.join(keys)}); "
                "give another --out, or run the command that made it to resume it"
            )
        return
    if out.exists() and any(out.iterdir()):
        raise ConfigError(f"{out}: exists, is not empty and holds no {CAMPAIGN_FILE}")
    (out / MISSIONS_DIR).mkdir(parents=True, exist_ok=True)
    write_atomic(path, dumps(dict(parameters)))


def load_result(out: Path, mission_id: str) -> dict[str, Any] | None:
    """A complete mission's result, or None if it has none (not flown, or cut short)."""
    path = mission_dir(out, mission_id) / RESULT_FILE
    try:
        result: dict[str, Any] = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return None
    return result


def save_result(out: Path, mission_id: str, result: Mapping[str, Any]) -> None:
    """Record a mission as complete: the last thing written for it."""
    write_atomic(mission_dir(out, mission_id) / RESULT_FILE, dumps(dict(result)))


def save_files(out: Path, mission_id: str, files: Mapping[str, bytes]) -> None:
    """A remote mission's files, into its (emptied) directory."""
    directory = mission_dir(out, mission_id)
    directory.mkdir(parents=True, exist_ok=True)
    for old in directory.iterdir():
        if old.is_file():
            old.unlink()
    for name, data in files.items():
        (directory / Path(name).name).write_bytes(data)


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def write_csv(path: Path, rows: Sequence[Mapping[str, Any]]) -> None:
    """``campaign.csv``: :data:`sim.campaign.mission.COLUMNS`; empty cells for the figures of a
    mission that was not scored; floats in full (``repr``), so rows compare exactly."""
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    with open(tmp, "w", encoding="utf-8", newline="") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(COLUMNS)
        for row in rows:
            writer.writerow([_cell(row.get(column)) for column in COLUMNS])
    os.replace(tmp, path)


def read_csv(path: Path) -> list[dict[str, str]]:
    """``campaign.csv`` as strings, one dict per row."""
    with open(path, encoding="utf-8", newline="") as handle:
        return list(csv.DictReader(handle))
