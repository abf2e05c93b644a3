"""``auh-sil``: the software-in-the-loop orchestrator.

``auh-sil run [SCENARIO|FILE.toml] --out DIR`` flies one mission with the two real processes on
this host, as they run on the two boards: ``auh-b2`` binds a ROUTER on a free loopback port,
``auh-b1`` connects to it with the simulator as its backend and writes its telemetry into DIR.
The orchestrator supervises them the way systemd supervises the units on the boards:

* each child runs in its own process group (a new Unix session), so a Ctrl-C on the terminal reaches
  only the orchestrator, which then stops the children in order: B1 first (it holds the vehicle),
  then B2;
* stopping is SIGTERM (with SIGCONT, so a paused child can act on it), a grace period, then SIGKILL
  to the whole group; on Linux a child also gets SIGTERM if the orchestrator itself dies;
* every way out (the mission's end, a crash of either child, the timeout, Ctrl-C, SIGTERM, SIGHUP)
  goes through one ``finally`` that stops both, with the stop signals blocked meanwhile;
* B2 dying while B1 still runs is restarted on the same port (``Restart=on-failure``), up to a
  limit, and the restarts are counted in the report.

Then it builds ``report.json`` and the pictures from DIR (:mod:`sim.report`, :mod:`sim.plots`).
``auh-sil scenarios`` lists the built-in scenarios.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import queue
import re
import signal
import subprocess
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, TextIO

from protocol.transport import free_tcp_port

DEFAULT_SCENARIO = "paper-case2"
SCENARIOS_DIR = Path(__file__).with_name("scenarios")
READY_MARK = "READY"
TAIL_LINES = 30

START_TIMEOUT_S = 300.0
"""How long a child may take to say READY. Generous: a cold numba cache compiles every VFH+ stage
before B2 binds, which takes tens of seconds on a two-core machine."""

GRACE_S = 10.0
"""Between SIGTERM and SIGKILL (systemd's TimeoutStopSec is 90 s; our children close in well
under a second, so 10 s only matters for a child that is wedged)."""

RESTART_DELAY_S = 0.1
"""Before restarting a dead B2 (systemd's default RestartSec)."""

MAX_B2_RESTARTS = 5
"""B2 restarts allowed in one run (systemd's default StartLimitBurst); one more death fails."""

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
EXIT_TIMEOUT = 3

STOP_SIGNALS = frozenset({signal.SIGINT, signal.SIGTERM, signal.SIGHUP})

_PROGRESS = re.compile(r"\bprogress waypoint=(\d+)/(\d+) mode=(\S+) t_s=(-?\d+(?:\.\d*)?)")

LineHook = Callable[["Supervisor", str, str], None]
"""Called on the orchestrator's thread with (supervisor, child name, line) for every log line."""


class SilError(RuntimeError):
    """A run that could not finish; ``exit_code`` is what ``auh-sil`` exits with."""

    exit_code = EXIT_FAILED


class ChildFailed(SilError):
    """A child exited when it should not have (or could not start); ``tail`` is its last lines."""

    def __init__(self, name: str, what: str, tail: list[str]) -> None:
        super().__init__(f"{name}: {what}")
        self.name = name
        self.tail = tail


class RunTimeout(SilError):
    """The run took longer than its wall-time limit."""

    exit_code = EXIT_TIMEOUT


class Interrupted(SilError):
    """SIGTERM or SIGHUP reached the orchestrator (Ctrl-C arrives as KeyboardInterrupt)."""

    def __init__(self, signum: int) -> None:
        super().__init__(f"stopped by {signal.Signals(signum).name}")
        self.exit_code = 128 + signum


@dataclass(frozen=True)
class Progress:
    """One ``auh-b1 INFO progress waypoint=3/17 mode=cruise t_s=123.4`` line."""

    waypoint: int
    total: int
    mode: str
    t_s: float


def parse_progress(line: str) -> Progress | None:
    """B1's progress line -> Progress (waypoint index out of the total, mode, sim seconds)."""
    match = _PROGRESS.search(line)
    if match is None:
        return None
    waypoint, total, mode, t_s = match.groups()
    return Progress(int(waypoint), int(total), mode, float(t_s))


def progress_bar(progress: Progress, width: int = 30) -> str:
    """A one-line bar of waypoints done out of the total, with the mode and the sim time."""
    fraction = min(1.0, progress.waypoint / progress.total) if progress.total > 0 else 0.0
    filled = round(fraction * width)
    bar = "#" * filled + "-" * (width - filled)
    return (
        f"[{bar}] waypoint {progress.waypoint}/{progress.total} "
        f"{progress.mode:<7} t={progress.t_s:.1f} s"
    )


class Display:
    """Where the run's progress shows: a bar redrawn in place on a terminal, plain lines (one per
    waypoint) otherwise. Messages clear the bar first so the two never overwrite each other."""

    def __init__(self, stream: TextIO, tty: bool | None = None) -> None:
        self._stream = stream
        self._tty = stream.isatty() if tty is None else tty
        self._bar_shown = False
        self._last_waypoint: tuple[int, int] | None = None

    def message(self, text: str) -> None:
        self._clear()
        print(f"auh-sil {text}", file=self._stream, flush=True)

    def progress(self, progress: Progress) -> None:
        if self._tty:
            self._stream.write("\r\x1b[2K" + progress_bar(progress))
            self._stream.flush()
            self._bar_shown = True
            return
        key = (progress.waypoint, progress.total)
        if key != self._last_waypoint:
            self._last_waypoint = key
            self.message(
                f"progress waypoint={progress.waypoint}/{progress.total} "
                f"mode={progress.mode} t_s={progress.t_s:.1f}"
            )

    def finish(self) -> None:
        self._clear()

    def _clear(self) -> None:
        if self._bar_shown:
            self._stream.write("\n")
            self._stream.flush()
            self._bar_shown = False


def describe_exit(returncode: int | None) -> str:
    """``exited with 3``, ``killed by SIGKILL`` (Popen's negative codes), or ``still running``."""
    if returncode is None:
        return "still running"
    if returncode < 0:
        try:
            return f"killed by {signal.Signals(-returncode).name}"
        except ValueError:
            return f"killed by signal {-returncode}"
    return f"exited with {returncode}"


def _set_parent_death_signal() -> Callable[[], None] | None:
    """A ``preexec_fn`` asking Linux to SIGTERM the child if the orchestrator dies (even by
    SIGKILL, which no ``finally`` can see); None where prctl is not available."""
    if not sys.platform.startswith("linux"):
        return None
    import ctypes

    try:
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None
    parent_pid = os.getpid()
    pr_set_pdeathsig = 1

    def preexec() -> None:
        prctl(pr_set_pdeathsig, int(signal.SIGTERM))
        # The parent may have died between fork and prctl; then no signal would ever come.
        if os.getppid() != parent_pid:
            os.kill(os.getpid(), signal.SIGTERM)

    return preexec


class Child:
    """One supervised OS process in its own process group, its output pumped line by line into
    a log file, a tail kept for error messages, and events for the supervisor."""

    def __init__(
        self, name: str, argv: list[str], log_path: Path, events: queue.Queue[tuple]
    ) -> None:
        self.name = name
        self.argv = argv
        self.log_path = log_path
        self.pids: list[int] = []
        self.tail: deque[str] = deque(maxlen=TAIL_LINES)
        self.generation = 0
        self.proc: subprocess.Popen[str] | None = None
        self._events = events
        self._reader: threading.Thread | None = None

    @property
    def pid(self) -> int | None:
        return self.proc.pid if self.proc is not None else None

    def running(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def start(self) -> None:
        """Spawn (or respawn) the process; a new generation, so late lines of the previous one
        are told apart."""
        self.generation += 1
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        log = open(self.log_path, "a", encoding="utf-8")  # noqa: SIM115 - the reader closes it
        try:
            self.proc = subprocess.Popen(
                self.argv,
                stdin=subprocess.DEVNULL,
                stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT,
                text=True,
                errors="replace",
                bufsize=1,
                env=env,
                start_new_session=True,
                preexec_fn=_set_parent_death_signal(),
            )
        except BaseException:
            log.close()
            raise
        self.pids.append(self.proc.pid)
        assert self.proc.stdout is not None
        self._reader = threading.Thread(
            target=self._pump,
            args=(self.proc.stdout, log, self.generation),
            name=f"auh-sil-{self.name}-{self.generation}",
            daemon=True,
        )
        self._reader.start()

    def _pump(self, stream: IO[str], log: IO[str], generation: int) -> None:
        try:
            for raw in stream:
                line = raw.rstrip("\r\n")
                log.write(line + "\n")
                log.flush()
                self.tail.append(line)
                self._events.put((self.name, generation, line))
        finally:
            stream.close()
            log.close()
            self._events.put((self.name, generation, None))

    def signal_group(self, signum: int) -> None:
        """Send ``signum`` to the child's whole process group (gone already is fine)."""
        if self.proc is None:
            return
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(self.proc.pid, signum)

    def stop(self, grace_s: float) -> int | None:
        """SIGTERM (and SIGCONT) the group, SIGKILL it after ``grace_s``; reap, join the reader.
        Returns the exit code (negative: killed by that signal), None if never started."""
        proc = self.proc
        if proc is None:
            return None
        if proc.poll() is None:
            self.signal_group(signal.SIGTERM)
            self.signal_group(signal.SIGCONT)
            try:
                proc.wait(grace_s)
            except subprocess.TimeoutExpired:
                self.signal_group(signal.SIGKILL)
                proc.wait()
        # Anything the child left in its group (it should leave nothing) goes with it.
        self.signal_group(signal.SIGKILL)
        if self._reader is not None:
            self._reader.join(grace_s)
        return proc.returncode


@dataclass
class Outcome:
    """What the supervised run did: B1's exit code, B2's restarts, the pids, and two wall times:
    ``b2_ready_s`` from the start to B2's READY, ``wall_s`` from B1's start to its exit (the
    mission itself)."""

    b1_returncode: int
    b2_restarts: int
    b2_ready_s: float
    wall_s: float
    b1_pids: list[int] = field(default_factory=list)
    b2_pids: list[int] = field(default_factory=list)
    b1_tail: list[str] = field(default_factory=list)
    last_progress: Progress | None = None


class Supervisor:
    """Runs B2 then B1 to the end of B1, restarting B2 on the same port if it dies meanwhile.

    The shell that owns the processes and the wall clock; :meth:`run` always stops both children
    before it returns or raises.
    """

    def __init__(
        self,
        b2_argv: list[str],
        b1_argv: list[str],
        log_dir: Path,
        display: Display,
        *,
        timeout_s: float | None = None,
        start_timeout_s: float = START_TIMEOUT_S,
        grace_s: float = GRACE_S,
        max_b2_restarts: int = MAX_B2_RESTARTS,
        on_line: LineHook | None = None,
    ) -> None:
        self._events: queue.Queue[tuple] = queue.Queue()
        self.b2 = Child("b2", b2_argv, log_dir / "b2.log", self._events)
        self.b1 = Child("b1", b1_argv, log_dir / "b1.log", self._events)
        self.display = display
        self.timeout_s = timeout_s
        self.start_timeout_s = start_timeout_s
        self.grace_s = grace_s
        self.max_b2_restarts = max_b2_restarts
        self.on_line = on_line
        self.b2_restarts = 0
        self.last_progress: Progress | None = None
        self._b2_ready = False
        self._eof: set[tuple[str, int]] = set()

    def run(self) -> Outcome:
        started = time.monotonic()
        deadline = None if self.timeout_s is None else started + self.timeout_s
        try:
            self._start_b2()
            self._wait_b2_ready(deadline)
            b2_ready_s = time.monotonic() - started
            self.display.message(f"b2 ready after {b2_ready_s:.1f} s")
            b1_started = time.monotonic()
            self.b1.start()
            self.display.message(f"b1 pid={self.b1.pid}")
            returncode = self._run_b1(deadline)
            wall_s = time.monotonic() - b1_started
        finally:
            with _signals_blocked():
                self.b1.stop(self.grace_s)
                self.b2.stop(self.grace_s)
                self._drain()
            self.display.finish()
        return Outcome(
            b1_returncode=returncode,
            b2_restarts=self.b2_restarts,
            b2_ready_s=b2_ready_s,
            wall_s=wall_s,
            b1_pids=list(self.b1.pids),
            b2_pids=list(self.b2.pids),
            b1_tail=list(self.b1.tail),
            last_progress=self.last_progress,
        )

    def _start_b2(self) -> None:
        self._b2_ready = False
        self.b2.start()
        self.display.message(f"b2 pid={self.b2.pid}")

    def _wait_b2_ready(self, deadline: float | None) -> None:
        start_by = time.monotonic() + self.start_timeout_s
        while not self._b2_ready:
            self._pump_events(0.1)
            if self._b2_ready:
                return
            if not self.b2.running():
                code = self.b2.proc.returncode if self.b2.proc else None
                self._drain_child(self.b2)
                raise ChildFailed("b2", f"{describe_exit(code)} before READY", list(self.b2.tail))
            now = time.monotonic()
            if now > start_by:
                raise ChildFailed(
                    "b2", f"no READY within {self.start_timeout_s:g} s", list(self.b2.tail)
                )
            self._check_deadline(deadline, now)

    def _run_b1(self, deadline: float | None) -> int:
        restart_start_by: float | None = None
        while True:
            self._pump_events(0.1)
            if not self.b1.running():
                self._drain_child(self.b1)
                assert self.b1.proc is not None
                return self.b1.proc.returncode
            now = time.monotonic()
            if self._b2_ready:
                restart_start_by = None
            elif restart_start_by is not None and now > restart_start_by:
                raise ChildFailed(
                    "b2",
                    f"no READY within {self.start_timeout_s:g} s after a restart",
                    list(self.b2.tail),
                )
            if not self.b2.running():
                self._restart_b2()
                restart_start_by = time.monotonic() + self.start_timeout_s
            self._check_deadline(deadline, now)

    def _restart_b2(self) -> None:
        assert self.b2.proc is not None
        code = self.b2.proc.returncode
        if self.b2_restarts >= self.max_b2_restarts:
            raise ChildFailed(
                "b2",
                f"{describe_exit(code)} after {self.b2_restarts} restarts; giving up",
                list(self.b2.tail),
            )
        self.b2_restarts += 1
        self.display.message(
            f"b2 {describe_exit(code)} while b1 runs: restart {self.b2_restarts} on the same port"
        )
        self.b2.stop(self.grace_s)
        time.sleep(RESTART_DELAY_S)
        self._start_b2()

    def _check_deadline(self, deadline: float | None, now: float) -> None:
        if deadline is not None and now > deadline:
            raise RunTimeout(f"the run took longer than {self.timeout_s:g} s")

    def _pump_events(self, wait_s: float, batch: int = 2000) -> None:
        """Handle pending log lines, waiting up to ``wait_s`` for the first one. At most
        ``batch`` at a time: a child logging flat out must not keep the supervisor from
        noticing an exit or the timeout."""
        try:
            event = self._events.get(timeout=wait_s)
        except queue.Empty:
            return
        for _ in range(batch):
            self._handle(*event)
            try:
                event = self._events.get_nowait()
            except queue.Empty:
                return
        self._handle(*event)

    def _handle(self, name: str, generation: int, line: str | None) -> None:
        if line is None:
            self._eof.add((name, generation))
            return
        if name == "b2" and generation == self.b2.generation and READY_MARK in line:
            self._b2_ready = True
        if name == "b1":
            progress = parse_progress(line)
            if progress is not None:
                self.last_progress = progress
                self.display.progress(progress)
        if self.on_line is not None:
            self.on_line(self, name, line)

    def _drain_child(self, child: Child, wait_s: float = 5.0) -> None:
        """After ``child`` exited: handle its remaining lines, up to its end of output."""
        until = time.monotonic() + wait_s
        while (child.name, child.generation) not in self._eof and time.monotonic() < until:
            self._pump_events(0.05)

    def _drain(self) -> None:
        while True:
            try:
                name, generation, line = self._events.get_nowait()
            except queue.Empty:
                return
            if line is None:
                self._eof.add((name, generation))


@contextlib.contextmanager
def _signals_blocked() -> Iterator[None]:
    """Hold Ctrl-C, SIGTERM and SIGHUP while the children are being stopped: a second Ctrl-C
    must not abandon them half-stopped. Pending signals are delivered on the way out."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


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
    return argv


def run_mission(
    options: RunOptions, display: Display | None = None, on_line: LineHook | None = None
) -> dict:
    """Fly one SIL mission and build its report and pictures. Returns the report.

    Raises :class:`SilError` (B1 failed, B2 could not be kept up, the timeout) after both
    children are stopped; a config or scenario error is raised before anything starts.
    """
    from sim import load_scenario, report

    display = display or Display(sys.stderr)
    scenario = load_scenario(options.scenario)
    out_dir = options.out_dir
    out_dir.mkdir(parents=True, exist_ok=True)
    endpoint = f"tcp://127.0.0.1:{free_tcp_port()}"
    display.message(f"scenario {options.scenario}, b2 on {endpoint}, telemetry in {out_dir}")
    supervisor = Supervisor(
        b2_command(endpoint, options.b2_config),
        b1_command(options, endpoint),
        out_dir,
        display,
        timeout_s=options.timeout_s,
        start_timeout_s=options.start_timeout_s,
        on_line=on_line,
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
    commands = parser.add_subparsers(dest="command", required=True)
    run = commands.add_parser("run", help="fly one mission against the simulator")
    run.add_argument(
        "scenario",
        nargs="?",
        default=DEFAULT_SCENARIO,
        help=f"a built-in name or a scenario file (default {DEFAULT_SCENARIO})",
    )
    run.add_argument("--out", required=True, type=Path, help="directory for telemetry and report")
    run.add_argument("--seed", type=int, help="the simulator's seed (default: the scenario's)")
    run.add_argument("--realtime", action="store_true", help="run at wall-clock pace")
    run.add_argument("--timeout", type=float, help="wall seconds before the run is stopped")
    run.add_argument("--log-level", choices=("debug", "info"), default="info", help="B1's")
    run.add_argument("--b1-config", type=Path, help="B1's config file")
    run.add_argument("--b2-config", type=Path, help="B2's config file")
    run.add_argument("--no-plots", action="store_true", help="write report.json only")
    commands.add_parser("scenarios", help="list the built-in scenarios")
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
    if args.command == "scenarios":
        return _print_scenarios()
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
