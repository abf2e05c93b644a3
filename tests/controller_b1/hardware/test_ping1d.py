"""The Ping1D driver against the simulated device, over UDP: readings, the confidence threshold,
and each fault (silence, checksum errors, a confidence collapse), with a clear log line, the
fault within 500 ms and the mission's resumption."""

from __future__ import annotations

import logging
import re
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from conftest import SCENARIO, Served, wait_until

from controller_b1.hardware.ping1d import Ping1DSounder, SonarError, SonarSettings
from sim.backend import SimBackend
from sim.plant.plant import Plant
from sim.scenario import loads_scenario

OPENED: list[Ping1DSounder] = []


@pytest.fixture(autouse=True)
def _close_drivers() -> Iterator[None]:
    yield
    while OPENED:
        OPENED.pop().close()


def sounder(plant: Plant, **settings: object) -> Ping1DSounder:
    s = SonarSettings(**settings)  # type: ignore[arg-type]
    driver = Ping1DSounder(f"udp:127.0.0.1:{plant.ping_port}", s, time.monotonic, lambda: 30.0)
    OPENED.append(driver)
    driver.open()
    driver.watch(time.monotonic())
    return driver


def test_open_configures_the_device(plant: Plant) -> None:
    """GIVEN the driver opening the device THEN the device holds our speed of sound, a manual
    0-15 m range and the ping interval."""
    driver = sounder(plant, speed_of_sound_mps=1480.0)
    device = plant.ping
    assert device.speed_of_sound_mms == 1_480_000
    assert (device.mode_auto, device.scan_start_mm, device.scan_length_mm) == (0, 0, 15_000)
    assert device.ping_interval_ms == 100
    driver.close()


def test_a_confident_echo_is_its_distance_stamped_with_time_and_heading(plant: Plant) -> None:
    """GIVEN the vehicle 8 m south of a wall, looking at it, with the device set for 1500 m/s
    (the water's) WHEN pinged THEN an echo at 8.0 m (the transducer at the centre), bearing
    heading + mount, stamped within the call."""
    driver = sounder(plant, mount_bearing_deg=10.0)
    before = time.monotonic()
    ping = driver.ping()
    assert ping is not None and ping.range_m == pytest.approx(8.0, abs=0.01)
    assert ping.bearing_deg == 40.0
    assert before <= ping.t_s <= time.monotonic()
    driver.close()


def test_a_wrong_speed_of_sound_scales_the_range(plant: Plant) -> None:
    driver = sounder(plant, speed_of_sound_mps=1435.0)
    ping = driver.ping()
    assert ping is not None and ping.range_m == pytest.approx(8.0 * 1435 / 1500, abs=0.01)
    driver.close()


def test_a_reading_under_the_confidence_threshold_is_no_echo(plant: Plant) -> None:
    """GIVEN the device reporting confidence 100 and a threshold of 100 THEN an echo; at a
    threshold of 101 (above anything): no echo, the reading still counted as an answer."""
    driver = sounder(plant, confidence_threshold_pct=100)
    first = driver.ping()
    assert first is not None and first.range_m is not None
    driver.close()
    driver = sounder(plant, confidence_threshold_pct=101)
    ping = driver.ping()
    assert ping is not None and ping.range_m is None
    assert driver.health.fault(time.monotonic()) is None
    driver.close()


def test_silence_is_a_fault_within_500_ms_with_a_log_line_and_recovers(
    plant: Plant, caplog: pytest.LogCaptureFixture
) -> None:
    """GIVEN readings flowing WHEN the device goes silent THEN within 500 ms the driver reports
    a fault and logs it once; WHEN the device answers again THEN the fault clears, said so."""
    driver = sounder(plant)
    caplog.set_level(logging.INFO, logger="auh-b1")
    assert driver.ping() is not None
    plant.ping.silent = True
    silenced = time.monotonic()
    faulted = None
    while time.monotonic() - silenced < 1.0:
        assert driver.ping() is None
        if driver.fault(time.monotonic()) is not None:
            faulted = time.monotonic() - silenced
            break
    assert faulted is not None and faulted < 0.5
    errors = [r.getMessage() for r in caplog.records if r.levelno == logging.ERROR]
    assert len(errors) == 1
    assert re.fullmatch(
        rf"sonar: no answer for 0\.[34] s: holding the vehicle \(endpoint "
        rf"udp:127\.0\.0\.1:{plant.ping_port}\)",
        errors[0],
    ), errors[0]
    plant.ping.silent = False
    assert wait_until(lambda: driver.ping() is not None, 5.0)
    assert driver.fault(time.monotonic()) is None
    assert any("readings back: the mission goes on" in r.getMessage() for r in caplog.records)
    driver.close()


def test_checksum_errors_are_counted_and_the_readings_dropped(plant: Plant) -> None:
    driver = sounder(plant)
    plant.ping.corrupt = True
    assert driver.ping() is None
    assert driver.checksum_errors >= 1
    plant.ping.corrupt = False
    assert wait_until(lambda: driver.ping() is not None, 5.0)
    driver.close()


def test_a_confidence_collapse_is_a_fault(plant: Plant) -> None:
    driver = sounder(plant, collapse_s=0.3)
    plant.ping.collapse = True
    start = time.monotonic()
    while time.monotonic() - start < 0.5:
        ping = driver.ping()
        assert ping is not None and ping.range_m is None
        time.sleep(0.05)
    fault = driver.fault(time.monotonic())
    assert fault is not None and fault.startswith("sonar: confidence collapsed (0 % for")
    plant.ping.collapse = False
    driver.ping()
    assert driver.fault(time.monotonic()) is None
    driver.close()


def test_a_device_that_never_answers_is_a_clear_error() -> None:
    """GIVEN nothing on the port WHEN opened THEN SonarError names the endpoint and the request."""
    import socket

    quiet = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    quiet.bind(("127.0.0.1", 0))
    port = quiet.getsockname()[1]
    driver = Ping1DSounder(f"udp:127.0.0.1:{port}", SonarSettings(), time.monotonic, lambda: 0.0)
    with pytest.raises(SonarError, match=rf"sonar udp:127.0.0.1:{port}: no answer to device_"):
        driver.open()
    quiet.close()


def test_a_bad_endpoint_names_the_forms() -> None:
    with pytest.raises(ValueError, match="expected serial:/dev/ttyUSB0:115200 or udp:HOST:PORT"):
        Ping1DSounder("tcp:1.2.3.4:9090", SonarSettings(), time.monotonic, lambda: 0.0)


@pytest.fixture
def serial_plant(tmp_path: Path) -> Iterator[Plant]:
    """The plant with its Ping1D also on a pty, symlinked at tmp_path/ttyPING."""
    served = Served(
        Plant(
            SimBackend(loads_scenario(SCENARIO, "wall-ahead")),
            "tcp:127.0.0.1:0",
            "udp:127.0.0.1:0",
            pty_link=str(tmp_path / "ttyPING"),
        )
    )
    yield served.plant
    served.stop()


def test_a_serial_cable_pulled_mid_mission_is_a_fault_then_a_reconnect(
    serial_plant: Plant, tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    """GIVEN the driver on the serial path (pyserial on the plant's pty) WHEN the cable is
    pulled THEN an I/O error is logged, the driver reports a fault within 500 ms and logs it
    once; WHEN the cable is back THEN it reconnects by itself (backoff) and readings resume."""
    caplog.set_level(logging.INFO, logger="auh-b1")
    endpoint = f"serial:{tmp_path / 'ttyPING'}:115200"
    driver = Ping1DSounder(endpoint, SonarSettings(), time.monotonic, lambda: 0.0)
    OPENED.append(driver)
    driver.open()
    driver.watch(time.monotonic())
    first = driver.ping()
    assert first is not None and first.range_m == pytest.approx(8.0, abs=0.01)
    serial_plant.request_pty(False)
    pulled = time.monotonic()
    assert wait_until(lambda: driver.ping() is None and driver.fault(time.monotonic()), 1.0)
    assert time.monotonic() - pulled < 0.5
    said = [r.getMessage() for r in caplog.records]
    assert any(m.startswith(f"sonar {endpoint}: I/O error") for m in said), said
    assert sum("holding the vehicle" in m for m in said) == 1
    serial_plant.request_pty(True)
    assert wait_until(lambda: driver.ping() is not None, 8.0)
    assert driver.reconnects == 1
    assert driver.fault(time.monotonic()) is None
