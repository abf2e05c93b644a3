"""The supervisor of a SIL run: B2, then B1, each in its own process group, run the way systemd
runs the units on the boards (see :mod:`sim.sil` for the rules), with their logs followed for
READY, B1's progress and the hooks of the tests.

The shell that owns the processes and the wall clock; the processes themselves are started,
stopped and reaped by :mod:`sim.processes`.
"""

from __future__ import annotations

import contextlib
import os
import queue
import re
import signal
import subprocess
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from sim import processes
from sim.display import Display, Progress, parse_progress
from sim.processes import describe_exit

READY_MARK = "READY"
TAIL_LINES = 30

ANY_LOOPBACK_PORT = "tcp://127.0.0.1:0"
"""Where a supervised B2 binds first: a port the kernel picks at bind time. A port probed free
beforehand can be taken by any process's outgoing connection during the second or two B2 takes
to start, and B2 then fails with "Address already in use"."""

_READY_BIND = re.compile(r"READY bind=(\S+)")


def ready_endpoint(line: str) -> str | None:
    """The endpoint B2's READY line says it listens on, or None if ``line`` names none."""
    found = _READY_BIND.search(line)
    return found.group(1) if found else None


START_TIMEOUT_S = 300.0
"""How long a child may take to say READY. Generous: a cold numba cache compiles every VFH+ stage
before B2 binds, which takes tens of seconds on a two-core machine."""

GRACE_S = processes.GRACE_S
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

Command = Callable[[str], list[str]]
"""A child's argv for an endpoint: where B2 binds, or where B1 connects."""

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


class Child:
    """One supervised OS process in its own process group, its output written straight into a
    log file (:func:`sim.processes.spawn`) and followed line by line from there, a tail kept for
    error messages, and events for the supervisor."""

    def __init__(
        self, name: str, argv: list[str], log_path: Path, events: queue.Queue[tuple]
    ) -> None:
        self.name = name
        self.argv = argv
        self.log_path = log_path
        self.pids: list[int] = []
        self.tail: deque[str] = deque(maxlen=TAIL_LINES)
        self.generation = 0
        self.proc: subprocess.Popen[bytes] | None = None
        self.ready_line: str | None = None
        """The READY line of the generation now running; None until it says READY."""
        self._events = events
        self._reader: threading.Thread | None = None

    @property
    def pid(self) -> int | None:
        return self.proc.pid if self.proc is not None else None

    def running(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def attach(self, events: queue.Queue[tuple]) -> None:
        """Send this child's lines to ``events`` from now on: a B2 that serves run after run
        reports to the supervisor of the run at hand."""
        self._events = events

    def start(self) -> None:
        """Spawn (or respawn) the process; a new generation, so late lines of the previous one
        are told apart. A respawn appends to the same log, and is followed from where it starts."""
        self.generation += 1
        self.ready_line = None
        offset = _size(self.log_path)
        self.proc = processes.spawn(
            self.argv,
            self.log_path,
            env=dict(os.environ, PYTHONUNBUFFERED="1"),
            append=True,
            own_session=True,
            die_with_parent=True,
        )
        self.pids.append(self.proc.pid)
        self._reader = threading.Thread(
            target=self._follow,
            args=(self.proc, processes.LogFollower(self.log_path, offset), self.generation),
            name=f"auh-sil-{self.name}-{self.generation}",
            daemon=True,
        )
        self._reader.start()

    def _follow(
        self, proc: subprocess.Popen[bytes], follower: processes.LogFollower, generation: int
    ) -> None:
        try:
            while True:
                gone = processes.exited(proc)
                lines = follower.read(final=gone)
                for line in lines:
                    self.tail.append(line)
                    self._events.put((self.name, generation, line))
                if gone:
                    return
                if not lines:
                    time.sleep(processes.POLL_S)
        finally:
            self._events.put((self.name, generation, None))

    def signal_group(self, signum: int) -> None:
        """Send ``signum`` to the child's whole process group (gone already is fine)."""
        if self.proc is not None:
            processes.send(self.proc, signum, group=True)

    def stop(self, grace_s: float) -> int | None:
        """SIGTERM (and SIGCONT) the group, SIGKILL it after ``grace_s``; reap, and let the
        follower read the last lines. Returns the exit code (negative: killed by that signal),
        None if never started."""
        if self.proc is None:
            return None
        returncode = processes.stop(self.proc, grace_s, group=True).returncode
        if self._reader is not None:
            self._reader.join(grace_s)
        return returncode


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

    B2 binds ``bind`` (by default a port the kernel picks); B1 connects to the endpoint B2's
    READY line names, and a restarted B2 binds that same endpoint again, as a unit with a fixed
    port would on the boards.

    ``b2``: a B2 that serves run after run (a campaign worker's, :func:`serving_b2`), as the B2
    unit on the board serves one B1 process after another, each in a session of its own. It is
    used if it is running and has said READY (its READY line is handed to ``on_line`` again, for
    this run), started if not, and left running when the run ends well; a run that raises stops
    it too, so that a wedged B2 cannot fail the runs after it. Its lines of this run are copied
    to this run's ``b2.log``.

    The shell that owns the processes and the wall clock; :meth:`run` always stops B1, and B2
    unless it serves on, before it returns or raises.
    """

    def __init__(
        self,
        b2_command: Command,
        b1_command: Command,
        log_dir: Path,
        display: Display,
        *,
        bind: str = ANY_LOOPBACK_PORT,
        timeout_s: float | None = None,
        start_timeout_s: float = START_TIMEOUT_S,
        grace_s: float = GRACE_S,
        max_b2_restarts: int = MAX_B2_RESTARTS,
        on_line: LineHook | None = None,
        b2: Child | None = None,
    ) -> None:
        self._events: queue.Queue[tuple] = queue.Queue()
        self.b2_command = b2_command
        self.b1_command = b1_command
        self.endpoint = bind
        self.serving = b2 is not None
        """Whether B2 serves on after this run (``b2`` was given)."""
        self.log_dir = log_dir
        # B2's argv is built when it is started (run, or a restart), for the endpoint then.
        if b2 is None:
            self.b2 = Child("b2", [], log_dir / "b2.log", self._events)
        else:
            self.b2 = b2
            b2.attach(self._events)
        self.b1 = Child("b1", [], log_dir / "b1.log", self._events)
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
        log_from = _size(self.b2.log_path) if self.serving else 0
        ended_well = False
        try:
            if self.serving and self.b2.running() and self.b2.ready_line is not None:
                self._b2_serving(self.b2.ready_line)
            else:
                if self.b2.running():  # a serving B2 started but never ready: start afresh
                    self.b2.stop(self.grace_s)
                self.b2.argv = self.b2_command(self.endpoint)
                self._start_b2()
                self._wait_b2_ready(deadline)
            b2_ready_s = time.monotonic() - started
            self.display.message(f"b2 on {self.endpoint}, ready after {b2_ready_s:.1f} s")
            b1_started = time.monotonic()
            self.b1.argv = self.b1_command(self.endpoint)
            self.b1.start()
            self.display.message(f"b1 pid={self.b1.pid}")
            returncode = self._run_b1(deadline)
            wall_s = time.monotonic() - b1_started
            ended_well = True
        finally:
            with _signals_blocked():
                self.b1.stop(self.grace_s)
                if not (self.serving and ended_well):
                    self.b2.stop(self.grace_s)
                self._drain()
                if self.serving:
                    _copy_from(self.b2.log_path, log_from, self.log_dir / "b2.log")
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

    def owned_pids(self) -> list[int]:
        """The process groups this run started and should have ended: B1's, and B2's but for a
        serving B2 that still runs."""
        live = self.b2.pid if self.serving and self.b2.running() else None
        return [*self.b1.pids, *(pid for pid in self.b2.pids if pid != live)]

    def _b2_serving(self, ready_line: str) -> None:
        """A serving B2 that said READY before this run: its endpoint, and its READY line to
        ``on_line`` as if it had just said it."""
        self._b2_ready = True
        self.endpoint = ready_endpoint(ready_line) or self.endpoint
        self.display.message(f"b2 pid={self.b2.pid} serving on {self.endpoint}")
        if self.on_line is not None:
            self.on_line(self, "b2", ready_line)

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
        self.b2.argv = self.b2_command(self.endpoint)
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
            self.b2.ready_line = line
            self.endpoint = ready_endpoint(line) or self.endpoint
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


def serving_b2(log_path: Path) -> Child:
    """A B2 to hand to one :class:`Supervisor` after another (``b2=``): not started until the
    first run needs it, logging to ``log_path``; each run copies its own lines out."""
    return Child("b2", [], log_path, queue.Queue())


def _size(path: Path) -> int:
    return path.stat().st_size if path.exists() else 0


def _copy_from(source: Path, offset: int, target: Path) -> None:
    """The bytes of ``source`` from ``offset`` on, into ``target`` (replaced)."""
    if not source.exists():
        target.write_bytes(b"")
        return
    with open(source, "rb") as handle:
        handle.seek(offset)
        target.write_bytes(handle.read())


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
