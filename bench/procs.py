"""Child processes of the benchmarks: CPU pinning, start until READY, stop with the footprint.

A child's stderr goes to a log file (never a pipe that could fill and stall it); readiness is the
first log line that holds the ready token. Footprint comes from ``os.wait4`` on the child itself:
peak RSS and user + system CPU seconds as the kernel accounted them.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

PIN_MODES = ("same", "split", "none")


@dataclass(frozen=True)
class PinPlan:
    """CPUs for the server and the client process of a pair (None: leave the affinity alone)."""

    mode: str
    server: frozenset[int] | None
    client: frozenset[int] | None

    def describe(self) -> dict[str, object]:
        """The pinning as it goes into a benchmark's context block."""
        return {
            "mode": self.mode,
            "server_cpus": sorted(self.server) if self.server is not None else None,
            "client_cpus": sorted(self.client) if self.client is not None else None,
        }


def pin_plan(mode: str, allowed: Iterable[int]) -> PinPlan:
    """``same``: both on one CPU, the highest-numbered allowed one (CPU 0 takes most device
    interrupts); ``split``: server and client on two different CPUs; ``none``: no pinning."""
    cpus = sorted(allowed)
    if mode == "none":
        return PinPlan(mode, None, None)
    if not cpus:
        raise ValueError("pinning: no CPU is allowed for this process")
    if mode == "same":
        return PinPlan(mode, frozenset(cpus[-1:]), frozenset(cpus[-1:]))
    if mode == "split":
        if len(cpus) < 2:
            raise ValueError(f"--pin split needs 2 CPUs, this process may use only {cpus}")
        return PinPlan(mode, frozenset(cpus[-1:]), frozenset(cpus[-2:-1]))
    raise ValueError(f"--pin must be one of {', '.join(PIN_MODES)}, got {mode!r}")


@dataclass(frozen=True)
class Usage:
    """What the kernel accounted for an exited child."""

    returncode: int
    peak_rss_mb: float
    cpu_s: float


class ChildError(RuntimeError):
    """A child did not become ready, or failed; the message carries the tail of its log."""


def _affinity(cpus: frozenset[int] | None):  # type: ignore[no-untyped-def]
    if cpus is None:
        return None

    def pin() -> None:
        os.sched_setaffinity(0, cpus)

    return pin


def spawn(
    argv: Sequence[str],
    *,
    log_path: Path,
    cpus: frozenset[int] | None = None,
    env: dict[str, str] | None = None,
    stdout: int | None = subprocess.DEVNULL,
) -> subprocess.Popen[bytes]:
    """Start ``argv`` with stderr into ``log_path`` and, when ``cpus`` is given, pinned to them
    from before its first instruction (the affinity is set between fork and exec, so every
    thread it later starts inherits it)."""
    with open(log_path, "wb") as log:
        return subprocess.Popen(
            list(argv),
            stdin=subprocess.DEVNULL,
            stdout=stdout,
            stderr=log,
            env=env,
            preexec_fn=_affinity(cpus),
        )


def python_module(module: str, *args: str) -> list[str]:
    """argv that runs ``python -m module args...`` with this interpreter."""
    return [sys.executable, "-m", module, *args]


def log_tail(log_path: Path, lines: int = 15) -> str:
    """The last ``lines`` lines of a child's log (for error messages)."""
    try:
        text = log_path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return ""
    return "\n".join(text.splitlines()[-lines:])


def _name(proc: subprocess.Popen[bytes]) -> str:
    args = [str(a) for a in proc.args]  # type: ignore[union-attr]
    return " ".join(args[1:3]) if len(args) > 2 else args[0]


def exited(proc: subprocess.Popen[bytes]) -> bool:
    """True once the child has exited, without reaping it (its usage stays for :func:`reap`)."""
    if proc.returncode is not None:
        return True
    info = os.waitid(os.P_PID, proc.pid, os.WEXITED | os.WNOHANG | os.WNOWAIT)
    return info is not None


def wait_ready(
    proc: subprocess.Popen[bytes],
    log_path: Path,
    *,
    token: str = "READY",
    timeout_s: float = 60.0,
    poll_s: float = 0.002,
) -> tuple[float, str]:
    """Block until the child logs a line holding ``token``. Returns (seconds from now until
    then, that line). Raises ChildError if it exits or the timeout passes first."""
    start = time.perf_counter()
    while True:
        try:
            text = log_path.read_text(encoding="utf-8", errors="replace")
        except OSError:
            text = ""
        for line in text.splitlines():
            if token in line:
                return time.perf_counter() - start, line
        if exited(proc):
            raise ChildError(f"{_name(proc)} exited before {token}:\n{log_tail(log_path)}")
        if time.perf_counter() - start > timeout_s:
            raise ChildError(f"no {token} within {timeout_s:g} s:\n{log_tail(log_path)}")
        time.sleep(poll_s)


def reap(proc: subprocess.Popen[bytes], timeout_s: float = 10.0) -> Usage:
    """Wait for the child to exit (killing it after ``timeout_s``) and return its usage.
    A child something else already reaped reports NaN usage."""
    if proc.returncode is not None:
        return Usage(proc.returncode, math.nan, math.nan)
    deadline = time.monotonic() + timeout_s
    while True:
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid == proc.pid:
            break
        if time.monotonic() > deadline:
            proc.kill()
            pid, status, usage = os.wait4(proc.pid, 0)
            break
        time.sleep(0.005)
    proc.returncode = os.waitstatus_to_exitcode(status)
    # ru_maxrss is in KiB on Linux.
    return Usage(proc.returncode, usage.ru_maxrss / 1024.0, usage.ru_utime + usage.ru_stime)


def stop(proc: subprocess.Popen[bytes], timeout_s: float = 10.0) -> Usage:
    """Ask the child to stop (SIGTERM, as systemd does) and reap it."""
    # os.kill, not Popen.send_signal: that polls, which would reap the child and lose its usage.
    if not exited(proc):
        os.kill(proc.pid, signal.SIGTERM)
    return reap(proc, timeout_s)
