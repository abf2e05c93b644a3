"""Hardware in the loop: B1's hardware backend, B2 and the plant as three processes, a short
point-to-point leg past paper-p2p's rock (real time, about two minutes)."""

from __future__ import annotations

from pathlib import Path

import pytest

from sim.sil import RunOptions, run_mission

pytestmark = pytest.mark.slow

SHORT = Path(__file__).with_name("hil-short.toml")


def test_a_hil_leg_passes_the_rock_on_the_left_with_no_collision(tmp_path: Path) -> None:
    """GIVEN the rock centred right of the line WHEN flown through the plant THEN the mission
    completes with 0 collisions, scored on the plant's truth, passing the rock on the left."""
    built = run_mission(
        RunOptions(scenario=str(SHORT), out_dir=tmp_path, hil=True, plots=False, timeout_s=400)
    )
    assert built["hil"] == {"speedup": 1.0}
    assert built["completed"] is True
    assert built["collisions"] == 0
    assert [p["side"] for p in built["obstacle_passes"]] == ["left"]
    assert (tmp_path / "truth.json").exists() and (tmp_path / "sonar.csv").exists()
