"""B1's telemetry and the simulator's truth, read back from a run's telemetry directory.

The files (written by :class:`controller_b1.telemetry.Telemetry` and the sim backend):
``trajectory.csv`` (one row per control step), ``decisions.csv`` (one row per DECIDE),
``histograms.jsonl`` (stage histograms of the first decisions of each avoidance), ``mission.json``
(B1's summary), ``truth.json`` (the simulator's ground truth: collisions, clearance), ``sim.json``
(how the simulator flew it: profile and settings; absent in runs older than profiles) and, when
B1 flew on a navigation estimate, ``truth_track.csv`` (the true path). The
readers check every header against the writer's own and every value, and name the file and line
of anything wrong.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from controller_b1.telemetry import DECISIONS_HEADER, TRAJECTORY_HEADER
from protocol.tomlconf import build
from sim.backend import TRACK_COLUMNS, read_track
from sim.nav import NavConfig


class ReportError(ValueError):
    """Telemetry that cannot be scored; the message names the file, the line and the problem."""


@dataclass(frozen=True)
class Trajectory:
    """``trajectory.csv`` as arrays: sim seconds, world metres, degrees clockwise from north.

    ``desired_heading_deg`` is NaN at steps with no desired heading.
    """

    t_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    heading_deg: np.ndarray
    mode: tuple[str, ...]
    desired_heading_deg: np.ndarray

    def __len__(self) -> int:
        return int(self.t_s.shape[0])

    @property
    def xy_m(self) -> np.ndarray:
        """Positions as an (n, 2) array of (x east, y north) metres."""
        return np.column_stack([self.x_m, self.y_m])


@dataclass(frozen=True)
class Decisions:
    """``decisions.csv`` as arrays. ``answer_heading_deg`` and ``rtt_us`` are NaN where there was
    no answer (``blocked`` has no heading; ``timeout`` has neither)."""

    seq: np.ndarray
    t_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    heading_deg: np.ndarray
    target_x_m: np.ndarray
    target_y_m: np.ndarray
    answer_heading_deg: np.ndarray
    mode: tuple[str, ...]
    rtt_us: np.ndarray

    def __len__(self) -> int:
        return int(self.seq.shape[0])


def _float(text: str, where: str, column: str, optional: bool = False) -> float:
    if text == "" and optional:
        return math.nan
    try:
        value = float(text)
    except ValueError:
        raise ReportError(f"{where}: {column}: not a number: {text!r}") from None
    if not math.isfinite(value):
        raise ReportError(f"{where}: {column}: not finite: {text!r}")
    return value


def _rows(path: Path, header: Sequence[str]) -> list[tuple[int, list[str]]]:
    """The CSV's data rows with their line numbers, after checking the header is exactly
    ``header``."""
    if not path.exists():
        raise ReportError(f"{path}: missing")
    with open(path, newline="", encoding="utf-8") as handle:
        reader = csv.reader(handle)
        first = next(reader, None)
        if first is None or tuple(first) != tuple(header):
            raise ReportError(
                f"{path}: line 1: expected the header {','.join(header)}, got {first}"
            )
        rows = []
        for row in reader:
            if len(row) != len(header):
                raise ReportError(
                    f"{path}: line {reader.line_num}: expected {len(header)} fields, got {len(row)}"
                )
            rows.append((reader.line_num, row))
    return rows


def read_trajectory(path: Path) -> Trajectory:
    """Read and check ``trajectory.csv`` (header ``t_s,x_m,y_m,heading_deg,mode,
    desired_heading_deg``). Raises ReportError naming the line of a bad value.

    A long mission has a few hundred thousand rows, so a well-formed file is split and converted
    by numpy in one go; only a file that fails that check is read row by row, to name the line."""
    fast = _fast_trajectory(path)
    if fast is not None:
        return fast
    columns: list[list[float]] = [[], [], [], [], []]
    modes: list[str] = []
    for line, row in _rows(path, TRAJECTORY_HEADER):
        where = f"{path}: line {line}"
        for k, name in enumerate(TRAJECTORY_HEADER[:4]):
            columns[k].append(_float(row[k], where, name))
        modes.append(row[4])
        columns[4].append(_float(row[5], where, "desired_heading_deg", optional=True))
    t_s, x_m, y_m, heading_deg, desired = (np.asarray(c, dtype=np.float64) for c in columns)
    return Trajectory(t_s, x_m, y_m, heading_deg, tuple(modes), desired)


def _fast_trajectory(path: Path) -> Trajectory | None:
    """The trajectory of a file with the right header, no quoting, six fields on every row and
    every value a finite number (the desired heading finite or empty); else None, and the caller
    reads it row by row to name what is wrong. The columns go through numpy's C reader, so no
    Python object is made per value (a 400 x 300 m mission has 200 000 rows)."""
    width = len(TRAJECTORY_HEADER)
    try:
        with open(path, encoding="utf-8") as handle:
            if handle.readline().rstrip("\r\n") != ",".join(TRAJECTORY_HEADER):
                return None
            rows = 0
            for line in handle:
                if line.count(",") != width - 1 or '"' in line:
                    return None
                rows += 1
        if rows == 0:
            return None
        read: dict[str, Any] = {"delimiter": ",", "skiprows": 1, "comments": None}
        numbers = np.loadtxt(path, usecols=range(4), dtype=np.float64, ndmin=2, **read)
        texts = np.loadtxt(path, usecols=4, dtype=str, ndmin=1, **read)
        desired = np.loadtxt(
            path, usecols=5, dtype=np.float64, ndmin=1, converters=_desired_heading, **read
        )
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    if not np.isfinite(numbers).all():
        return None
    t_s, x_m, y_m, heading_deg = (np.ascontiguousarray(c) for c in numbers.T)
    # A handful of distinct modes: one str object each, shared by every row.
    names, index = np.unique(texts, return_inverse=True)
    shared = np.array([sys.intern(str(name)) for name in names], dtype=object)
    modes = tuple(shared[index].tolist())
    return Trajectory(t_s, x_m, y_m, heading_deg, modes, desired)


def _desired_heading(text: str) -> float:
    """A desired heading: empty is none (NaN); anything else must be a finite number."""
    if text == "":
        return math.nan
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"not finite: {text!r}")
    return value


def read_decisions(path: Path) -> Decisions:
    """Read and check ``decisions.csv``; a missing file (a mission that never decided) is an
    error, an empty one is not."""
    numeric = [c for c in DECISIONS_HEADER if c != "mode"]
    values: dict[str, list[float]] = {c: [] for c in numeric}
    modes: list[str] = []
    optional = {"answer_heading_deg", "rtt_us"}
    for line, row in _rows(path, DECISIONS_HEADER):
        where = f"{path}: line {line}"
        for name, text in zip(DECISIONS_HEADER, row, strict=True):
            if name == "mode":
                modes.append(text)
            else:
                values[name].append(_float(text, where, name, optional=name in optional))
    arrays = {name: np.asarray(v, dtype=np.float64) for name, v in values.items()}
    arrays["seq"] = arrays["seq"].astype(np.int64)
    return Decisions(mode=tuple(modes), **arrays)


def read_histograms(path: Path) -> list[dict[str, Any]]:
    """Read ``histograms.jsonl``: one object per line with ``primary``, ``binary``, ``masked``
    (one value per sector) and ``params``. A missing file means no avoidance was recorded."""
    if not path.exists():
        return []
    records = []
    with open(path, encoding="utf-8") as handle:
        for number, text in enumerate(handle, start=1):
            if not text.strip():
                continue
            try:
                record = json.loads(text)
            except json.JSONDecodeError as exc:
                raise ReportError(f"{path}: line {number}: not JSON ({exc.msg})") from None
            sectors = len(record.get("primary", ()))
            for key in ("primary", "binary", "masked"):
                if len(record.get(key, ())) != sectors or sectors == 0:
                    raise ReportError(
                        f"{path}: line {number}: {key}: expected one value per sector"
                    )
            records.append(record)
    return records


def read_json(path: Path) -> dict[str, Any]:
    """Read a JSON object file (``mission.json``, ``truth.json``), naming the file on failure."""
    if not path.exists():
        raise ReportError(f"{path}: missing")
    try:
        with open(path, encoding="utf-8") as handle:
            value = json.load(handle)
    except json.JSONDecodeError as exc:
        raise ReportError(f"{path}: not JSON ({exc.msg})") from None
    if not isinstance(value, dict):
        raise ReportError(f"{path}: expected a JSON object")
    return value


@dataclass(frozen=True)
class RunRecord:
    """Everything one run left in its telemetry directory."""

    trajectory: Trajectory
    decisions: Decisions
    histograms: list[dict[str, Any]]
    mission: dict[str, Any]
    truth: dict[str, Any]
    sim: dict[str, Any] | None = None
    """``sim.json``, or None where the run has none."""
    truth_xy_m: np.ndarray | None = None
    """The true path, (n, 2) metres from ``truth_track.csv``, read only when B1 flew on a
    navigation estimate (elsewhere ``trajectory.csv`` is the truth itself)."""
    truth_t_s: np.ndarray | None = None
    """The sim seconds of ``truth_xy_m``'s rows, read with it."""

    @property
    def nav_error(self) -> bool:
        """Whether B1 saw a navigation estimate rather than the truth."""
        if self.sim is None:
            return False
        return build(NavConfig, dict(self.sim.get("nav", {})), "sim.json", "nav").enabled


def read_truth_track(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """The times (n,) and the (x, y) columns (n, 2) of ``truth_track.csv``, naming the file if
    bad. numpy's C reader takes a well-formed file (a track has a row per physics step, a few
    hundred thousand in a long mission); anything else goes through
    :func:`sim.backend.read_track`, which says what is wrong."""
    if not path.exists():
        raise ReportError(f"{path}: missing")
    fast = _fast_track_txy(path)
    if fast is not None:
        return fast[:, 0], fast[:, 1:]
    try:
        track = read_track(path)
    except ValueError as exc:
        message = str(exc)
        raise ReportError(
            message if message.startswith(str(path)) else f"{path}: {message}"
        ) from None
    return np.asarray(track["t_s"], dtype=np.float64), np.column_stack([track["x_m"], track["y_m"]])


def _fast_track_txy(path: Path) -> np.ndarray | None:
    width = len(TRACK_COLUMNS)
    try:
        with open(path, encoding="utf-8") as handle:
            if tuple(handle.readline().rstrip("\r\n").split(",")) != TRACK_COLUMNS:
                return None
            if any(line.count(",") != width - 1 for line in handle):
                return None
        columns = tuple(TRACK_COLUMNS.index(name) for name in ("t_s", "x_m", "y_m"))
        txy = np.loadtxt(path, delimiter=",", skiprows=1, usecols=columns, ndmin=2, comments=None)
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    return txy if len(txy) and np.isfinite(txy).all() else None


def load_run(out_dir: Path) -> RunRecord:
    """Read B1's telemetry and the simulator's truth from ``out_dir``."""
    sim_path = out_dir / "sim.json"
    record = RunRecord(
        trajectory=read_trajectory(out_dir / "trajectory.csv"),
        decisions=read_decisions(out_dir / "decisions.csv"),
        histograms=read_histograms(out_dir / "histograms.jsonl"),
        mission=read_json(out_dir / "mission.json"),
        truth=read_json(out_dir / "truth.json"),
        sim=read_json(sim_path) if sim_path.exists() else None,
    )
    if record.nav_error:
        t_s, xy_m = read_truth_track(out_dir / "truth_track.csv")
        return dataclasses.replace(record, truth_xy_m=xy_m, truth_t_s=t_s)
    return record
