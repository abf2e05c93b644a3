"""A plant (the simulator behind the simulated ArduSub and Ping1D) served from a thread, and B1's
hardware backend on it."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import replace
from pathlib import Path

import pytest

from controller_b1.config import HardwareConfig
from controller_b1.hardware.backend import HardwareBackend, make_backend
from sim.backend import SimBackend
from sim.plant.plant import Plant
from sim.scenario import loads_scenario

SCENARIO = """
name = "wall-ahead"
seed = 1
[area]
width_m = 40.0
height_m = 40.0
[start]
x_m = 20.0
y_m = 4.0
heading_deg = 0.0
[coverage]
swath_m = 5.0
overlap = 0.2
[[obstacles]]
type = "polygon"
points = [[10.0, 12.0], [30.0, 12.0], [30.0, 14.0], [10.0, 14.0]]
"""
"""The vehicle starts 8 m south of a wall, looking at it."""

MISSION = """
name = "leg"
swath_m = 5.0
area = [[0.0, 0.0], [40.0, 0.0], [40.0, 40.0], [0.0, 40.0]]
start = [20.0, 4.0]
target = [20.0, 30.0]
"""


class Served:
    def __init__(self, plant: Plant) -> None:
        self.plant = plant
        self.thread = threading.Thread(target=plant.run, daemon=True)
        self.thread.start()

    def stop(self) -> None:
        self.plant.stop()
        self.thread.join(timeout=5)
        self.plant.close()


@pytest.fixture
def plant(tmp_path: Path) -> Iterator[Plant]:
    scenario = loads_scenario(SCENARIO, "wall-ahead")
    served = Served(Plant(SimBackend(scenario), "tcp:127.0.0.1:0", "udp:127.0.0.1:0"))
    yield served.plant
    served.stop()


@pytest.fixture
def hardware(plant: Plant) -> HardwareConfig:
    return HardwareConfig(
        autopilot=f"tcp:127.0.0.1:{plant.mavlink_port}",
        sonar=f"udp:127.0.0.1:{plant.ping_port}",
        arm=True,
        connect_timeout_s=10.0,
    )


@pytest.fixture
def start_backend(tmp_path: Path) -> Iterator[Callable[..., HardwareBackend]]:
    started: list[HardwareBackend] = []
    mission = tmp_path / "mission.toml"
    mission.write_text(MISSION)

    def start(config: HardwareConfig, **changes: object) -> HardwareBackend:
        backend = make_backend(replace(config, **changes), str(mission))  # type: ignore[arg-type]
        started.append(backend)
        return backend

    yield start
    for backend in started:
        backend.close()


def fly(backend: HardwareBackend, seconds: float, speed_mps: float = 0.5) -> None:
    """What B1's loop does each 0.1 s step: ping, command north, let the step pass."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        backend.sonar.ping()
        backend.vehicle.command(speed_mps, 0.0)
        backend.advance(0.1)


def wait_until(done: Callable[[], bool], timeout_s: float) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if done():
            return True
        time.sleep(0.01)
    return done()
