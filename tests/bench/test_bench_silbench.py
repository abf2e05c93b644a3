"""bench.silbench: telling the mission's processes apart, their peaks, B1's log marks;
and one smoke run of ``auh-bench sil`` on the smallest scenario."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from bench import cli as bench
from bench import silbench

STATUS = """Name:\tpython
VmPeak:\t  612340 kB
VmSize:\t  598000 kB
VmHWM:\t   52224 kB
VmRSS:\t   48000 kB
"""


def test_roles_come_from_the_module_or_the_console_script() -> None:
    """GIVEN the command lines auh-sil starts and some that are neither board
    WHEN classified
    THEN -m controller_b1 / auh-b1 are b1, -m avoider_b2 / auh-b2 are b2, the rest None."""
    assert silbench.role_of(["/v/bin/python", "-m", "controller_b1", "--backend", "sim"]) == "b1"
    assert silbench.role_of(["/usr/bin/auh-b1", "--config", "b1.toml"]) == "b1"
    assert silbench.role_of(["python3", "-m", "avoider_b2", "--bind", "tcp://h:1"]) == "b2"
    assert silbench.role_of(["/opt/venv/bin/auh-b2"]) == "b2"
    assert silbench.role_of(["python", "-m", "sim.sil", "run", "paper-p2p"]) is None
    assert silbench.role_of(["python", "controller_b1"]) is None
    assert silbench.role_of([]) is None


def test_peak_rss_is_the_high_water_mark_in_mib() -> None:
    """GIVEN /proc/PID/status text with VmHWM 52224 kB (and a larger VmPeak, which is virtual)
    WHEN read THEN the peak RSS is 51.0 MiB; a text without VmHWM gives None."""
    assert silbench.vm_hwm_mb(STATUS) == 51.0
    assert silbench.vm_hwm_mb("Name:\tpython\n") is None


def test_role_usage_keeps_the_peak_and_sums_the_last_cpu_of_each_process() -> None:
    """GIVEN a B2 sampled twice, then restarted as a new process sampled twice
    WHEN the samples are kept
    THEN the peak is the largest RSS seen and the CPU is the sum of each pid's latest."""
    usage = silbench.RoleUsage()
    usage.sample(100, 40.0, 1.0)
    usage.sample(100, 55.0, 2.5)
    usage.sample(200, 45.0, 0.5)
    usage.sample(200, None, 0.75)
    assert usage.peak_rss_mb == 55.0
    assert usage.cpu_s == 3.25


def test_log_marks_stamp_ready_and_done_once_and_wait_for_whole_lines(tmp_path: Path) -> None:
    """GIVEN a B1 log that grows between scans, with a half-written line at one point
    WHEN scanned at t = 1, 2, 3 s
    THEN READY is stamped at 1 s, and done only at 3 s when its line is complete."""
    log = tmp_path / "b1.log"
    log.write_text("auh-b1 INFO READY mission=paper-p2p waypoints=2\nauh-b1 INFO prog")
    marks = silbench.LogMarks()
    marks.scan(log, 1.0)
    with open(log, "a") as handle:
        handle.write("ress waypoint=1/2\nauh-b1 INFO done completed=tr")
    marks.scan(log, 2.0)
    with open(log, "a") as handle:
        handle.write("ue waypoints=2\nauh-b1 INFO READY again\n")
    marks.scan(log, 3.0)
    assert (marks.ready_s, marks.done_s) == (1.0, 3.0)


def test_goals_compare_against_the_stated_limits() -> None:
    """GIVEN a result at 350x real time, a 1.6 s warm start and 24 MB for B1 alone
    WHEN the goals are checked THEN the first and last are met and the warm start is not."""
    result = {
        "scenario": "paper-case2",
        "realtime_factor": 350.0,
        "startup_warm_s": 1.6,
        "b1_alone_peak_rss_mb": 24.0,
    }
    assert [met for *_, met in silbench.goals(result)] == [True, False, True]


@pytest.mark.slow
def test_sil_command_reports_every_key_for_the_smallest_scenario(tmp_path: Path) -> None:
    """GIVEN auh-bench sil on paper-p2p with B1 alone looping for 1 s
    WHEN run with --json
    THEN every promised key is there with a positive figure, the mission completed, B1 alone
    loaded neither numpy nor the sim and had its DECIDEs answered, and the sim backend's extra
    memory is the difference of the two B1 peaks."""
    out = tmp_path / "sil.json"
    argv = ["sil", "--scenario", "paper-p2p", "--alone-seconds", "1", "--json", str(out)]
    assert bench.main(argv) == 0
    result = json.loads(out.read_text())
    assert tuple(result)[: len(silbench.SIL_KEYS)] == silbench.SIL_KEYS
    assert result["scenario"] == "paper-p2p"
    for key in silbench.SIL_KEYS[1:]:
        assert isinstance(result[key], float) and result[key] > 0.0, key
    assert result["mission"]["completed"] is True
    assert result["b1_alone"]["heavy_modules_loaded"] == []
    assert result["b1_alone"]["answered"] >= 1
    assert result["b1_alone"]["cpu_per_cycle_us"] > 0.0
    assert math.isclose(
        result["sim_backend_extra_rss_mb"],
        result["b1_peak_rss_mb"] - result["b1_alone_peak_rss_mb"],
    )
    assert len(result["startup_warm_runs_s"]) == 3
    mission = result["mission"]
    assert 0.0 < mission["loop_wall_s"] < mission["sil_wall_s"]
    assert math.isclose(mission["b1_startup_s"], mission["sil_wall_s"] - mission["loop_wall_s"])
