"""Real auh-b2 and auh-b1 processes over CURVE for the security tests, with their logs in files
(read while they run) and always cleaned up (:class:`sim.processes.LoggedProcess`)."""

from __future__ import annotations

import sys
from pathlib import Path

from sim.processes import LoggedProcess

__all__ = ["READY_TIMEOUT_S", "LoggedProcess", "b1_argv", "b1_config", "b2_config", "start_b2"]

READY_TIMEOUT_S = 180.0
"""A cold numba cache on a busy 2-core machine."""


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
