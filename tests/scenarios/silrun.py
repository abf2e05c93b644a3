"""Tools for the full SIL runs: ``auh-sil run`` as a user runs it, its results, and a search
for any process a run left behind (:func:`leftovers`)."""

from __future__ import annotations

import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import psutil
import pytest

from sim import report

RUN_TIMEOUT_S = 600.0
"""The orchestrator's own ``--timeout`` for one run (wall seconds)."""


def sil_command(args: list[str], out_dir: Path, timeout_s: float = RUN_TIMEOUT_S) -> list[str]:
    """``auh-sil run ARGS --out DIR --timeout S`` as this interpreter runs it."""
    return [
        sys.executable,
        "-m",
        "sim.sil",
        "run",
        *args,
        "--out",
        str(out_dir),
        "--timeout",
        f"{timeout_s:g}",
    ]


@dataclass
class SilRun:
    """One finished ``auh-sil run``: its exit code, its output and its telemetry directory."""

    args: list[str]
    out_dir: Path
    returncode: int
    stdout: str
    stderr: str

    def require_ok(self) -> None:
        if self.returncode != 0:
            tail = "\n".join(self.stderr.splitlines()[-40:])
            pytest.fail(f"auh-sil run {' '.join(self.args)} exited {self.returncode}:\n{tail}")

    @property
    def report(self) -> dict[str, Any]:
        self.require_ok()
        return report.read_json(self.out_dir / "report.json")

    def trajectory(self) -> report.Trajectory:
        self.require_ok()
        return report.read_trajectory(self.out_dir / "trajectory.csv")

    def decisions(self) -> report.Decisions:
        self.require_ok()
        return report.read_decisions(self.out_dir / "decisions.csv")

    def pids(self, child: str) -> list[int]:
        """The pids the orchestrator said it started for ``child`` ("b1" or "b2")."""
        return [int(p) for p in re.findall(rf"^auh-sil {child} pid=(\d+)$", self.stderr, re.M)]

    @property
    def endpoint(self) -> str:
        found = re.search(r"b2 on (tcp://[\d.]+:\d+),", self.stderr)
        assert found is not None, f"no endpoint line in:\n{self.stderr}"
        return found.group(1)


def fly(args: list[str], out_dir: Path, timeout_s: float = RUN_TIMEOUT_S) -> SilRun:
    """Run ``auh-sil run`` to its end (the orchestrator's own timeout stops it first)."""
    done = subprocess.run(
        sil_command(args, out_dir, timeout_s),
        capture_output=True,
        text=True,
        timeout=timeout_s + 120.0,
        check=False,
    )
    return SilRun(args, out_dir, done.returncode, done.stdout, done.stderr)


def leftovers(out_dir: Path, endpoint: str | None, pids: list[int]) -> list[str]:
    """Processes a run left behind: any B1 or B2 of ours (by pid, by its telemetry directory on
    the command line, or by the endpoint it binds or connects to)."""
    marks = [str(out_dir)] + ([endpoint] if endpoint else [])
    found = []
    for process in psutil.process_iter(["pid", "cmdline", "status"]):
        cmdline = process.info["cmdline"] or []
        if process.info["status"] == psutil.STATUS_ZOMBIE:
            continue
        ours = any(mark in part for mark in marks for part in cmdline)
        is_child = any(m in part for m in ("controller_b1", "avoider_b2") for part in cmdline)
        if is_child and (ours or process.info["pid"] in pids):
            found.append(f"{process.info['pid']}: {' '.join(cmdline)}")
    return found
