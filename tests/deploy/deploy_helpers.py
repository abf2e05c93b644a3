"""Helpers of the deploy checks: staging, the recipe run into a scratch root, unit-file parsing,
and services started from staged ExecStart lines. The notify socket that listens like systemd's
is :class:`sim.processes.NotifyListener`, re-exported here.
"""

from __future__ import annotations

import os
import re
import shlex
import signal
import subprocess
import sys
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from deploy.stage import stage
from sim.processes import LoggedProcess, NotifyListener

__all__ = [
    "HOST_UNIT_DIRS",
    "SOURCE",
    "UNIT_PREFIX",
    "NotifyListener",
    "Service",
    "UnitFile",
    "exec_start",
    "install_into",
    "local_config",
    "replace_value",
    "run_recipe",
    "service_env",
    "session_members",
    "stage_board",
    "staged_wheel",
    "wait_for_message",
]

SOURCE = Path(__file__).resolve().parents[2]
UNIT_PREFIX = "/opt/auh/current/venv"
"""The venv prefix the units' ExecStart= lines name (what the recipe installs)."""
HOST_UNIT_DIRS = (Path("/usr/lib/systemd/system"), Path("/lib/systemd/system"))


def stage_board(
    board: str, root: Path, config: Path | None = None, wheel: Path | None = None
) -> str:
    """Stage ``board`` under ``root`` from this source tree; returns the release id."""
    return stage(board, root, SOURCE, config, wheel)


def staged_wheel(root: Path) -> Path:
    """The wheel in a staged tree."""
    (wheel,) = root.glob("opt/auh/releases/*/*.whl")
    return wheel


def run_recipe(
    stage_root: Path, install_root: Path, *args: str
) -> subprocess.CompletedProcess[str]:
    """Run the staged recipe (``auh-install ARGS``) against ``install_root`` instead of /, without
    apt, with this interpreter creating the venvs."""
    env = dict(os.environ, AUH_ROOT=str(install_root), AUH_NO_APT="1", AUH_PYTHON=sys.executable)
    return subprocess.run(
        ["sh", str(stage_root / "opt/auh/bin/auh-install"), *args],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )


def install_into(stage_root: Path, install_root: Path) -> None:
    result = run_recipe(stage_root, install_root, "install", str(stage_root))
    assert result.returncode == 0, f"auh-install failed:\n{result.stdout}\n{result.stderr}"


def replace_value(text: str, key: str, value: str | bool) -> str:
    """``text`` (TOML) with the top-level ``key = ...`` line set to ``value``; exactly one such
    line must exist, so a renamed key in the example fails loudly here."""
    literal = ("true" if value else "false") if isinstance(value, bool) else f'"{value}"'
    pattern = re.compile(rf"^{re.escape(key)} = .*$", re.M)
    new, count = pattern.subn(f"{key} = {literal}", text)
    assert count == 1, f"expected one '{key} = ...' line in the example config, found {count}"
    return new


def local_config(board: str, path: Path, **values: str | bool) -> Path:
    """The shipped example config of ``board`` with ``values`` replaced, written to ``path``."""
    text = (SOURCE / "deploy/config" / f"{board}.toml").read_text()
    for key, value in values.items():
        text = replace_value(text, key, value)
    path.write_text(text)
    return path


@dataclass
class UnitFile:
    """The keys of one unit file, in order; a repeated key keeps every value."""

    values: dict[str, list[str]] = field(default_factory=dict)

    @classmethod
    def parse(cls, text: str) -> UnitFile:
        unit = cls()
        section = ""
        for raw in text.splitlines():
            line = raw.strip()
            if not line or line.startswith(("#", ";")):
                continue
            if line.startswith("["):
                section = line.strip("[]")
                continue
            key, _, value = line.partition("=")
            unit.values.setdefault(f"{section}.{key.strip()}", []).append(value.strip())
        return unit

    def get(self, key: str) -> list[str]:
        return self.values.get(key, [])

    def one(self, key: str) -> str:
        values = self.get(key)
        assert len(values) == 1, f"{key}: expected one value, got {values}"
        return values[0]

    def environment(self) -> dict[str, str]:
        env = {}
        for line in self.get("Service.Environment"):
            for item in shlex.split(line):
                name, _, value = item.partition("=")
                env[name] = value
        return env


def exec_start(unit: UnitFile, rewrites: Mapping[str, str]) -> list[str]:
    """The unit's ExecStart= command line, split as systemd splits it, with each ``rewrites`` key
    (a path prefix) replaced by its value."""
    argv = shlex.split(unit.one("Service.ExecStart"))
    for old, new in rewrites.items():
        argv = [new + arg[len(old) :] if arg.startswith(old) else arg for arg in argv]
    return argv


def service_env(extra: Mapping[str, str]) -> dict[str, str]:
    """A service's environment as systemd gives it: PATH and a locale, nothing of the caller's
    (no PYTHONPATH, no VIRTUAL_ENV), plus ``extra``."""
    env = {"PATH": os.environ.get("PATH", "/usr/bin:/bin"), "LANG": "C.UTF-8"}
    env.update(extra)
    return env


class Service(LoggedProcess):
    """A process started from an ExecStart line in its own session, stdout and stderr in
    ``log_path``; stop() leaves nothing of its session."""

    def __init__(self, argv: list[str], env: dict[str, str], log_path: Path) -> None:
        super().__init__(argv, log_path, env=env)

    def alive(self) -> bool:
        return self.running()

    def state(self) -> str:
        """The kernel's scheduler state letter for the process ("T" = stopped)."""
        stat = Path(f"/proc/{self.proc.pid}/stat").read_text()
        return stat.rsplit(")", 1)[1].split()[0]

    def wait_stopped(self, timeout_s: float = 10.0) -> None:
        deadline = time.monotonic() + timeout_s
        while self.state() not in ("T", "t"):
            assert time.monotonic() < deadline, "the process did not stop on SIGSTOP"
            time.sleep(0.01)

    def terminate(self, timeout_s: float = 30.0) -> int:
        """SIGTERM to the main process (as systemctl stop sends) and wait; returns the exit
        status."""
        os.kill(self.proc.pid, signal.SIGCONT)
        self.proc.send_signal(signal.SIGTERM)
        return self.proc.wait(timeout=timeout_s)


def wait_for_message(
    listener: NotifyListener, wanted: str, service: Service, timeout_s: float
) -> list[str]:
    """Messages up to and including the first one holding the line ``wanted``; fails with the
    service's log when it exits or ``timeout_s`` passes first."""
    deadline = time.monotonic() + timeout_s
    seen: list[str] = []
    while time.monotonic() < deadline:
        message = listener.recv(min(0.5, max(deadline - time.monotonic(), 0.001)))
        if message is not None:
            seen.append(message)
            if wanted in message.splitlines():
                return seen
        elif not service.alive():
            pytest.fail(f"{service.argv[0]} exited ({service.proc.returncode}):\n{service.log()}")
    pytest.fail(f"no {wanted} within {timeout_s} s (got {seen}):\n{service.log()}")


def session_members(sid: int) -> list[int]:
    """Pids of the live processes in session ``sid`` (a Service's process and its children)."""
    members = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        # After the command: state, ppid, pgrp, session; zombies are already gone for good.
        if int(fields[3]) == sid and fields[0] != "Z":
            members.append(int(stat.parent.name))
    return members
