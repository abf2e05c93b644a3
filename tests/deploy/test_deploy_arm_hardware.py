"""B1's hardware backend on ARMv7, emulated: Debian bookworm's armhf python3.11 with Debian's
msgpack, zmq and pyserial, and pymavlink and brping as the pure-Python wheels a hardware release
ships (``deploy.stage.DRIVER_WHEELS``), run with ``qemu-arm-static`` against a host plant
(``python -m sim.plant``) and a host ``auh-b2``: B1 flies paper-p2p through the simulated ArduSub
and Ping1D. The plant runs at 4x (B1 keeps the autopilot's clock): emulated B1 keeps up with it,
using under half a core, and flies the same mission as at 2x (635 against 640 s, no collision) in
half the time.
"""

from __future__ import annotations

import json
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from deploy_helpers import service_env
from test_deploy_arm import arm_python, armhf_root, b1_site  # noqa: F401 (fixtures)

from deploy import rootfs
from deploy.stage import DRIVER_WHEELS, DeployError, fetch_driver_wheels
from sim.hil import PLANT_READY, b1_hil_toml, mission_toml
from sim.processes import LoggedProcess, python_module
from sim.scenario import load_scenario
from sim.supervisor import ANY_LOOPBACK_PORT

# Its own group in the wall-clock pass (tests/conftest.py): the emulated B1 takes one core whole,
# the other wall-clock tests run one after another on the other.
pytestmark = [
    pytest.mark.arm,
    pytest.mark.slow,
    pytest.mark.wallclock,
    pytest.mark.xdist_group("armv7-hardware-flight"),
]

SPEEDUP = 4.0
FLIGHT_TIMEOUT_S = 480.0
"""paper-p2p through the simulated ArduSub is about 640 s of mission, 160 s at 4x, plus B1's start
under emulation."""


@pytest.fixture(scope="module")
def driver_site(b1_site: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:  # noqa: F811
    """The B1 wheel with the driver wheels unpacked beside it, as the board's venv holds them."""
    wheels = tmp_path_factory.mktemp("driver-wheels")
    try:
        found = fetch_driver_wheels(wheels, DRIVER_WHEELS)
    except DeployError as exc:
        if not rootfs.pypi_reachable():
            pytest.skip(f"PyPI cannot be reached for the driver wheels: {exc}")
        raise
    for wheel in found:
        with zipfile.ZipFile(wheel) as archive:
            archive.extractall(b1_site)
    return b1_site


def test_b1_with_the_hardware_backend_flies_paper_p2p_on_armv7(
    armhf_root: Path,  # noqa: F811
    driver_site: Path,
    tmp_path: Path,
) -> None:
    """GIVEN B1 from the staged wheel and the driver wheels under qemu-arm, backend "hardware"
    pointed at a host plant flying paper-p2p at 2x, and a host auh-b2
    WHEN B1 flies the mission
    THEN it exits 0 having completed it, and the plant's truth records 0 collisions."""
    scenario = load_scenario("paper-p2p")
    mission = tmp_path / "mission.toml"
    mission.write_text(mission_toml(scenario.mission_spec()))
    plant_argv = python_module(
        "sim.plant", "paper-p2p", "--mavlink", "tcp:127.0.0.1:0", "--ping", "udp:127.0.0.1:0",
        "--out", str(tmp_path / "truth"), "--speedup", repr(SPEEDUP),
    )  # fmt: skip
    b2_argv = [sys.executable, "-m", "avoider_b2", "--bind", ANY_LOOPBACK_PORT, "--plaintext"]
    b2 = LoggedProcess(b2_argv, tmp_path / "b2.log")
    plant = LoggedProcess(plant_argv, tmp_path / "plant.log")
    try:
        endpoint = b2.wait_for(r"READY bind=(\S+)", 180.0).group(1)
        ready = plant.wait_for(PLANT_READY, 30.0)
        config = tmp_path / "b1.toml"
        config.write_text(
            f'connect = "{endpoint}"\n'
            + b1_hil_toml(mission, ready.group(1), ready.group(2), 30.0, SPEEDUP)
            + '\n[security]\nmode = "plaintext"\n'
        )
        telemetry = tmp_path / "telemetry"
        argv = arm_python(armhf_root, "-m", "controller_b1", "--config", str(config))
        argv += ["--telemetry", str(telemetry)]
        try:
            flight = subprocess.run(
                argv,
                env=service_env({"PYTHONPATH": str(driver_site)}),
                cwd=tmp_path,
                capture_output=True,
                text=True,
                timeout=FLIGHT_TIMEOUT_S,
                check=False,
            )
        except subprocess.TimeoutExpired as exc:
            pytest.fail(f"B1 did not finish paper-p2p in {FLIGHT_TIMEOUT_S} s:\n{exc.stderr!r}")
    finally:
        plant.stop()
        b2.stop()
    log = flight.stderr[-3000:]
    assert flight.returncode == 0, log
    assert "firmware 3.29.0" in flight.stderr and "switched to GUIDED" in flight.stderr, log
    summary = json.loads((telemetry / "mission.json").read_text())
    truth = json.loads((tmp_path / "truth/truth.json").read_text())
    print(f"paper-p2p, hardware backend on armv7l: {truth}\n{log}")
    assert summary["completed"] is True, log
    assert truth["collisions"] == 0, log
