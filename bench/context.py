"""What a figure was measured on: CPU, cores, pinning, Python and library versions.

Benchmarks mean nothing without the machine, so every JSON carries this block. Versions come from
the installed distributions' metadata, so capturing them imports nothing heavy.
"""

from __future__ import annotations

import os
import platform
from importlib import metadata
from pathlib import Path

_LIBRARIES = ("numpy", "numba", "pyzmq", "msgpack", "psutil")


def cpu_model(cpuinfo_text: str) -> str:
    """The CPU model from the text of ``/proc/cpuinfo`` ("model name", or on ARM "Hardware" /
    "Model"); ``platform.processor()`` when neither is there."""
    for key in ("model name", "Hardware", "Model"):
        for line in cpuinfo_text.splitlines():
            name, sep, value = line.partition(":")
            if sep and name.strip() == key and value.strip():
                return value.strip()
    return platform.processor() or platform.machine()


def virtualized(cpuinfo_text: str) -> bool:
    """True when the CPU flags carry ``hypervisor`` (the kernel runs under a virtual machine)."""
    for line in cpuinfo_text.splitlines():
        name, sep, value = line.partition(":")
        if sep and name.strip() == "flags":
            return "hypervisor" in value.split()
    return False


def _read(path: str) -> str:
    try:
        return Path(path).read_text(encoding="utf-8", errors="replace")
    except OSError:
        return ""


def _version(distribution: str) -> str | None:
    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return None


def _libzmq_version() -> str | None:
    try:
        import zmq
    except ImportError:
        return None
    return str(zmq.zmq_version())


def capture(pinning: dict[str, object] | None = None) -> dict[str, object]:
    """The context block of a benchmark JSON; ``pinning`` says which CPUs each process had."""
    cpuinfo = _read("/proc/cpuinfo")
    versions: dict[str, str | None] = {name: _version(name) for name in _LIBRARIES}
    versions["libzmq"] = _libzmq_version()
    return {
        "cpu_model": cpu_model(cpuinfo),
        "cpu_count": os.cpu_count(),
        "cpus_allowed": sorted(os.sched_getaffinity(0)),
        "virtualized": virtualized(cpuinfo),
        "machine": platform.machine(),
        "kernel": platform.release(),
        "python": platform.python_version(),
        "python_implementation": platform.python_implementation(),
        "versions": versions,
        "pinning": pinning if pinning is not None else {"mode": "none"},
    }
