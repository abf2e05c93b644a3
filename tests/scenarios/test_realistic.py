"""paper-case1 flown on the realistic profile: the mission completes and is scored on the truth.

Navigation is not tuned for the realistic instrument yet, so neither collisions nor a coverage
threshold is asserted: only that the run is whole and that its score is the truth's.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from silrun import fly

from sim import load_scenario, metrics, report
from sim.backend import read_track

pytestmark = pytest.mark.slow


def test_paper_case1_on_the_realistic_profile_is_scored_on_the_truth(tmp_path: Path) -> None:
    """GIVEN paper-case1 with seed 1 on the realistic profile, nav drift raised to 1 %
    WHEN auh-sil runs it
    THEN the mission completes; sim.json names the profile and the override; B1's logged path
    is not the true one; report.json's coverage is the coverage of truth_track.csv's path, and
    coverage_fraction_nav that of B1's log."""
    run = fly(
        [
            "paper-case1",
            "--seed",
            "1",
            "--profile",
            "realistic",
            "--sim-set",
            "nav.drift_fraction=0.01",
            "--no-plots",
        ],
        tmp_path,
    )
    built = run.report
    assert built["completed"] is True and built["profile"] == "realistic"
    settings = report.read_json(tmp_path / "sim.json")
    assert settings["profile"] == "realistic" and settings["nav"]["drift_fraction"] == 0.01
    assert settings["sonar"]["beam_model"] == "cone"
    scenario = load_scenario("paper-case1")
    track = read_track(tmp_path)
    truth = np.column_stack([track["x_m"], track["y_m"]])
    believed = report.travelled_path(report.load_run(tmp_path))
    # B1's pose at its last step against the truth there: the estimate has drifted.
    last_t = float(run.trajectory().t_s[-1])
    k = int(np.argmin(np.abs(np.asarray(track["t_s"]) - last_t)))
    assert float(np.hypot(*(believed[-1] - truth[k]))) > 0.05
    start = (scenario.start_x_m, scenario.start_y_m)

    def cover(path: np.ndarray) -> float:
        return metrics.coverage(
            scenario.world, path, start, scenario.coverage.swath_m, scenario.vehicle.radius_m
        ).fraction

    assert built["coverage_fraction"] == cover(truth)
    assert built["coverage_fraction_nav"] == cover(believed)
    assert built["path_length_m"] == pytest.approx(metrics.path_length_m(truth))
