"""bench.memory: VmRSS and VmHWM from /proc/PID/status."""

from __future__ import annotations

import os
from pathlib import Path

from bench.memory import memory_kib, status_kib

STATUS = "Name:\tpython\nVmPeak:\t  300000 kB\nVmHWM:\t   52224 kB\nVmRSS:\t   40960 kB\n"


def test_status_kib_reads_the_asked_keys_and_leaves_out_missing_ones() -> None:
    """GIVEN a status text with VmHWM and VmRSS, and one of a kernel thread without them
    WHEN read
    THEN the first gives both in KiB (and no other key), the second gives nothing."""
    assert status_kib(STATUS) == {"VmRSS": 40960, "VmHWM": 52224}
    assert status_kib(STATUS, ("VmPeak",)) == {"VmPeak": 300000}
    assert status_kib("Name:\tkthreadd\nState:\tS (sleeping)\n") == {}


def test_memory_kib_reads_this_process_from_proc_self_status() -> None:
    """GIVEN this test process
    WHEN its memory is read by pid
    THEN it is what /proc/self/status says: both figures positive, the high-water mark at least
    the resident size it had then."""
    out = memory_kib(os.getpid())
    assert set(out) == {"VmRSS", "VmHWM"}
    assert out["VmRSS"] > 0
    assert out["VmHWM"] >= out["VmRSS"]
    after = status_kib(Path("/proc/self/status").read_text(encoding="ascii"))
    assert after["VmHWM"] >= out["VmHWM"]
