"""A fresh plaintext ``auh-b2`` on a free loopback port, for the benchmarks that attack or load it.

B2 binds port 0 and names the port it got on its READY line (``READY bind=tcp://...``), so
nothing can take the port between choosing it and binding it.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

from bench import procs

READY_BIND = "READY bind="


def endpoint_of(ready_line: str) -> str:
    """The endpoint B2 bound, from its READY line."""
    return ready_line.split(READY_BIND, 1)[1].split()[0]


def start_loopback_b2(log_path: Path, timeout_s: float) -> tuple[subprocess.Popen[bytes], str]:
    """Start ``auh-b2 --bind tcp://127.0.0.1:0 --plaintext`` with its log in ``log_path`` and
    wait for READY: (the process, its endpoint). A B2 that never gets ready is stopped."""
    b2 = procs.spawn(
        procs.python_module("avoider_b2", "--bind", "tcp://127.0.0.1:0", "--plaintext"),
        log_path=log_path,
    )
    try:
        _, line = procs.wait_ready(b2, log_path, timeout_s=timeout_s)
    except BaseException:
        procs.stop(b2)
        raise
    return b2, endpoint_of(line)
