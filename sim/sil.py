"""``auh-sil``: the software-in-the-loop orchestrator.

``auh-sil run [SCENARIO|FILE.toml|MISSION.toml] --out DIR`` flies one mission with the two real
processes on this host, as they run on the two boards: ``auh-b2`` binds a ROUTER on a free
loopback port, ``auh-b1`` connects to it with the simulator as its backend and writes its
telemetry into DIR. A mission file (:mod:`controller_b1.missionfile`) flies as the scenario
:mod:`sim.missionrun` makes of it.
The orchestrator supervises them the way systemd supervises the units on the boards:

* each child runs in its own process group (a new Unix session), so a Ctrl-C on the terminal reaches
  only the orchestrator, which then stops the children in order: B1 first (it holds the vehicle),
  then B2;
* stopping is SIGTERM (with SIGCONT, so a paused child can act on it), a grace period, then SIGKILL
  to the whole group; on Linux a child also gets SIGTERM if the orchestrator itself dies;
* every way out (the mission's end, a crash of either child, the timeout, Ctrl-C, SIGTERM, SIGHUP)
  goes through one ``finally`` that stops both, with the stop signals blocked meanwhile;
* B2 dying while B1 still runs is restarted on the same port (``Restart=on-failure``), up to a
  limit, and the restarts are counted in the report;
* each child's output goes straight into ``b1.log`` or ``b2.log`` in DIR, never through a pipe,
  and is followed from there.

Then it builds ``report.json`` and the pictures from DIR (:mod:`sim.report`, :mod:`sim.plots`).
``auh-sil scenarios`` lists the built-in scenarios.

The supervisor is :mod:`sim.supervisor`, the progress display :mod:`sim.display`, the process
handling under both :mod:`sim.processes`; this module is the command line and the run around them.
"""

from __future__ import annotations

import argparse
import dataclasses
import signal
import sys
from dataclasses import dataclass
from pathlib import Path

from protocol.version import add_version_argument
from sim import campaign, missionrun
from sim import check as check_cli
from sim.display import Display, Progress, parse_progress, progress_bar
from sim.processes import describe_exit
from sim.supervisor import (
    EXIT_FAILED,
    EXIT_OK,
    EXIT_TIMEOUT,
    EXIT_USAGE,
    READY_MARK,
    START_TIMEOUT_S,
    Child,
    ChildFailed,
    Interrupted,
    LineHook,
    Outcome,
    RunTimeout,
    SilError,
    Supervisor,
)
from sim.worlds import cli as worlds_cli

__all__ = [
    "DEFAULT_SCENARIO",
    "EXIT_FAILED",
    "EXIT_OK",
    "EXIT_TIMEOUT",
    "EXIT_USAGE",
    "READY_MARK",
    "ChildFailed",
    "Display",
    "Interrupted",
    "Outcome",
    "Progress",
    "RunOptions",
    "RunTimeout",
    "SilError",
    "Supervisor",
    "b1_command",
    "b2_command",
    "describe_exit",
    "list_scenarios",
    "main",
    "parse_progress",
    "progress_bar",
    "run_mission",
    "scenario_argument",
]

DEFAULT_SCENARIO = "paper-case2"
SCENARIOS_DIR = Path(__file__).with_name("scenarios")


@dataclass(frozen=True)
class RunOptions:
    """``auh-sil run``'s arguments."""

    scenario: str = DEFAULT_SCENARIO
    out_dir: Path = Path("runs/sil")
    seed: int | None = None
    realtime: bool = False
    timeout_s: float | None = None
    log_level: str = "info"
    b1_config: Path | None = None
    b2_config: Path | None = None
    start_timeout_s: float = START_TIMEOUT_S
    plots: bool = True
    profile: str | None = None
    """The sim profile (``ideal``, ``realistic``); None leaves it to the scenario (whose own
    default is ``ideal``)."""
    sim_set: tuple[str, ...] = ()
    """``KEY=VALUE`` overrides of the scenario's ``[sonar]``, ``[vehicle]`` and ``[nav]``."""
    obstacles: Path | None = None
    """A file of ``[[obstacles]]`` added to the world, unknown to B1 (:mod:`sim.missionrun`)."""
    mcap: bool = False
    """Also write the run as ``run.mcap`` for Foxglove (:mod:`gis.mcaplog`, host only)."""
    hil: bool = False
    """Hardware in the loop (:mod:`sim.hil`): B1's hardware backend against ``sim.plant``."""
    speedup: float = 1.0
    """HIL only: the plant's simulated seconds per wall second."""


def scenario_argument(name_or_path: str) -> str:
    """What B1 gets for ``--scenario``: a built-in name as is, a file as an absolute path (the
    children share our working directory, but a log that names the file should be unambiguous)."""
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        return str(path.resolve())
    return name_or_path


def b2_command(endpoint: str, config: Path | None = None) -> list[str]:
    """``python -m avoider_b2 --bind ENDPOINT --plaintext [--config FILE]``: SIL runs both
    processes on this host's loopback, where plaintext is allowed, and says so explicitly."""
    argv = [sys.executable, "-m", "avoider_b2", "--bind", endpoint, "--plaintext"]
    if config is not None:
        argv += ["--config", str(config)]
    return argv


def b1_command(options: RunOptions, endpoint: str) -> list[str]:
    """``python -m controller_b1 --backend sim ...`` for one SIL run."""
    argv = [
        sys.executable,
        "-m",
        "controller_b1",
        "--backend",
        "sim",
        "--scenario",
        scenario_argument(options.scenario),
        "--connect",
        endpoint,
        "--plaintext",
        "--telemetry",
        str(options.out_dir),
        "--log-level",
        options.log_level,
    ]
    if options.seed is not None:
        argv += ["--seed", str(options.seed)]
    if options.realtime:
        argv.append("--realtime")
    if options.b1_config is not None:
        argv += ["--config", str(options.b1_config)]
    if options.profile is not None:
        argv += ["--profile", options.profile]
    for item in options.sim_set:
        argv += ["--sim-set", item]
    return argv


def run_mission(
    options: RunOptions,
    display: Display | None = None,
    on_line: LineHook | None = None,
    b2: Child | None = None,
) -> dict:
    """Fly one SIL mission and build its report and pictures. Returns the report.

    ``b2``: a B2 that serves mission after mission (:func:`sim.supervisor.serving_b2`, a
    campaign worker's); without it the mission starts and stops a B2 of its own.

    Raises :class:`SilError` (B1 failed, B2 could not be kept up, the timeout) after both
    children are stopped; a config or scenario error is raised before anything starts.
    """
    from sim import report

    display = display or Display(sys.stderr)
    # A mission file (or extra obstacles) becomes a scenario file in the run directory for B1.
    scenario, flown = missionrun.prepare_run(options.scenario, options.obstacles, options.out_dir)
    if flown is not None:
        options = dataclasses.replace(options, scenario=flown)
    if options.hil:
        from sim.hil import run_hil

        return run_hil(options, display, b2_command, scenario_argument(options.scenario), on_line)
    out_dir = options.out_dir
    display.message(f"scenario {options.scenario}, telemetry in {out_dir}")
    supervisor = Supervisor(
        lambda bind: b2_command(bind, options.b2_config),
        lambda endpoint: b1_command(options, endpoint),
        out_dir,
        display,
        timeout_s=options.timeout_s,
        start_timeout_s=options.start_timeout_s,
        on_line=on_line,
        b2=b2,
    )
    outcome = supervisor.run()
    if outcome.b1_returncode != 0:
        raise ChildFailed("b1", describe_exit(outcome.b1_returncode), outcome.b1_tail)
    run = report.load_run(out_dir)
    built, covered = report.score(
        run, scenario, wall_s=outcome.wall_s, b2_restarts=outcome.b2_restarts
    )
    report.write_report(out_dir, built)
    if options.plots:
        from sim import plots

        plots.draw_all(out_dir, scenario, run, covered)
    if options.mcap:
        from gis.mcaplog import write_run_mcap

        write_run_mcap(out_dir, out_dir / "run.mcap")
    return built


def list_scenarios(directory: Path = SCENARIOS_DIR) -> list[tuple[str, str]]:
    """The built-in scenarios: (name, the first comment line of the file without a leading
    ``name:``), sorted by name."""
    found = []
    for path in sorted(directory.glob("*.toml")):
        comment = _first_comment(path)
        prefix = f"{path.stem}:"
        if comment.startswith(prefix):
            comment = comment[len(prefix) :].strip()
        found.append((path.stem, comment))
    return found


def _first_comment(path: Path) -> str:
    with open(path, encoding="utf-8") as handle:
        for line in handle:
            stripped = line.strip()
            if stripped.startswith("#"):
                return stripped.lstrip("#").strip()
    return ""


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="auh-sil", description="Software-in-the-loop runs of the two real processes."
    )
    add_version_argument(parser)
    commands = parser.add_subparsers(dest="command", required=True)
    run = commands.add_parser("run", help="fly one mission against the simulator")
    run.add_argument(
        "scenario",
        nargs="?",
        default=DEFAULT_SCENARIO,
        help=f"a built-in name, a scenario file or a mission file (default {DEFAULT_SCENARIO})",
    )
    run.add_argument("--out", required=True, type=Path, help="directory for telemetry and report")
    run.add_argument("--seed", type=int, help="the simulator's seed (default: the scenario's)")
    run.add_argument("--realtime", action="store_true", help="run at wall-clock pace")
    run.add_argument("--timeout", type=float, help="wall seconds before the run is stopped")
    run.add_argument("--log-level", choices=("debug", "info"), default="info", help="B1's")
    run.add_argument("--b1-config", type=Path, help="B1's config file")
    run.add_argument("--b2-config", type=Path, help="B2's config file")
    run.add_argument("--no-plots", action="store_true", help="write report.json only")
    run.add_argument("--obstacles", type=Path, help="[[obstacles]] to add, unknown to B1")
    run.add_argument("--mcap", action="store_true", help="also write DIR/run.mcap (Foxglove)")
    run.add_argument(
        "--hil",
        action="store_true",
        help="hardware in the loop: B1's hardware backend against the simulated devices",
    )
    run.add_argument(
        "--speedup",
        type=float,
        default=1.0,
        help="with --hil: the plant runs this many times faster than real time (B1 follows)",
    )
    run.add_argument(
        "--profile",
        help="sim profile: ideal, realistic or aided (default: the scenario's own, else ideal)",
    )
    run.add_argument(
        "--sim-set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario value, e.g. nav.drift_fraction=0.003 (repeatable)",
    )
    commands.add_parser("scenarios", help="list the built-in scenarios")
    check_cli.add_parser(commands)
    worlds_cli.add_parser(commands)
    campaign.add_parser(commands)
    return parser


def _print_scenarios() -> int:
    entries = list_scenarios()
    width = max((len(name) for name, _ in entries), default=0)
    for name, comment in entries:
        print(f"{name:<{width}}  {comment}")
    return EXIT_OK


def _print_summary(built: dict, out_dir: Path) -> None:
    print(
        f"completed={str(built['completed']).lower()} collisions={built['collisions']} "
        f"coverage={built['coverage_fraction']:.4f} path_length_m={built['path_length_m']:.1f} "
        f"mission_time_s={built['mission_time_s']:.1f} wall_s={built['wall_s']:.1f}"
    )
    print(f"report: {out_dir / 'report.json'}")
    pictures = sorted(out_dir.glob("*.png"))
    if pictures:
        print(f"pictures: {out_dir}/ ({', '.join(p.name for p in pictures)})")


def _raise_interrupted(signum: int, _frame: object) -> None:
    raise Interrupted(signum)


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.command == "worlds":
        return worlds_cli.run(args)
    if args.command == "campaign":
        return campaign.run(args, campaign.Runner(RunOptions, run_mission))
    if args.command == "scenarios":
        return _print_scenarios()
    if args.command == "check":
        return check_cli.run(args)
    options = RunOptions(
        scenario=args.scenario,
        out_dir=args.out,
        seed=args.seed,
        realtime=args.realtime,
        timeout_s=args.timeout,
        log_level=args.log_level,
        b1_config=args.b1_config,
        b2_config=args.b2_config,
        plots=not args.no_plots,
        profile=args.profile,
        sim_set=tuple(args.sim_set),
        obstacles=args.obstacles,
        mcap=args.mcap,
        hil=args.hil,
        speedup=args.speedup,
    )
    from protocol.tomlconf import ConfigError

    previous = {s: signal.signal(s, _raise_interrupted) for s in (signal.SIGTERM, signal.SIGHUP)}
    display = Display(sys.stderr)
    try:
        built = run_mission(options, display)
    except ConfigError as exc:
        display.message(f"error: {exc}")
        return EXIT_USAGE
    except ChildFailed as exc:
        display.message(f"error: {exc}; its last lines:")
        for line in exc.tail:
            print(f"    {line}", file=sys.stderr)
        display.message(f"logs: {options.out_dir}")
        return exc.exit_code
    except SilError as exc:
        display.message(f"error: {exc}; both processes stopped; logs: {options.out_dir}")
        return exc.exit_code
    except KeyboardInterrupt:
        display.message("interrupted; both processes stopped")
        return 128 + signal.SIGINT
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
    _print_summary(built, options.out_dir)
    return EXIT_OK


if __name__ == "__main__":
    raise SystemExit(main())
