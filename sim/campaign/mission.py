"""One campaign mission: its world written into its directory, a full SIL run
(``sim.sil.run_mission`` through the campaign's runner, both real processes on their own
loopback port, plots off), and its row for ``campaign.csv``. Every way a mission can end is a
row: ``ok``, ``failed`` (a child crashed or could not start), ``timeout``, ``leftover`` (a
process outlived the run) or ``error`` (the mission could not even be set up). Nothing here
raises for a mission's failure.

Runs inside a pool worker or a Dask worker: it owns the mission's processes and files, and the
wall clock that times them.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import os
import shutil
import signal
import tempfile
import time
import traceback
from pathlib import Path
from typing import Any

import numpy as np

from protocol.tomlconf import ConfigError
from sim.backend import TRACK_COLUMNS
from sim.campaign.plan import Mission, Runner, Settings
from sim.campaign.stats import OK
from sim.display import Display
from sim.metrics import boundary_distance, inside_polygon
from sim.report import BLOCKED_MODE
from sim.scenario import Scenario, dumps_scenario, load_scenario
from sim.supervisor import READY_MARK, Child, ChildFailed, RunTimeout, SilError

COLUMNS = (
    "mission",
    "world",
    "family",
    "seed",
    "profile",
    "completed",
    "collisions",
    "min_clearance_m",
    "coverage",
    "coverage_reachable",
    "margin_unreachable_m2",
    "unreachable_m2",
    "path_length_m",
    "revisit_path_m",
    "planned_length_m",
    "ideal_length_m",
    "mission_time_s",
    "attempted_waypoints",
    "blocked_s",
    "longest_blocked_s",
    "fence_excursion_m",
    "wall_s",
    "exit_status",
    "failure",
)
"""The columns of ``campaign.csv``, in order."""

WALL_CLOCK_COLUMNS = ("wall_s",)
"""The columns that depend on the machine, not on the mission (left out when two executors'
rows are compared)."""

LARGE_FILES = ("trajectory.csv", "truth_track.csv", "histograms.jsonl")
"""What ``--keep small`` drops once the row is scored (about 1 MB per paper-case2 mission)."""

LOG_TAIL_LINES = 200
"""Lines of ``b1.log`` and ``b2.log`` that ``--keep small`` keeps: a failure's cause is at the
end, and a whole debug log can be megabytes."""

WORLD_FILE = "world.toml"
B1_CONFIG_FILE = "b1.toml"
B2_CONFIG_FILE = "b2.toml"


class _Quiet(Display):
    """A display that shows nothing: a campaign shows its own progress, not each mission's."""

    def __init__(self) -> None:
        super().__init__(io.StringIO(), tty=False)

    def message(self, text: str) -> None:
        pass

    def progress(self, progress: Any) -> None:
        pass


def generate_world(family: str, world_seed: int) -> Scenario:
    """``sim.worlds.generate(family, seed)``: the random world of a ``--family`` mission."""
    from sim import worlds

    scenario: Scenario = worlds.generate(family, world_seed)
    return scenario


def families() -> tuple[str, ...]:
    """``sim.worlds.FAMILIES``; empty where this build has no random worlds."""
    try:
        from sim import worlds
    except ImportError:
        return ()
    return tuple(worlds.FAMILIES)


def drawn_family(family: str, world_name: str, known: tuple[str, ...]) -> str:
    """The family a world was drawn from: ``mixed`` names the one it drew last in the world's
    name (``mixed-3-traps``, :mod:`sim.worlds.mixed`); any other family is its own."""
    suffix = world_name.rsplit("-", 1)[-1]
    if world_name.startswith(f"{family}-") and suffix != family and suffix in known:
        return suffix
    return family


def run_options(
    scenario: str, out_dir: Path, seed: int, settings: Settings, b1: Path | None, b2: Path | None
) -> Any:
    """The ``sim.sil.RunOptions`` of one mission: plots off (only ``worst/`` is drawn,
    afterwards), the campaign's profile, timeout and configs."""
    runner = _runner(settings)
    extra: dict[str, Any] = {}
    if "profile" in {f.name for f in dataclasses.fields(runner.options)}:  # type: ignore[arg-type]
        extra["profile"] = settings.profile
    elif settings.profile != "ideal":
        raise ConfigError(f"profile {settings.profile!r}: this build flies the ideal profile only")
    return runner.options(
        scenario=scenario,
        out_dir=out_dir,
        seed=seed,
        timeout_s=settings.timeout_s,
        b1_config=b1,
        b2_config=b2,
        plots=False,
        **extra,
    )


def _runner(settings: Settings) -> Runner:
    if settings.runner is None:
        raise ConfigError("campaign settings: no mission runner (sim.sil's) was given")
    return settings.runner


def prepare(mission: Mission, settings: Settings, mission_dir: Path) -> tuple[Any, str]:
    """Write the mission's world (a file's text, or a generated world) and configs into its
    directory, so that it can be flown again alone with ``auh-sil run``. Returns the run's
    options and the family the world was drawn from (empty for a scenario)."""
    scenario = mission.builtin
    text = mission.scenario_text
    family = mission.family
    if mission.family:
        assert mission.world_seed is not None
        world = generate_world(mission.family, mission.world_seed)
        family = drawn_family(mission.family, world.name, families())
        text = dumps_scenario(world)
    if text is not None:
        (mission_dir / WORLD_FILE).write_text(text, encoding="utf-8")
        scenario = str(mission_dir / WORLD_FILE)
    if scenario is None:
        raise ConfigError(f"mission {mission.id}: no world")
    configs: list[Path | None] = []
    for name, config_text in (
        (B1_CONFIG_FILE, settings.b1_config_text),
        (B2_CONFIG_FILE, settings.b2_config_text),
    ):
        if config_text is None:
            configs.append(None)
            continue
        (mission_dir / name).write_text(config_text, encoding="utf-8")
        configs.append(mission_dir / name)
    return run_options(scenario, mission_dir, mission.seed, settings, *configs), family


def track_xy(mission_dir: Path) -> tuple[np.ndarray, np.ndarray]:
    """The true positions from ``truth_track.csv``: numpy's C reader, since a long mission's
    track has a few hundred thousand rows (:func:`sim.backend.read_track` reads every column
    in Python, about ten times slower)."""
    path = mission_dir / "truth_track.csv"
    with open(path, encoding="utf-8") as handle:
        header = tuple(handle.readline().strip().split(","))
    if header != TRACK_COLUMNS:
        raise ValueError(f"{path}: not a truth track (expected {','.join(TRACK_COLUMNS)})")
    x_col, y_col = TRACK_COLUMNS.index("x_m"), TRACK_COLUMNS.index("y_m")
    xy = np.loadtxt(path, delimiter=",", skiprows=1, usecols=(x_col, y_col), ndmin=2)
    return xy[:, 0], xy[:, 1]


def fence_excursion_m(x: np.ndarray, y: np.ndarray, area: Any) -> float:
    """The vehicle centre's largest distance outside the survey area over the true positions
    ``x``, ``y``, metres; 0 when it never left it."""
    outside = ~inside_polygon(x, y, area)
    if not outside.any():
        return 0.0
    return float(boundary_distance(x[outside], y[outside], area).max())


def scored_row(mission: Mission, report: dict[str, Any], mission_dir: Path) -> dict[str, Any]:
    """The figures of a flown mission, from its report, its world and its truth track."""
    scenario = load_scenario(report_world(mission, mission_dir))
    clearance = report["min_clearance_m"]
    return {
        "completed": bool(report["completed"]),
        "collisions": int(report["collisions"]),
        "min_clearance_m": None if clearance is None else float(clearance),
        "coverage": float(report["coverage_fraction"]),
        "coverage_reachable": _number(report.get("coverage_fraction_reachable")),
        "margin_unreachable_m2": _number(report.get("margin_unreachable_m2")),
        "unreachable_m2": _number(report.get("unreachable_m2")),
        "path_length_m": float(report["path_length_m"]),
        "revisit_path_m": _number(report.get("revisit_path_length_m")),
        "planned_length_m": float(report["planned_length_m"]),
        "ideal_length_m": float(report["free_m2"]) / scenario.coverage.lane_spacing_m,
        "mission_time_s": float(report["mission_time_s"]),
        "attempted_waypoints": len(report["attempted_waypoints"]),
        "blocked_s": _blocked_s(report),
        "longest_blocked_s": _number(report.get("longest_blocked_s")),
        "fence_excursion_m": fence_excursion_m(*track_xy(mission_dir), scenario.world.area),
    }


def _blocked_s(report: dict[str, Any]) -> float | None:
    """The seconds a mission hovered blocked; None for a report written before the modes' times
    were (not 0, which would say it never was)."""
    modes = report.get("time_by_mode_s")
    return None if modes is None else float(modes.get(BLOCKED_MODE, 0.0))


def _number(value: Any) -> float | None:
    """A report figure that may be absent (a report written before it existed) or null."""
    return None if value is None else float(value)


def report_world(mission: Mission, mission_dir: Path) -> str:
    """The scenario argument the mission was flown with."""
    world_file = mission_dir / WORLD_FILE
    return str(world_file) if world_file.exists() else str(mission.builtin)


class _Watch:
    """The supervisor's line hook: remembers the supervisor (for its children's pids) and when
    B2 said READY and B1 logged its first line (the start-up split)."""

    def __init__(self) -> None:
        self.supervisor: Any = None
        self.b2_ready: float | None = None
        self.b1_first: float | None = None

    def __call__(self, supervisor: Any, name: str, line: str) -> None:
        self.supervisor = supervisor
        now = time.monotonic()
        if name == "b2" and READY_MARK in line and self.b2_ready is None:
            self.b2_ready = now
        if name == "b1" and self.b1_first is None:
            self.b1_first = now


def _leftovers(watch: _Watch) -> list[int]:
    """The process groups of this mission's children that still exist; each is SIGKILLed."""
    if watch.supervisor is None:
        return []
    left = []
    for pid in watch.supervisor.owned_pids():
        try:
            os.killpg(pid, 0)
        except ProcessLookupError:
            continue
        except PermissionError:
            pass
        left.append(pid)
        with contextlib.suppress(OSError):
            os.killpg(pid, signal.SIGKILL)
    return left


def _tail_file(path: Path, lines: int) -> None:
    if not path.exists():
        return
    with open(path, "rb") as handle:
        kept = handle.read().splitlines(keepends=True)[-lines:]
    path.write_bytes(b"".join(kept))


def prune(mission_dir: Path, keep: str) -> None:
    """``--keep small``: drop the large records and keep the logs' tails."""
    if keep == "all":
        return
    for name in LARGE_FILES:
        (mission_dir / name).unlink(missing_ok=True)
    for name in ("b1.log", "b2.log"):
        _tail_file(mission_dir / name, LOG_TAIL_LINES)


def fly(
    mission: Mission, settings: Settings, mission_dir: Path, b2: Child | None = None
) -> dict[str, Any]:
    """Fly ``mission`` into ``mission_dir`` (emptied first: a half-flown earlier attempt must
    not leak into this one) and return its result: ``row`` (the CSV row), ``report`` (report.json,
    or None) and ``timing`` (seconds: B2's start to READY, B1's start to its first line, the
    flight, the report and teardown, and the total). ``b2``: a serving B2
    (:func:`sim.supervisor.serving_b2`) to fly against, or None for one of the mission's own;
    a mission's outcome is the same either way, since each B1 opens a session of its own."""
    started = time.monotonic()
    if mission_dir.exists():
        shutil.rmtree(mission_dir)
    mission_dir.mkdir(parents=True)
    watch = _Watch()
    report: dict[str, Any] | None = None
    status, failure = OK, ""
    family = mission.family
    figures: dict[str, Any] = {}
    try:
        options, family = prepare(mission, settings, mission_dir)
        serving = {} if b2 is None else {"b2": b2}
        report = _runner(settings).run(options, _Quiet(), watch, **serving)
        figures = scored_row(mission, report, mission_dir)
    except RunTimeout as exc:
        status, failure = "timeout", str(exc)
    except ChildFailed as exc:
        status, failure = "failed", str(exc)
    except SilError as exc:
        status, failure = "failed", str(exc)
    except ConfigError as exc:
        status, failure = "error", str(exc)
    except Exception as exc:  # one mission's crash is its row
        status, failure = "error", f"{type(exc).__name__}: {exc}"
        (mission_dir / "campaign-error.log").write_text(traceback.format_exc(), encoding="utf-8")
    left = _leftovers(watch)
    if left and status == OK:
        status, failure = "leftover", f"processes left behind (groups {left}), killed"
    prune(mission_dir, settings.keep)
    ended = time.monotonic()
    row: dict[str, Any] = {column: None for column in COLUMNS}
    row.update(
        mission=mission.id,
        world=mission.world,
        family=family,
        seed=mission.seed,
        profile=mission.profile,
        wall_s=ended - started,
        exit_status=status,
        failure=failure,
    )
    if status == OK:
        row.update(figures)
    return {"row": row, "report": report, "timing": _timing(watch, started, ended, report)}


def _timing(
    watch: _Watch, started: float, ended: float, report: dict[str, Any] | None
) -> dict[str, float | None]:
    total = ended - started
    if watch.b2_ready is None or watch.b1_first is None or report is None:
        return {"total_s": total}
    b2_start = watch.b2_ready - started
    b1_start = watch.b1_first - watch.b2_ready
    flying = float(report["wall_s"]) - b1_start
    return {
        "b2_start_s": b2_start,
        "b1_start_s": b1_start,
        "flying_s": flying,
        "report_s": total - b2_start - b1_start - flying,
        "total_s": total,
    }


def fly_remote(mission: Mission, settings: Settings) -> tuple[dict[str, Any], dict[str, bytes]]:
    """A Dask task: fly ``mission`` in a scratch directory on the worker and return its result
    and the files left after pruning (name -> bytes); the scratch directory goes afterwards."""
    scratch = Path(tempfile.mkdtemp(prefix=f"auh-campaign-{mission.id}-"))
    try:
        result = fly(mission, settings, scratch / mission.id)
        files = {
            path.name: path.read_bytes()
            for path in sorted((scratch / mission.id).iterdir())
            if path.is_file()
        }
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    return result, files
