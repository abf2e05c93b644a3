"""The plant against the standard tools: brping reads a distance over UDP, pymavlink sees a
submarine's HEARTBEAT and a LOCAL_POSITION_NED that moves when sent a velocity."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator

import pytest
from brping import Ping1D
from pymavlink import mavutil

from sim.backend import make_backend
from sim.plant.plant import Plant


@pytest.fixture
def plant() -> Iterator[Plant]:
    served = Plant(make_backend("paper-p2p"), "tcp:127.0.0.1:0", "udp:127.0.0.1:0")
    thread = threading.Thread(target=served.run, daemon=True)
    thread.start()
    yield served
    served.stop()
    thread.join(timeout=5)
    served.close()


def test_brping_reads_a_distance(plant: Plant) -> None:
    """GIVEN brping's own Ping1D on the plant's UDP port THEN it initialises and get_distance
    reports the noise floor at the end of the device's default 30 m range (nothing near the
    start). (brping 0.2's own set_range and get_distance_simple fail on its merged message
    table, against the real device as here: controller_b1.hardware.ping1d works round it.)"""
    device = Ping1D()
    device.connect_udp("127.0.0.1", plant.ping_port)
    try:
        assert device.initialize()
        reading = device.get_distance()
        assert reading is not None
        assert (reading["distance"], reading["confidence"]) == (30000, 10)
        assert reading["ping_number"] >= 1
    finally:
        device.iodev.close()


def test_pymavlink_sees_a_submarine_that_moves_when_sent_a_velocity(plant: Plant) -> None:
    link = mavutil.mavlink_connection(f"tcp:127.0.0.1:{plant.mavlink_port}", source_system=255)
    try:
        heartbeat = link.wait_heartbeat(timeout=5)
        assert heartbeat is not None
        assert heartbeat.type == mavutil.mavlink.MAV_TYPE_SUBMARINE
        assert heartbeat.autopilot == mavutil.mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
        assert link.flightmode == "MANUAL"
        link.set_mode(link.mode_mapping()["GUIDED"])
        link.arducopter_arm()
        link.motors_armed_wait()
        first = link.recv_match(type="LOCAL_POSITION_NED", blocking=True, timeout=2)
        end = time.monotonic() + 3.0
        while time.monotonic() < end:
            link.mav.set_position_target_local_ned_send(
                0, 1, 1, mavutil.mavlink.MAV_FRAME_LOCAL_NED, 0b110111000111,
                0, 0, 0, 0.0, 0.5, 0, 0, 0, 0, 0, 0,
            )  # fmt: skip
            time.sleep(0.1)
        while link.recv_match(type="LOCAL_POSITION_NED", blocking=False) is not None:
            pass  # drain what queued up
        last = link.recv_match(type="LOCAL_POSITION_NED", blocking=True, timeout=2)
        # East at 0.5 m/s with the yaw ignored: the vehicle turns east and surges that way.
        assert last.y - first.y > 0.3
    finally:
        link.close()
