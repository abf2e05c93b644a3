"""``auh-sil campaign``: the command line, and the campaign around the executors.

    auh-sil campaign --family mixed --worlds 200 --seeds 1 --profile realistic --out runs/c1
    auh-sil campaign --scenarios paper-case1,FILE.toml --seeds 1-50 --out runs/c2 [--jobs N]
    auh-sil campaign ... --scheduler tcp://HOST:8786

Running the same command again resumes: missions with a ``result.json`` are not flown again.
Exit status: 0 when every mission flew, 1 when some failed (all are still recorded), 2 for a bad
command line or an ``--out`` made by another command.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import shutil
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from protocol.tomlconf import ConfigError
from sim.campaign import mission as one
from sim.campaign import plan, results
from sim.campaign.executors import DaskCluster, Executor, LocalPool
from sim.campaign.plan import Mission, Runner, Settings
from sim.campaign.progress import CampaignProgress
from sim.campaign.stats import OK, summarize, worst_order
from sim.supervisor import EXIT_FAILED, EXIT_OK, EXIT_USAGE

WORST_DIR = "worst"


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``campaign`` to ``auh-sil``'s subcommands."""
    parser: argparse.ArgumentParser = subparsers.add_parser(
        "campaign", help="many missions over scenarios or random worlds, locally or on Dask"
    )
    worlds = parser.add_mutually_exclusive_group(required=True)
    worlds.add_argument("--family", help="random worlds of this family (sim.worlds)")
    worlds.add_argument("--scenarios", help="comma-separated built-in names and scenario files")
    parser.add_argument(
        "--worlds",
        default="1",
        help="with --family: N for worlds 1..N, or the worlds themselves: N-M or a list",
    )
    parser.add_argument("--seeds", default="1", help="simulator seeds: N, N-M, or a list (1)")
    parser.add_argument("--profile", choices=plan.PROFILES, default="ideal", help="sim profile")
    parser.add_argument("--out", required=True, type=Path, help="the campaign's directory")
    parser.add_argument("--jobs", type=int, help="local pool workers (default: the cores)")
    parser.add_argument("--scheduler", help="a dask.distributed scheduler, tcp://HOST:PORT")
    parser.add_argument("--timeout", type=float, help="wall seconds per mission before it fails")
    parser.add_argument(
        "--keep", choices=plan.KEEP_CHOICES, default="small", help="files kept per mission"
    )
    parser.add_argument("--b1-config", type=Path, help="B1's config file, for every mission")
    parser.add_argument("--b2-config", type=Path, help="B2's config file, for every mission")
    parser.add_argument("--no-plots", action="store_true", help="no summary.png and no worst/")
    return parser


def _read_config(path: Path | None, option: str) -> str | None:
    if path is None:
        return None
    try:
        return path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"{option}: {path}: cannot read ({exc.strerror})") from None


def missions_of(args: argparse.Namespace) -> list[Mission]:
    """The campaign's missions from its command line (a :class:`ConfigError` if it is bad)."""
    seeds = plan.parse_seeds(args.seeds)
    if args.family is not None:
        worlds = plan.parse_worlds(args.worlds)
        known = one.families()
        if not known:
            raise ConfigError("--family: this build has no random worlds (sim.worlds)")
        return plan.family_missions(args.family, worlds, seeds, args.profile, known)
    names = [n.strip() for n in args.scenarios.split(",") if n.strip()]
    if not names:
        raise ConfigError("--scenarios: no scenario given")
    return plan.scenario_missions(names, seeds, args.profile)


def settings_of(args: argparse.Namespace, runner: Runner | None = None) -> Settings:
    if args.timeout is not None and args.timeout <= 0:
        raise ConfigError(f"--timeout: must be positive, got {args.timeout}")
    return Settings(
        runner=runner,
        profile=args.profile,
        timeout_s=args.timeout,
        keep=args.keep,
        b1_config_text=_read_config(args.b1_config, "--b1-config"),
        b2_config_text=_read_config(args.b2_config, "--b2-config"),
    )


def executor_of(args: argparse.Namespace) -> Executor:
    if args.scheduler is not None:
        try:
            return DaskCluster(args.scheduler)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ConfigError(f"--scheduler {args.scheduler}: cannot connect ({exc})") from None
    jobs = args.jobs if args.jobs is not None else (os.cpu_count() or 1)
    if jobs < 1:
        raise ConfigError(f"--jobs: must be at least 1, got {jobs}")
    return LocalPool(jobs)


def fly_all(
    executor: Executor,
    missions: Sequence[Mission],
    settings: Settings,
    out: Path,
    progress: CampaignProgress | None = None,
) -> dict[str, dict[str, Any]]:
    """Fly ``missions`` into ``out``; each result is recorded (atomically) as it comes."""
    finished: dict[str, dict[str, Any]] = {}
    for mission, result, files in executor.run(missions, settings, out):
        if files is not None:
            results.save_files(out, mission.id, files)
        results.save_result(out, mission.id, result)
        finished[mission.id] = result
        if progress is not None:
            progress.update(result["row"])
    return finished


def _throughput(flown: Sequence[dict[str, Any]], wall_s: float, cores: int) -> dict[str, Any]:
    timing: dict[str, Any] = {}
    keys = ("b2_start_s", "b1_start_s", "flying_s", "report_s", "total_s")
    for key in keys:
        values = [r["timing"][key] for r in flown if r["timing"].get(key) is not None]
        timing[key] = sum(values) / len(values) if values else None
    return {
        "missions_flown": len(flown),
        "wall_s": wall_s,
        "cores": cores,
        "missions_per_core_hour": len(flown) * 3600.0 / (wall_s * cores) if flown else None,
        "mean_split_s": timing,
    }


def draw_worst(
    executor: Executor,
    missions: Sequence[Mission],
    rows: Sequence[dict[str, Any]],
    settings: Settings,
    out: Path,
) -> list[Path]:
    """``worst/NN-<id>.png`` for the worst flown missions. Without their trajectories (``--keep
    small``) they are flown again, trajectories kept, into ``worst/.runs``: a mission's outcome
    depends only on its world, seed and profile, and a re-flown row that differs is said."""
    from sim.campaign.plots import WORST_COUNT, map_picture

    by_id = {m.id: m for m in missions}
    worst = [by_id[r["mission"]] for r in worst_order(rows)[:WORST_COUNT]]
    directory = out / WORST_DIR
    if directory.exists():
        shutil.rmtree(directory)
    directory.mkdir()
    runs = directory / ".runs"
    again = [m for m in worst if not (results.mission_dir(out, m.id) / "trajectory.csv").exists()]
    reflown = fly_all(executor, again, dataclasses.replace(settings, keep="all"), runs)
    original = {r["mission"]: r for r in rows}
    written = []
    for rank, mission in enumerate(worst, start=1):
        run_dir = results.mission_dir(runs if mission.id in reflown else out, mission.id)
        if mission.id in reflown and _differs(reflown[mission.id]["row"], original[mission.id]):
            print(f"auh-sil campaign warning: {mission.id} flew differently again", file=sys.stderr)
        path = directory / f"{rank:02d}-{mission.id}.png"
        row = original[mission.id]
        title = (
            f"{rank}. {mission.id}: collisions {row['collisions']}, "
            f"coverage {float(row['coverage']):.1%}, "
            f"fence excursion {row['fence_excursion_m']:.2f} m"
        )
        map_picture(run_dir, mission.builtin, path, title)
        written.append(path)
    shutil.rmtree(runs, ignore_errors=True)
    return written


def _differs(a: dict[str, Any], b: dict[str, Any]) -> bool:
    return any(a.get(k) != b.get(k) for k in one.COLUMNS if k not in one.WALL_CLOCK_COLUMNS)


def campaign(args: argparse.Namespace, runner: Runner, stream: Any = sys.stderr) -> int:
    """Plan, fly what is not yet done with ``runner``, and write campaign.csv, summary.json and
    the pictures."""
    missions = missions_of(args)
    settings = settings_of(args, runner)
    # Connect first: a scheduler that cannot be reached must not leave a campaign directory.
    executor = executor_of(args)
    try:
        return _campaign_on(executor, args, missions, settings, stream)
    finally:
        close = getattr(executor, "close", None)
        if close is not None:
            close()


def _campaign_on(
    executor: Executor,
    args: argparse.Namespace,
    missions: Sequence[Mission],
    settings: Settings,
    stream: Any,
) -> int:
    out: Path = args.out
    results.start(out, plan.parameters(missions, settings))
    done = {m.id: r for m in missions if (r := results.load_result(out, m.id)) is not None}
    todo = [m for m in missions if m.id not in done]
    print(
        f"auh-sil campaign {len(missions)} missions, {len(done)} done before, "
        f"{len(todo)} to fly, into {out}",
        file=stream,
        flush=True,
    )
    progress = CampaignProgress(stream, len(missions), [r["row"] for r in done.values()])
    started = time.monotonic()
    flown = fly_all(executor, todo, settings, out, progress)
    wall_s = time.monotonic() - started
    progress.finish()
    done.update(flown)
    rows = [done[m.id]["row"] for m in missions]
    results.write_csv(out / results.CSV_FILE, rows)
    summary = summarize(rows, _throughput(list(flown.values()), wall_s, executor.cores))
    results.write_atomic(out / results.SUMMARY_FILE, results.dumps(summary))
    if not args.no_plots:
        from sim.campaign.plots import summary_figure

        summary_figure(rows).savefig(out / "summary.png")
        draw_worst(executor, missions, rows, settings, out)
    print(
        f"auh-sil campaign flown={summary['flown']} failed={summary['failed']} "
        f"with_collisions={summary['with_collisions']} coverage_p50={summary['coverage']['p50']} "
        f"blocked_over_{summary['blocked']['long_s']:.0f}s={summary['blocked']['missions_over_long_s']}",
        file=stream,
    )
    print(f"auh-sil campaign {out / results.CSV_FILE}, {out / results.SUMMARY_FILE}", file=stream)
    return EXIT_OK if all(r["exit_status"] == OK for r in rows) else EXIT_FAILED


def run(args: argparse.Namespace, runner: Runner) -> int:
    """``auh-sil campaign``'s entry, flying with ``runner`` (sim.sil's RunOptions and
    run_mission); errors in the command line or ``--out`` exit 2."""
    try:
        return campaign(args, runner)
    except ConfigError as exc:
        print(f"auh-sil campaign: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("auh-sil campaign: interrupted; run the same command to resume", file=sys.stderr)
        return 130


def main(argv: list[str], runner: Runner) -> int:
    """``auh-sil campaign ARGS`` as a function (``argv`` starts with ``campaign``)."""
    parser = argparse.ArgumentParser(prog="auh-sil")
    add_parser(parser.add_subparsers(dest="command", required=True))
    return run(parser.parse_args(argv), runner)
