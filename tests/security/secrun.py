"""Real auh-b2 and auh-b1 processes over CURVE for the security tests, with their logs in files
(read while they run) and always cleaned up."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

READY_TIMEOUT_S = 180.0
"""A cold numba cache on a busy 2-core machine."""


class LoggedProcess:
    """A child in its own session whose stderr goes to ``log_path``."""

    def __init__(self, argv: list[str], log_path: Path) -> None:
        self.log_path = log_path
        self._log = open(log_path, "w", encoding="utf-8")  # noqa: SIM115 - closed in stop()
        self.proc = subprocess.Popen(
            argv,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=self._log,
            start_new_session=True,
        )

    def log(self) -> str:
        return self.log_path.read_text(errors="replace")

    def wait_for(self, pattern: str, timeout_s: float) -> re.Match[str]:
        """The first log match of ``pattern``, waiting up to ``timeout_s`` while it runs."""
        deadline = time.monotonic() + timeout_s
        while True:
            match = re.search(pattern, self.log())
            if match:
                return match
            if self.proc.poll() is not None or time.monotonic() > deadline:
                raise AssertionError(f"never logged {pattern!r}:\n{self.log()[-3000:]}")
            time.sleep(0.05)

    def stop(self, timeout_s: float = 10.0) -> int:
        """SIGTERM, then SIGKILL; returns the exit status."""
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGTERM)
            try:
                self.proc.wait(timeout_s)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()
        self._log.close()
        return self.proc.returncode


def b2_config(path: Path, keys: Path, bind: str = "tcp://127.0.0.1:0") -> Path:
    """A CURVE B2 config using the ``auh-deploy keys`` layout under ``keys``."""
    path.write_text(
        f'bind = "{bind}"\n\n[security]\nmode = "curve"\n'
        f'secret_key = "{keys / "b2/b2.key_secret"}"\n'
        f'authorized_dir = "{keys / "b2/authorized"}"\n'
    )
    return path


def b1_config(
    path: Path, connect: str, secret_key: Path, server_key: Path, extra: str = ""
) -> Path:
    """A CURVE B1 config (sim backend) with the given key files."""
    path.write_text(
        f'connect = "{connect}"\nbackend = "sim"\nscenario = "paper-p2p"\n{extra}\n'
        f'[security]\nmode = "curve"\nsecret_key = "{secret_key}"\nserver_key = "{server_key}"\n'
    )
    return path


def start_b2(config: Path, log_path: Path) -> tuple[LoggedProcess, str]:
    """A ready ``auh-b2`` with ``config``: the process and its bound endpoint."""
    b2 = LoggedProcess([sys.executable, "-m", "avoider_b2", "--config", str(config)], log_path)
    try:
        endpoint = b2.wait_for(r"READY bind=(\S+)", READY_TIMEOUT_S).group(1)
    except BaseException:
        b2.stop()
        raise
    return b2, endpoint


def b1_argv(config: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "controller_b1", "--config", str(config), *extra]
