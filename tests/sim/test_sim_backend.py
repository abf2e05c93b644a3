"""The simulator as B1's backend: clock, collisions and clearance, truth records, overrides."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from controller_b1.drivers import Backend, VehicleState, load_backend
from protocol.tomlconf import ConfigError
from sim.backend import SimBackend, make_backend, read_track
from sim.scenario import loads_scenario

WALL = """
name = "wall"
[area]
width_m = 100.0
height_m = 20.0
[start]
x_m = 10.0
y_m = 10.0
heading_deg = 90.0
[[obstacles]]
type = "polygon"
points = [[20.0, -5.0], [22.0, -5.0], [22.0, 25.0], [20.0, 25.0]]
"""

TRUTH_KEYS = {"collisions", "min_clearance_m", "sim_time_s", "pings", "dropouts"}


def test_is_a_backend_loadable_by_name(tmp_path: Path) -> None:
    """GIVEN B1's backend loader
    WHEN it loads "sim" with a built-in scenario
    THEN it gets a Backend whose mission is the scenario's, at t = 0, hovering at the start."""
    backend = load_backend("sim", scenario="paper-p2p", seed=2, out_dir=str(tmp_path))
    try:
        assert isinstance(backend, Backend)
        assert backend.mission.name == "paper-p2p"
        assert backend.mission.target == (20.0, 74.0)
        assert backend.mission.swath_m == 5.0 and backend.mission.overlap == 0.2
        assert backend.now_s() == 0.0
        assert backend.vehicle.state() == VehicleState(0.0, 20.0, 4.0, 0.0, 0.0, 0.0)
    finally:
        backend.close()


def test_advance_runs_whole_fixed_steps() -> None:
    """GIVEN the default 0.02 s physics step
    WHEN the clock is advanced by 0.05 s twice, then 1000 times 0.1 s
    THEN it stands at 0.04 s, then 0.1 s (the remainder carried), then 100.1 s; bad steps raise."""
    backend = make_backend("open")
    backend.advance(0.05)
    assert backend.now_s() == pytest.approx(0.04)
    backend.advance(0.05)
    assert backend.now_s() == pytest.approx(0.1)
    for _ in range(1000):
        backend.advance(0.1)
    assert backend.now_s() == pytest.approx(100.1, abs=1e-9)
    assert backend.vehicle.state().t_s == backend.now_s()
    with pytest.raises(ValueError, match="dt_s must be >= 0"):
        backend.advance(-0.1)
    backend.close()
    with pytest.raises(RuntimeError, match="closed"):
        backend.advance(0.1)


def test_collision_detected_exactly_at_contact_and_not_before() -> None:
    """GIVEN the vehicle 9 m (clearance) west of a wall, driving east at full speed
    WHEN the clock runs one physics step at a time
    THEN the collision count stays 0 while the true clearance of the reported pose is >= 0 and
    becomes 1 at the first step where it is below 0; min_clearance_m is the smallest one."""
    backend = SimBackend(loads_scenario(WALL, "wall.toml"))
    backend.vehicle.command(0.8, 90.0)
    seen = []
    for _ in range(1000):
        backend.advance(backend.step_s)
        clearance = 20.0 - backend.vehicle.state().x_m - 1.0
        seen.append(clearance)
        assert backend.collisions == (1 if min(seen) < 0.0 else 0)
        if clearance < -0.05:
            break
    first = next(i for i, c in enumerate(seen) if c < 0.0)
    assert seen[first - 1] >= 0.0 and backend.collisions == 1
    assert seen[first - 1] - seen[first] <= 0.8 * backend.step_s + 1e-12
    assert backend.min_clearance_m == pytest.approx(min(seen), abs=1e-12)


def test_separate_contacts_are_counted_once_each() -> None:
    """GIVEN the vehicle driving into the wall, turning away, leaving, and coming back
    WHEN it has touched the wall twice, staying in contact for many steps each time
    THEN collisions counts 2 episodes."""
    backend = SimBackend(loads_scenario(WALL, "wall.toml"))
    for _ in range(2):
        backend.vehicle.command(0.8, 90.0)
        while backend.world.clearance_m(*_xy(backend), 1.0) > -0.05:
            backend.advance(0.1)
        backend.vehicle.command(0.8, 270.0)
        backend.advance(15.0)
        assert backend.world.clearance_m(*_xy(backend), 1.0) > 1.0
    assert backend.collisions == 2
    assert backend.min_clearance_m < -0.05


def _xy(backend: SimBackend) -> tuple[float, float]:
    state = backend.vehicle.state()
    return state.x_m, state.y_m


def test_clearance_of_a_pass_by() -> None:
    """GIVEN a round rock of radius 1 m whose centre is 4 m north of the vehicle's straight line
    WHEN the vehicle drives past it
    THEN the minimum clearance is 4 - 1 - 1 = 2 m and there is no collision."""
    text = WALL.replace("height_m = 20.0", "height_m = 40.0").split("[[obstacles]]")[0]
    text += '[[obstacles]]\ntype = "circle"\ncenter = [50.0, 14.0]\nradius_m = 1.0\n'
    backend = SimBackend(loads_scenario(text, "rock.toml"))
    backend.vehicle.command(0.8, 90.0)
    backend.advance(100.0)
    assert backend.vehicle.state().x_m > 70.0
    assert backend.min_clearance_m == pytest.approx(2.0, abs=1e-4)
    assert backend.collisions == 0


def test_close_writes_truth_once(tmp_path: Path) -> None:
    """GIVEN a run with pings (some dropped) and a collision
    WHEN the backend is closed twice
    THEN truth.json holds exactly the documented keys with the run's values, and the second
    close writes nothing."""
    text = WALL + "[sonar]\ndropout_prob = 0.5\n"
    backend = SimBackend(loads_scenario(text, "wall.toml"), seed=9, out_dir=tmp_path / "run")
    backend.vehicle.command(0.8, 90.0)
    for _ in range(200):
        backend.sonar.ping()
        backend.advance(0.1)
    backend.close()
    truth = json.loads((tmp_path / "run" / "truth.json").read_text())
    assert set(truth) == TRUTH_KEYS
    assert truth["collisions"] == 1
    assert truth["pings"] == 200 and 60 < truth["dropouts"] < 140
    assert truth["dropouts"] == backend.sonar.dropouts
    assert truth["sim_time_s"] == pytest.approx(20.0)
    assert truth["min_clearance_m"] == backend.min_clearance_m < 0.0
    (tmp_path / "run" / "truth.json").unlink()
    backend.close()
    assert not (tmp_path / "run" / "truth.json").exists()


def test_truth_in_a_world_without_obstacles(tmp_path: Path) -> None:
    """GIVEN the open scenario
    WHEN a run is closed
    THEN min_clearance_m is infinite (written as Python's json writes it) and reads back so."""
    backend = make_backend("open", out_dir=str(tmp_path))
    backend.advance(1.0)
    backend.close()
    truth = json.loads((tmp_path / "truth.json").read_text())
    assert truth["min_clearance_m"] == math.inf and truth["collisions"] == 0


def test_track_records_the_true_path(tmp_path: Path) -> None:
    """GIVEN a 30 s run turning from east to north
    WHEN the backend is closed
    THEN truth_track.csv holds the pose every 0.1 s from t = 0, and its clearance column is the
    world's clearance at each recorded point."""
    backend = SimBackend(loads_scenario(WALL, "wall.toml"), out_dir=tmp_path)
    backend.vehicle.command(0.3, 0.0)
    backend.advance(30.0)
    final = backend.vehicle.state()
    backend.close()
    track = read_track(tmp_path)
    assert len(track["t_s"]) == 301
    assert track["t_s"][0] == 0.0 and track["t_s"][-1] == pytest.approx(30.0)
    assert all(
        b - a == pytest.approx(0.1) for a, b in zip(track["t_s"], track["t_s"][1:], strict=False)
    )
    assert (track["x_m"][0], track["y_m"][0], track["heading_deg"][0]) == (10.0, 10.0, 90.0)
    assert (track["x_m"][-1], track["y_m"][-1]) == (final.x_m, final.y_m)
    for x, y, c in zip(track["x_m"], track["y_m"], track["clearance_m"], strict=True):
        assert c == backend.world.clearance_m(x, y, 1.0)


def test_same_seed_same_run() -> None:
    """GIVEN a noisy, dropping sonar and a scripted mission of turns and runs
    WHEN it is played twice with the same seed, and once with another
    THEN states and pings match to the bit for the same seed and differ for the other."""
    settings = {"sonar.range_noise_sd_m": 0.05, "sonar.dropout_prob": 0.1}

    def play(seed: int) -> list[object]:
        backend = make_backend("paper-case2", seed=seed, **settings)
        out: list[object] = []
        for i in range(600):
            if i % 50 == 0:
                backend.vehicle.command(0.8, (i * 3.7) % 360.0)
            out.append(backend.sonar.ping())
            backend.advance(0.1)
            out.append(backend.vehicle.state())
        backend.close()
        return out

    assert play(5) == play(5)
    assert play(5) != play(6)


def test_seed_comes_from_the_argument_else_the_scenario() -> None:
    """GIVEN the open scenario (seed 1 in its file)
    WHEN built without and with a seed
    THEN the scenario's seed is used unless one is given."""
    assert make_backend("open").seed == 1
    assert make_backend("open", seed=8).seed == 8


def test_overrides() -> None:
    """GIVEN make_backend's overrides as tables, dotted keys and command-line strings
    WHEN applied
    THEN the settings change and are checked like a scenario file; unknown keys are refused."""
    backend = make_backend(
        "open",
        vehicle={"max_speed_mps": 0.5},
        **{"sonar.dropout_prob": "0.25", "sonar.boundary_echo": "true", "step_s": "0.01"},
    )
    assert backend.vehicle.max_speed_mps == 0.5
    assert backend.sonar.config.dropout_prob == 0.25 and backend.sonar.config.boundary_echo
    assert backend.step_s == 0.01
    with pytest.raises(ConfigError) as info:
        make_backend("open", speed=1.0)
    assert str(info.value) == "overrides: speed: unknown key"
    with pytest.raises(ConfigError) as info:
        make_backend("open", **{"sonar.dropout_prob": 2.0})
    assert str(info.value) == "overrides: sonar.dropout_prob: must be <= 1.0, got 2.0"
    with pytest.raises(ConfigError) as info:
        make_backend("open", **{"sonar.range": 2.0})
    assert str(info.value) == "overrides: sonar.range: unknown key"
    with pytest.raises(ConfigError) as info:
        make_backend("paper-case1", **{"vehicle.radius_m": 30.0})
    assert str(info.value).startswith("overrides: start: the vehicle (radius 30.0 m)")
