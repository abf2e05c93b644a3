"""Start real auh-b2, auh-b1 and proxy processes for the fault tests, and always clean up."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

READY_TIMEOUT_S = 180.0  # a cold numba cache on a busy 2-core machine


def start_and_wait(
    command: list[str], pattern: str, timeout_s: float = READY_TIMEOUT_S
) -> tuple[subprocess.Popen[str], re.Match[str]]:
    """Start ``command`` and wait for a stderr line matching ``pattern``."""
    child = subprocess.Popen(
        command,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    deadline = time.monotonic() + timeout_s
    assert child.stderr is not None
    seen: list[str] = []
    while time.monotonic() < deadline:
        line = child.stderr.readline()
        if not line:
            break
        seen.append(line)
        match = re.search(pattern, line)
        if match:
            return child, match
    stop(child)
    raise AssertionError(f"{command[:3]} never printed {pattern!r}: {''.join(seen[-10:])}")


def stop(child: subprocess.Popen[str], timeout_s: float = 5.0) -> int:
    """SIGTERM, then SIGKILL; close pipes. Returns the exit status."""
    if child.poll() is None:
        os.killpg(child.pid, signal.SIGTERM)
        try:
            child.wait(timeout_s)
        except subprocess.TimeoutExpired:
            os.killpg(child.pid, signal.SIGKILL)
            child.wait()
    for pipe in (child.stdout, child.stderr):
        if pipe is not None:
            pipe.close()
    return child.returncode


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
    """Fly one mission with a real auh-b1 (sim backend) to the end."""
    command = [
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
    try:
        done = subprocess.run(
            command, capture_output=True, text=True, timeout=timeout_s, start_new_session=True
        )
    except subprocess.TimeoutExpired as exc:
        raise AssertionError(f"auh-b1 did not finish in {timeout_s} s: {exc.stderr!r}") from None
    return B1Run(done.returncode, done.stderr, telemetry)
