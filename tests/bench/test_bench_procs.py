"""bench.procs: pinning plans, readiness and footprint of child processes."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

from bench import procs


def test_same_puts_both_on_the_highest_cpu_and_split_on_two() -> None:
    """GIVEN CPUs 0 and 1 allowed
    WHEN planned
    THEN same pins server and client to CPU 1, split server to 1 and client to 0, none to
    nothing."""
    same = procs.pin_plan("same", {0, 1})
    split = procs.pin_plan("split", {1, 0})
    none = procs.pin_plan("none", {0, 1})
    assert (same.server, same.client) == ({1}, {1})
    assert (split.server, split.client) == ({1}, {0})
    assert (none.server, none.client) == (None, None)
    assert split.describe() == {"mode": "split", "server_cpus": [1], "client_cpus": [0]}


def test_split_on_one_cpu_and_an_unknown_mode_are_refused() -> None:
    """GIVEN one allowed CPU or a misspelt mode WHEN planned THEN the error says why."""
    with pytest.raises(
        ValueError, match=r"--pin split needs 2 CPUs, this process may use only \[3\]"
    ):
        procs.pin_plan("split", {3})
    with pytest.raises(ValueError, match="--pin must be one of same, split, none, got 'both'"):
        procs.pin_plan("both", {0, 1})


def test_a_pinned_child_is_ready_on_its_cpu_and_reports_its_footprint(tmp_path: Path) -> None:
    """GIVEN a child pinned to one allowed CPU that logs READY with its affinity, then holds
    32 MiB and exits
    WHEN waited for and reaped
    THEN the READY line names exactly that CPU, and its peak RSS is at least the 32 MiB."""
    cpu = max(os.sched_getaffinity(0))
    code = (
        "import os, sys, time\n"
        "print('READY', sorted(os.sched_getaffinity(0)), file=sys.stderr, flush=True)\n"
        "block = bytearray(32 * 1024 * 1024)\n"
        "time.sleep(0.05)\n"
    )
    log = tmp_path / "child.log"
    child = procs.spawn([sys.executable, "-c", code], log_path=log, cpus=frozenset({cpu}))
    try:
        _, line = procs.wait_ready(child, log, timeout_s=30.0)
    finally:
        usage = procs.reap(child)
    assert line == f"READY [{cpu}]"
    assert usage.returncode == 0
    assert usage.peak_rss_mb >= 32.0
    assert usage.cpu_s >= 0.0


def test_a_child_that_dies_before_ready_is_reported_with_its_log(tmp_path: Path) -> None:
    """GIVEN a child that prints an error and exits 3 without READY
    WHEN waited for
    THEN ChildError carries its last log line, and reaping gives exit code 3."""
    log = tmp_path / "child.log"
    code = "import sys; print('config: bad key', file=sys.stderr); sys.exit(3)"
    child = procs.spawn([sys.executable, "-c", code], log_path=log)
    try:
        with pytest.raises(procs.ChildError, match="exited before READY:\nconfig: bad key"):
            procs.wait_ready(child, log, timeout_s=30.0)
    finally:
        usage = procs.reap(child)
    assert usage.returncode == 3


def test_stop_terminates_a_child_that_would_run_forever(tmp_path: Path) -> None:
    """GIVEN a ready child sleeping for an hour WHEN stopped THEN it exits by SIGTERM (-15)."""
    log = tmp_path / "child.log"
    code = "import sys, time; print('READY', file=sys.stderr, flush=True); time.sleep(3600)"
    child = procs.spawn([sys.executable, "-c", code], log_path=log)
    try:
        procs.wait_ready(child, log, timeout_s=30.0)
    finally:
        usage = procs.stop(child)
    assert usage.returncode == -15
