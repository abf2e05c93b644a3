"""``auh-b1 --check``: the pre-dive checklist's device lines, and nothing moves."""

from __future__ import annotations

import logging
from collections.abc import Iterator
from pathlib import Path

import pytest

from controller_b1.main import main
from sim.plant.plant import Plant


@pytest.fixture
def b1_logger() -> Iterator[None]:
    """main() installs its own handler on the auh-b1 logger: put the logger back afterwards."""
    logger = logging.getLogger("auh-b1")
    saved = (logger.handlers[:], logger.propagate, logger.level)
    yield
    logger.handlers[:], logger.propagate, logger.level = saved[0], saved[1], saved[2]


def test_check_prints_firmware_distance_and_mode_without_taking_control(
    plant: Plant, tmp_path: Path, capsys: pytest.CaptureFixture[str], b1_logger: None
) -> None:
    """GIVEN the vehicle in MANUAL, disarmed, 8 m from a wall WHEN auh-b1 --check runs THEN it
    prints the sounder's firmware and the measured distance and the autopilot's mode, exits 0,
    and the autopilot is still in MANUAL, disarmed, with no setpoint sent."""
    sonar = f"udp:127.0.0.1:{plant.ping_port}"
    autopilot = f"tcp:127.0.0.1:{plant.mavlink_port}"
    config = tmp_path / "b1.toml"
    config.write_text(
        'backend = "hardware"\nconnect = "tcp://127.0.0.1:5555"\n'
        f'[hardware]\nautopilot = "{autopilot}"\nsonar = "{sonar}"\nconnect_timeout_s = 10.0\n'
        '[security]\nmode = "plaintext"\n'
    )
    assert main(["--config", str(config), "--check"]) == 0
    out = [line for line in capsys.readouterr().out.splitlines() if not line.startswith("Open")]
    assert out[0].endswith("b1.toml: OK")  # the config's own checks pass first
    lines = [line for line in out if line.startswith(("sonar ", "autopilot "))]
    assert lines == [
        f"sonar {sonar}: firmware 3.29.0 protocol 1.0.0, distance 8000 mm at confidence 100 %",
        f"autopilot {autopilot}: mode MANUAL, disarmed, at x=20.00 y=4.00 m heading 0.0 deg",
    ]
    assert (plant.autopilot.mode_name, plant.autopilot.armed) == ("MANUAL", False)
    assert plant.autopilot.setpoint_walls == []


def test_check_says_what_is_missing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], b1_logger: None
) -> None:
    """GIVEN nothing listening for the sounder WHEN --check runs THEN exit 2 and the error names
    the sounder's endpoint."""
    config = tmp_path / "b1.toml"
    config.write_text(
        'backend = "hardware"\n[hardware]\nsonar = "udp:127.0.0.1:9"\nsonar_timeout_s = 0.05\n'
        '[security]\nmode = "plaintext"\n'
    )
    assert main(["--config", str(config), "--check"]) == 2
    err = capsys.readouterr().err
    assert (
        "check: hardware: sonar udp:127.0.0.1:9: I/O error while setting up "
        "([Errno 111] Connection refused)"
    ) in err, err
