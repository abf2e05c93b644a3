"""Child processes of the host tools and the tests: start one with its output in a log file, wait
for a line in that log, stop it (SIGTERM, then SIGKILL), say how it ended, reap it with what the
kernel accounted, and listen to its sd_notify messages as systemd does.

A child's output always goes to a file, never to a pipe: a pipe that nobody reads fills at
64 KiB and then blocks the child in its next write, so a chatty child that is only read until
READY would stall. Whoever wants the lines follows the file (:class:`LogFollower`).

Host only (POSIX; the parent-death signal is Linux's). The SIL orchestrator (:mod:`sim.supervisor`),
the benchmarks (:mod:`bench.procs`) and the end-to-end tests all start their children here.
"""

from __future__ import annotations

import contextlib
import math
import os
import queue
import re
import signal
import socket
import subprocess
import sys
import threading
import time
import uuid
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import IO

LOG = -100
"""``stdout=LOG``: the child's stdout goes into its log file too (stderr always does)."""

GRACE_S = 10.0
"""Between SIGTERM and SIGKILL: our children close in well under a second, so this only matters
for one that is wedged."""

POLL_S = 0.005
"""How often a follower looks for new lines (and a waiter for the child's exit)."""

TAIL_LINES = 15
"""Log lines quoted when a child fails."""

Preexec = Callable[[], None]
Stdout = int | IO[bytes] | None


class ChildError(RuntimeError):
    """A child did not log what was waited for, or failed; the message ends with its log's tail."""


@dataclass(frozen=True)
class Usage:
    """What the kernel accounted for an exited child (NaN where the child was reaped elsewhere)."""

    returncode: int
    peak_rss_mb: float
    cpu_s: float


def python_module(module: str, *args: str) -> list[str]:
    """argv that runs ``python -m module args...`` with this interpreter."""
    return [sys.executable, "-m", module, *args]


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


def parent_death_signal() -> Preexec | None:
    """A ``preexec_fn`` asking Linux to SIGTERM the child if this process dies (even by SIGKILL,
    which no ``finally`` can see); None where prctl is not available."""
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


def _chain(steps: Sequence[Preexec | None]) -> Preexec | None:
    wanted = [step for step in steps if step is not None]
    if not wanted:
        return None

    def preexec() -> None:
        for step in wanted:
            step()

    return preexec


def spawn(
    argv: Sequence[str],
    log_path: Path,
    *,
    env: Mapping[str, str] | None = None,
    stdout: Stdout = LOG,
    append: bool = False,
    own_session: bool = False,
    die_with_parent: bool = False,
    preexec: Preexec | None = None,
) -> subprocess.Popen[bytes]:
    """Start ``argv`` with its stderr (and, with ``stdout=LOG``, its stdout) written straight into
    ``log_path``, truncated first unless ``append``.

    ``own_session``: the child leads a new session and process group, so a Ctrl-C on the
    terminal does not reach it and :func:`stop` can signal everything it started.
    ``die_with_parent``: Linux SIGTERMs it if this process dies. ``preexec`` runs in the child
    between fork and exec (after the parent-death request), e.g. to pin its CPUs.
    """
    with open(log_path, "ab" if append else "wb") as log:
        return subprocess.Popen(
            list(argv),
            stdin=subprocess.DEVNULL,
            stdout=log if stdout == LOG else stdout,
            stderr=log,
            env=None if env is None else dict(env),
            start_new_session=own_session,
            preexec_fn=_chain([parent_death_signal() if die_with_parent else None, preexec]),
        )


class LogFollower:
    """The lines of a growing log file from byte ``offset`` on, read as they are written."""

    def __init__(self, path: Path, offset: int = 0) -> None:
        self.path = path
        self.offset = offset
        self._partial = b""

    def read(self, final: bool = False) -> list[str]:
        """The complete lines written since the last call, without their line ends. A line still
        being written waits for its end, unless ``final`` (the writer has exited)."""
        try:
            with open(self.path, "rb") as handle:
                handle.seek(self.offset)
                data = handle.read()
        except FileNotFoundError:
            data = b""
        self.offset += len(data)
        *complete, self._partial = (self._partial + data).split(b"\n")
        if final and self._partial:
            complete.append(self._partial)
            self._partial = b""
        return [raw.decode("utf-8", errors="replace").rstrip("\r") for raw in complete]


def log_tail(log_path: Path, lines: int = TAIL_LINES) -> str:
    """The last ``lines`` lines of a child's log (for error messages)."""
    try:
        text = log_path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return ""
    return "\n".join(text.splitlines()[-lines:])


def _name(proc: subprocess.Popen[bytes]) -> str:
    """``-m avoider_b2`` for ``python -m avoider_b2 ...``: what to call the child in a message."""
    given = proc.args
    args = [str(a) for a in given] if isinstance(given, list | tuple) else [str(given)]
    return " ".join(args[1:3]) if len(args) > 2 else args[0]


def exited(proc: subprocess.Popen[bytes]) -> bool:
    """True once the child has exited, without reaping it (its usage stays for :func:`reap`)."""
    if proc.returncode is not None:
        return True
    try:
        info = os.waitid(os.P_PID, proc.pid, os.WEXITED | os.WNOHANG | os.WNOWAIT)
    except ChildProcessError:
        return True  # reaped already, by Popen on another thread
    return info is not None


def wait_for(
    proc: subprocess.Popen[bytes],
    log_path: Path,
    pattern: str | re.Pattern[str],
    *,
    timeout_s: float,
    poll_s: float = POLL_S,
    what: str | None = None,
    tail_lines: int = TAIL_LINES,
) -> re.Match[str]:
    """Block until the child logs a line in which ``pattern`` (a regular expression) is found;
    returns that match (its ``string`` is the whole line). Raises ChildError, with the log's
    tail, if the child exits or ``timeout_s`` passes first; ``what`` names the pattern there."""
    regex = re.compile(pattern)
    what = regex.pattern if what is None else what
    follower = LogFollower(log_path)
    deadline = time.monotonic() + timeout_s
    while True:
        gone = exited(proc)
        for line in follower.read(final=gone):
            match = regex.search(line)
            if match is not None:
                return match
        if gone:
            tail = log_tail(log_path, tail_lines)
            raise ChildError(f"{_name(proc)} exited before {what}:\n{tail}")
        if time.monotonic() > deadline:
            tail = log_tail(log_path, tail_lines)
            raise ChildError(f"no {what} within {timeout_s:g} s:\n{tail}")
        time.sleep(poll_s)


def send(proc: subprocess.Popen[bytes], signum: int, *, group: bool = False) -> None:
    """Send ``signum`` to the child, or with ``group`` to its whole process group (the child must
    lead one: ``own_session``). A child that is gone already is fine."""
    with contextlib.suppress(ProcessLookupError, PermissionError):
        if group:
            os.killpg(proc.pid, signum)
        else:
            os.kill(proc.pid, signum)


def reap(
    proc: subprocess.Popen[bytes], timeout_s: float = GRACE_S, *, group: bool = False
) -> Usage:
    """Wait for the child to exit, SIGKILLing it (or its group) after ``timeout_s``, and return
    what the kernel accounted: peak RSS and user + system CPU seconds, from ``os.wait4``."""
    if proc.returncode is not None:
        return Usage(proc.returncode, math.nan, math.nan)
    deadline = time.monotonic() + timeout_s
    try:
        while True:
            pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
            if pid == proc.pid:
                break
            if time.monotonic() > deadline:
                send(proc, signal.SIGKILL, group=group)
                pid, status, usage = os.wait4(proc.pid, 0)
                break
            time.sleep(POLL_S)
    except ChildProcessError:
        # Popen reaped it on another thread: its exit code is there, its usage is lost.
        return Usage(proc.wait(), math.nan, math.nan)
    proc.returncode = os.waitstatus_to_exitcode(status)
    # ru_maxrss is in KiB on Linux.
    return Usage(proc.returncode, usage.ru_maxrss / 1024.0, usage.ru_utime + usage.ru_stime)


def stop(proc: subprocess.Popen[bytes], grace_s: float = GRACE_S, *, group: bool = False) -> Usage:
    """Stop the child as systemd does: SIGTERM (with SIGCONT, so a paused child can act on it),
    SIGKILL after ``grace_s``; reap it. With ``group`` the signals go to its whole process group,
    and whatever the child left in it is SIGKILLed afterwards."""
    # os.kill, not Popen.send_signal: that polls, which would reap the child and lose its usage.
    if not exited(proc):
        send(proc, signal.SIGTERM, group=group)
        send(proc, signal.SIGCONT, group=group)
    usage = reap(proc, grace_s, group=group)
    if group:
        send(proc, signal.SIGKILL, group=True)
    return usage


class LoggedProcess:
    """A child in a session of its own with its output in ``log_path``; :meth:`stop` (or leaving
    a ``with`` block) takes its whole process group, so nothing it started is left."""

    def __init__(
        self,
        argv: Sequence[str],
        log_path: Path,
        *,
        env: Mapping[str, str] | None = None,
        stdout: Stdout = LOG,
    ) -> None:
        self.argv = list(argv)
        self.log_path = log_path
        self.proc = spawn(self.argv, log_path, env=env, stdout=stdout, own_session=True)

    @property
    def pid(self) -> int:
        return self.proc.pid

    def log(self) -> str:
        return self.log_path.read_text(encoding="utf-8", errors="replace")

    def lines(self) -> list[str]:
        return self.log().splitlines()

    def running(self) -> bool:
        return self.proc.poll() is None

    def wait_for(self, pattern: str | re.Pattern[str], timeout_s: float) -> re.Match[str]:
        """The first log line matching ``pattern`` (see :func:`wait_for`), from the log's start."""
        return wait_for(self.proc, self.log_path, pattern, timeout_s=timeout_s, tail_lines=40)

    def stop(self, grace_s: float = GRACE_S) -> int:
        """SIGTERM the group, SIGKILL it after ``grace_s``; returns the exit status."""
        return stop(self.proc, grace_s, group=True).returncode

    def __enter__(self) -> LoggedProcess:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        value: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.stop()


class NotifyListener:
    """A stand-in for systemd's notify socket: an AF_UNIX datagram socket at ``address`` (a path,
    or ``@name`` for an abstract one; a fresh abstract name by default). A thread takes every
    datagram as it comes, since a queue left full would block the sender; :meth:`recv` hands
    them out in order. ``received`` holds every one so far."""

    def __init__(self, address: str | None = None) -> None:
        self.address = address or f"@auh-notify-{uuid.uuid4().hex}"
        self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM | socket.SOCK_CLOEXEC)
        abstract = self.address.startswith("@")
        self.sock.bind("\0" + self.address[1:] if abstract else self.address)
        self.sock.settimeout(0.1)
        self.received: list[str] = []
        self._pending: queue.Queue[str] = queue.Queue()
        self._closing = threading.Event()
        self._thread = threading.Thread(target=self._take, name="notify-listener", daemon=True)
        self._thread.start()

    def _take(self) -> None:
        while not self._closing.is_set():
            try:
                data = self.sock.recv(4096)
            except TimeoutError:
                continue
            except OSError:
                return
            message = data.decode()
            self.received.append(message)
            self._pending.put(message)

    def recv(self, timeout_s: float) -> str | None:
        """The next message not handed out yet (one datagram, decoded), or None after
        ``timeout_s``."""
        try:
            return self._pending.get(timeout=timeout_s)
        except queue.Empty:
            return None

    def drain(self, settle_s: float = 0.05) -> list[str]:
        """Every message that has come and not been handed out, up to a pause of ``settle_s``."""
        drained = []
        while (message := self.recv(settle_s)) is not None:
            drained.append(message)
        return drained

    def wait_for(self, count: int, timeout_s: float = 10.0) -> list[str]:
        """Every message received, once there are ``count`` (or ``timeout_s`` has passed)."""
        deadline = time.monotonic() + timeout_s
        while len(self.received) < count and time.monotonic() < deadline:
            time.sleep(0.01)
        return list(self.received)

    def close(self) -> None:
        self._closing.set()
        self._thread.join(timeout=5)
        self.sock.close()
        if not self.address.startswith("@"):
            Path(self.address).unlink(missing_ok=True)
