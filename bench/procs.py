"""Child processes of the benchmarks: CPU pinning, start until READY, stop with the footprint.

Starting, waiting, stopping and reaping are :mod:`sim.processes`' (a child's stderr goes to a log
file, never a pipe that could fill and stall it; readiness is the first log line that holds the
ready token; footprint comes from ``os.wait4`` on the child itself: peak RSS and user + system CPU
seconds as the kernel accounted them). What is the benchmarks' own is here: the pinning plans,
and starting a child pinned from before its first instruction.
"""

from __future__ import annotations

import os
import re
import subprocess
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from sim import processes
from sim.processes import ChildError, Usage, exited, log_tail, python_module, reap, stop

__all__ = [
    "PIN_MODES",
    "ChildError",
    "PinPlan",
    "Usage",
    "exited",
    "log_tail",
    "pin_plan",
    "python_module",
    "reap",
    "spawn",
    "stop",
    "wait_ready",
]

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


def _affinity(cpus: frozenset[int] | None) -> processes.Preexec | None:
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
    return processes.spawn(argv, log_path, env=env, stdout=stdout, preexec=_affinity(cpus))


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
    match = processes.wait_for(
        proc, log_path, re.escape(token), timeout_s=timeout_s, poll_s=poll_s, what=token
    )
    return time.perf_counter() - start, match.string
