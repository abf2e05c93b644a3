"""Hardware in the loop: ``auh-sil run paper-p2p --hil --speedup 16``, three processes (the plant,
B2, and B1 with its hardware backend over MAVLink and ping-protocol), as a user runs it. The
plant runs sixteen times faster than real time and B1 keeps its clock, so the mission (606 s in
one run) takes about 40 s; it must fly as SIL's paper-p2p does: to the target, no collision,
left of the rock and then back right."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from controller_b1.mission import MissionConfig
from sim import load_scenario, report

pytestmark = [pytest.mark.slow, pytest.mark.wallclock]

SPEEDUP = "16"
LEFT_DEG = -5.0
ABOUT_NORTH_DEG = 15.0


@pytest.fixture(scope="module")
def hil(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out_dir = tmp_path_factory.mktemp("hil-paper-p2p")
    argv = [sys.executable, "-m", "sim.sil", "run", "paper-p2p", "--hil", "--speedup", SPEEDUP]
    argv += ["--out", str(out_dir), "--timeout", "400", "--no-plots"]
    done = subprocess.run(argv, capture_output=True, text=True, timeout=520, check=False)
    if done.returncode != 0:
        pytest.fail(f"auh-sil run --hil exited {done.returncode}:\n{done.stderr[-4000:]}")
    return out_dir


def test_paper_p2p_in_hil_reaches_its_target_with_no_collision(hil: Path) -> None:
    """GIVEN paper-p2p flown through the simulated ArduSub and Ping1D THEN the mission completes
    with 0 collisions on the plant's truth, and B1's track comes within the capture radius of
    the target."""
    built = report.read_json(hil / "report.json")
    assert built["hil"] == {"speedup": float(SPEEDUP)}
    assert built["completed"] is True
    assert built["collisions"] == 0
    assert [p["side"] for p in built["obstacle_passes"]] == ["left"]
    target = load_scenario("paper-p2p").target
    assert target is not None
    track = report.read_trajectory(hil / "trajectory.csv")
    closest_m = float(np.hypot(track.x_m - target[0], track.y_m - target[1]).min())
    assert closest_m <= MissionConfig().capture_radius_m


def test_paper_p2p_in_hil_turns_left_then_comes_back_right(hil: Path) -> None:
    """GIVEN the desired heading from the first avoiding decision on (in (-180, 180]) THEN it is
    first left of north, later about north again, then right, with the target to the right."""
    decisions = report.read_decisions(hil / "decisions.csv")
    steering = [i for i, mode in enumerate(decisions.mode) if mode == "avoiding"]
    assert steering, f"no avoiding decision among {sorted(set(decisions.mode))}"
    assert 180.0 < float(decisions.answer_heading_deg[steering[0]]) < 360.0
    track = report.read_trajectory(hil / "trajectory.csv")
    desired = report.heading_for_plot(track.desired_heading_deg)
    t0 = float(decisions.t_s[steering[0]])
    steps = np.flatnonzero((track.t_s >= t0) & np.isfinite(desired))
    left = [i for i in steps if desired[i] < LEFT_DEG]
    assert left, "never turned left"
    north = [i for i in steps if i > left[0] and abs(desired[i]) <= ABOUT_NORTH_DEG]
    assert north, "never came back to north"
    right = [i for i in steps if i > north[0] and desired[i] > -LEFT_DEG]
    assert right, "never turned right after north"
    target = load_scenario("paper-p2p").target
    assert target is not None
    i = right[0]
    bearing = math.degrees(math.atan2(target[0] - track.x_m[i], target[1] - track.y_m[i]))
    assert 0.0 < bearing < 180.0


def test_the_hil_run_leaves_the_plants_truth_and_the_sonar_record(hil: Path) -> None:
    """THEN the plant wrote its truth records, and B1 its sonar.csv with a confidence per
    reading (echoes at confidence 100, the noise floor at 10)."""
    assert (hil / "truth.json").is_file() and (hil / "truth_track.csv").is_file()
    rows = (hil / "sonar.csv").read_text().splitlines()
    assert rows[0] == "t_s,bearing_deg,distance_mm,confidence_pct,range_m"
    confidences = {row.split(",")[3] for row in rows[1:]}
    assert confidences == {"100", "10"}
    echoes = [row for row in rows[1:] if row.split(",")[3] == "100"]
    assert echoes and all(row.split(",")[4] for row in echoes)
