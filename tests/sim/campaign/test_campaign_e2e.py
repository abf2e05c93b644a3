"""auh-sil campaign end to end: the real processes, on the local pool and on a real Dask cluster
(a scheduler and two workers on loopback, started here), resumed after SIGKILL, and with missions
that crash. Short missions only: paper-p2p and two small scenario files."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

from sim.campaign import results
from sim.campaign.mission import WALL_CLOCK_COLUMNS
from sim.processes import LoggedProcess

pytestmark = pytest.mark.slow

SMALL_A = """name = "small-a"
seed = 1

[area]
width_m = 24.0
height_m = 16.0

[start]
x_m = 4.0
y_m = 2.0
heading_deg = 0.0

[[obstacles]]
type = "circle"
center = [12.0, 9.0]
radius_m = 1.5
"""

SMALL_B = """name = "small-b"

[area]
width_m = 20.0
height_m = 20.0

[start]
x_m = 3.0
y_m = 3.0
heading_deg = 90.0

[[obstacles]]
type = "polygon"
points = [[8.0, 8.0], [13.0, 9.0], [10.0, 13.0]]
"""


def _worlds(tmp_path: Path) -> str:
    (tmp_path / "small-a.toml").write_text(SMALL_A)
    (tmp_path / "small-b.toml").write_text(SMALL_B)
    return f"paper-p2p,{tmp_path / 'small-a.toml'},{tmp_path / 'small-b.toml'}"


def _campaign(*args: str, timeout_s: float = 120.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "sim.campaign", *args],
        capture_output=True,
        text=True,
        timeout=timeout_s,
        check=False,
    )


def _rows(out: Path) -> list[dict[str, str]]:
    return [
        {k: v for k, v in row.items() if k not in WALL_CLOCK_COLUMNS}
        for row in results.read_csv(out / results.CSV_FILE)
    ]


def _b2_starts(out: Path) -> int:
    """READY lines over the missions' b2.log: how many times a B2 was started for them."""
    return sum(log.read_text().count("READY bind=") for log in (out / "missions").glob("*/b2.log"))


def _dask(*args: str) -> list[str]:
    return [str(Path(sys.executable).with_name("dask")), *args]


def test_local_pool_and_dask_cluster_give_the_same_rows(tmp_path: Path) -> None:
    """GIVEN 6 short missions (3 worlds x seeds 1-2) WHEN flown on the local pool and on a Dask
    cluster of two single-thread workers THEN both campaign.csv hold the same 6 rows, wall time
    aside, every one flown, although the pool's B2s each served several missions and the
    cluster started one per mission; the cluster's missions came back with their small files
    only.
    Identical rows need lockstep B1 to wait for its session before its first step and to time
    DECIDE on the simulated clock (issue 12, "Determinism under load"): without that, a mission
    starts a step late now and then, and its time and path differ in the last digits."""
    worlds = _worlds(tmp_path)
    local, remote = tmp_path / "local", tmp_path / "dask"
    common = ["--scenarios", worlds, "--seeds", "1-2", "--no-plots"]
    done = _campaign(*common, "--out", str(local), "--jobs", "2")
    assert done.returncode == 0, done.stderr
    env = dict(os.environ, TMPDIR=str(tmp_path))
    # Port 0: the scheduler names the port it was given, one no other process can take first.
    scheduler = LoggedProcess(
        _dask("scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard"),
        tmp_path / "scheduler.log",
        env=env,
    )
    workers: list[LoggedProcess] = []
    try:
        address = scheduler.wait_for(r"Scheduler at:\s+(tcp://127\.0\.0\.1:\d+)", 60.0).group(1)
        for n in range(2):
            worker = LoggedProcess(
                _dask(
                    "worker",
                    address,
                    "--nthreads",
                    "1",
                    "--no-nanny",
                    "--no-dashboard",
                    "--host",
                    "127.0.0.1",
                    "--local-directory",
                    str(tmp_path / f"w{n}"),
                ),
                tmp_path / f"worker{n}.log",
                env=env,
            )
            workers.append(worker)
            worker.wait_for("Registered to", 60.0)
        done = _campaign(*common, "--out", str(remote), "--scheduler", address)
        assert done.returncode == 0, done.stderr
    finally:
        for worker in workers:
            worker.stop()
        scheduler.stop()
    local_rows, remote_rows = _rows(local), _rows(remote)
    assert len(local_rows) == 6
    assert {r["exit_status"] for r in local_rows} == {"ok"}
    assert remote_rows == local_rows
    # The pool's two workers each keep one B2 serving their missions (at most 2 B2 starts for
    # the 6); every mission on the cluster starts its own.
    assert _b2_starts(local) in (1, 2) and _b2_starts(remote) == 6
    kept = sorted(p.name for p in (remote / "missions" / "small-a-s2").iterdir())
    assert "trajectory.csv" not in kept and "truth_track.csv" not in kept
    assert {"report.json", "result.json", "b1.log", "world.toml"} <= set(kept)


def _descendants(pid: int) -> list[psutil.Process]:
    return psutil.Process(pid).children(recursive=True)


def test_resume_after_sigkill_does_not_fly_completed_missions_again(tmp_path: Path) -> None:
    """GIVEN a 6-mission campaign on one worker WHEN its process is SIGKILLed after 2 missions
    THEN its workers and their B1/B2 go too; WHEN the same command runs again THEN the 2
    complete missions are not flown again (their result files untouched) and all 6 are rows."""
    world = tmp_path / "small-a.toml"
    world.write_text(SMALL_A)
    out = tmp_path / "c"
    argv = [
        sys.executable,
        "-m",
        "sim.campaign",
        "--scenarios",
        str(world),
        "--seeds",
        "1-6",
        "--out",
        str(out),
        "--jobs",
        "1",
        "--no-plots",
    ]
    with open(tmp_path / "first.log", "wb") as log:
        first = subprocess.Popen(argv, stdout=log, stderr=log)
    try:
        deadline = time.monotonic() + 90.0
        while len(list(out.glob("missions/*/result.json"))) < 2:
            assert first.poll() is None, (tmp_path / "first.log").read_text()
            assert time.monotonic() < deadline
            time.sleep(0.02)
        children = _descendants(first.pid)
        first.send_signal(signal.SIGKILL)
        first.wait()
    finally:
        if first.poll() is None:
            first.kill()
    _gone, alive = psutil.wait_procs(children, timeout=20.0)
    assert alive == []
    complete = {p.parent.name: p.stat().st_mtime_ns for p in out.glob("missions/*/result.json")}
    assert 2 <= len(complete) < 6
    again = _campaign(*argv[3:])
    assert again.returncode == 0, again.stderr
    assert f"{len(complete)} done before, {6 - len(complete)} to fly" in again.stderr
    for name, mtime_ns in complete.items():
        assert (out / "missions" / name / "result.json").stat().st_mtime_ns == mtime_ns
    rows = results.read_csv(out / results.CSV_FILE)
    assert [r["mission"] for r in rows] == [f"small-a-s{s}" for s in range(1, 7)]
    assert {r["exit_status"] for r in rows} == {"ok"}
    assert json.loads((out / results.SUMMARY_FILE).read_text())["flown"] == 6


def test_crashing_missions_are_recorded_and_the_campaign_completes(tmp_path: Path) -> None:
    """GIVEN a B1 config B1 refuses (an unknown key), so every B1 exits non-zero WHEN a
    2-mission campaign runs THEN it completes with exit status 1, both rows say failed with
    B1's exit, each mission keeps its b1.log naming the bad key, and summary.json counts them."""
    world = tmp_path / "small-a.toml"
    world.write_text(SMALL_A)
    bad = tmp_path / "bad.toml"
    bad.write_text("[nonsense]\nwobble_m = 1.0\n")
    out = tmp_path / "c"
    done = _campaign(
        "--scenarios",
        str(world),
        "--seeds",
        "1-2",
        "--out",
        str(out),
        "--b1-config",
        str(bad),
        "--jobs",
        "2",
    )
    assert done.returncode == 1, done.stderr
    rows = results.read_csv(out / results.CSV_FILE)
    assert [r["exit_status"] for r in rows] == ["failed", "failed"]
    assert all(r["failure"].startswith("b1: exited with") for r in rows)
    assert all(r["coverage"] == "" for r in rows)
    for row in rows:
        assert "nonsense" in (out / "missions" / row["mission"] / "b1.log").read_text()
    summary = json.loads((out / results.SUMMARY_FILE).read_text())
    assert summary["failed"] == 2 and summary["failed_by_status"] == {"failed": 2}
    assert not (out / "worst").exists() or not list((out / "worst").glob("*.png"))
