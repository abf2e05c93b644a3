"""Start real auh-b2, auh-b1 and proxy processes for the fault tests, each logging to a file
(:class:`sim.processes.LoggedProcess`), and always clean up."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from sim.processes import LoggedProcess

READY_TIMEOUT_S = 180.0  # a cold numba cache on a busy 2-core machine


def start_and_wait(
    command: list[str], pattern: str, log_path: Path, timeout_s: float = READY_TIMEOUT_S
) -> tuple[LoggedProcess, re.Match[str]]:
    """Start ``command`` logging to ``log_path`` and wait for a line matching ``pattern``; the
    child is stopped again if it never comes."""
    child = LoggedProcess(command, log_path)
    try:
        return child, child.wait_for(pattern, timeout_s)
    except BaseException:
        child.stop()
        raise


def b1_argv(endpoint: str, telemetry: Path, *extra: str) -> list[str]:
    """``auh-b1`` (sim backend) connected to ``endpoint`` in plaintext, telemetry into a dir."""
    return [
        sys.executable,
        "-m",
        "controller_b1",
        "--connect",
        endpoint,
        "--plaintext",
        "--telemetry",
        str(telemetry),
        *extra,
    ]


def failsafe_config(path: Path, **failsafe: float) -> list[str]:
    """``--config FILE`` for an ``auh-b1`` whose ``[failsafe]`` table sets ``failsafe`` (every
    other key at its default), the file written to ``path``."""
    lines = ["[failsafe]", *(f"{key} = {value!r}" for key, value in failsafe.items())]
    path.write_text("\n".join(lines) + "\n")
    return ["--config", str(path)]


@dataclass
class B1Run:
    returncode: int
    log: str
    telemetry: Path

    @property
    def mission(self) -> dict:
        return json.loads((self.telemetry / "mission.json").read_text())

    @property
    def truth(self) -> dict:
        return json.loads((self.telemetry / "truth.json").read_text())


def run_b1(endpoint: str, telemetry: Path, *extra: str, timeout_s: float = 300.0) -> B1Run:
    """Fly one mission with a real auh-b1 (sim backend) to the end; its log is ``b1.log`` in
    the telemetry directory."""
    telemetry.mkdir(parents=True, exist_ok=True)
    b1 = LoggedProcess(b1_argv(endpoint, telemetry, *extra), telemetry / "b1.log")
    try:
        returncode = b1.proc.wait(timeout_s)
    except subprocess.TimeoutExpired:
        raise AssertionError(f"auh-b1 did not finish in {timeout_s} s: {b1.log()!r}") from None
    finally:
        b1.stop()
    return B1Run(returncode, b1.log(), telemetry)
