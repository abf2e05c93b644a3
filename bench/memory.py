"""A process's resident memory from ``/proc/PID/status``: the one reader every benchmark shares.

Figures are the kernel's own, in KiB: ``VmRSS`` (resident now) and ``VmHWM`` (its high-water mark).
"""

from __future__ import annotations

from collections.abc import Iterable

MEMORY_KEYS = ("VmRSS", "VmHWM")


def status_kib(status_text: str, keys: Iterable[str] = MEMORY_KEYS) -> dict[str, int]:
    """The ``keys`` (KiB) found in the text of a ``/proc/PID/status``; a missing key is left out
    (a kernel thread, or a process that exited while being read, has no ``VmRSS``)."""
    wanted = set(keys)
    out: dict[str, int] = {}
    for line in status_text.splitlines():
        key, _, value = line.partition(":")
        if key in wanted:
            out[key] = int(value.split()[0])
    return out


def memory_kib(pid: int) -> dict[str, int]:
    """VmRSS and VmHWM (KiB) of process ``pid`` from ``/proc/PID/status``."""
    with open(f"/proc/{pid}/status", encoding="ascii") as status:
        return status_kib(status.read())
