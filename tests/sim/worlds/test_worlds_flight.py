"""Generated worlds flown end to end: both real processes through ``sim.sil.run_mission``.

Navigation is not judged here (collisions may happen); the run must complete its report on the
generated world.
"""

from __future__ import annotations

import io
import json
from pathlib import Path

import pytest

from sim import sil
from sim.scenario import dumps_scenario
from sim.worlds import generate


@pytest.mark.slow
@pytest.mark.parametrize("family", ["clutter", "gaps"])
def test_a_small_generated_world_flies_to_a_report(tmp_path: Path, family: str) -> None:
    """GIVEN a 60 x 40 m world of a family written as a scenario file WHEN flown in SIL THEN
    report.json holds the run's numbers for that world: completed a bool, coverage in [0, 1],
    a path, and B1's mission over the generated area from the generated start."""
    scenario = generate(family, 1, width_m=60.0, height_m=40.0)
    path = tmp_path / f"{family}.toml"
    path.write_text(dumps_scenario(scenario, defaults=False))
    out = tmp_path / "run"
    options = sil.RunOptions(scenario=str(path), out_dir=out, plots=False, timeout_s=300.0)
    built = sil.run_mission(options, sil.Display(io.StringIO(), tty=False))
    saved = json.loads((out / "report.json").read_text())
    assert saved == built
    assert built["scenario"] == scenario.name
    assert isinstance(built["completed"], bool)
    assert 0.0 <= built["coverage_fraction"] <= 1.0
    assert built["collisions"] >= 0
    assert built["path_length_m"] > 0.0
    assert built["free_m2"] <= 60.0 * 40.0
    mission = json.loads((out / "mission.json").read_text())
    assert mission["start"] == [scenario.start_x_m, scenario.start_y_m]
    xs = [w[0] for w in mission["waypoints"]]
    ys = [w[1] for w in mission["waypoints"]]
    assert min(xs) >= 0.0 and max(xs) <= 60.0
    assert min(ys) >= 0.0 and max(ys) <= 40.0
