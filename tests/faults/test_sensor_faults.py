"""Sensor faults: NaN, negative, infinite and out-of-range readings, dropouts and noise."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import zmq
from faultrun import run_b1

import protocol
from protocol import transport

pytestmark = [pytest.mark.fault]

NOISY = (
    "--sim-set",
    "sonar.dropout_prob=0.05",
    "--sim-set",
    "sonar.range_noise_sd_m=0.1",
    "--sim-set",
    "sonar.fault_prob=0.01",
)


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["paper-p2p", "paper-case1", "paper-case2"])
def test_paper_scenarios_complete_with_dropouts_noise_and_garbage(
    b2_endpoint: str, tmp_path: Path, scenario: str
) -> None:
    """GIVEN a sounder with 5% dropouts, 10 cm noise and 1% garbage readings
    WHEN B1 flies the paper's scenarios THEN each completes with 0 collisions, and B1 refused
    every garbage reading before sending (counted, logged) instead of forwarding it."""
    run = run_b1(b2_endpoint, tmp_path, "--scenario", scenario, *NOISY)
    assert run.returncode == 0, run.log[-2000:]
    assert run.truth["collisions"] == 0
    mission = run.mission
    assert mission["completed"] is True
    assert mission["sensor_faults"] > 0 and mission["dropouts"] > 0
    assert run.log.count("sonar fault refused") == mission["sensor_faults"]
    assert mission["link"]["errors"] == 0  # B2 never had to refuse anything B1 sent


@pytest.mark.parametrize(
    ("value", "message"),
    [
        (math.nan, "got nan"),
        (-1.0, "got -1.0"),
        (math.inf, "got inf"),
        (40.0, "got 40.0"),
    ],
)
def test_b2_refuses_bad_ranges_again_if_they_arrive(
    b2_endpoint: str, value: float, message: str
) -> None:
    """GIVEN a session with B2 WHEN a RANGES frame carries a bad range THEN B2 answers ERROR
    bad_frame naming the field and the value, and still serves the next DECIDE."""
    context = zmq.Context()
    client = transport.dealer(context, b2_endpoint)
    try:
        hello = protocol.Hello(1, 0, "test", 1.0, 2.0, 15.0, 360, 30.0)
        client.send(protocol.encode(hello))
        assert client.poll(10000)
        assert isinstance(protocol.decode(client.recv()), protocol.Welcome)
        good = protocol.encode(
            protocol.Ranges(
                2,
                0,
                0.0,
                0.0,
                0.0,
                15.0,
                protocol.float32_array([0.0]),
                protocol.float32_array([5.0]),
            )
        )
        raw = bytearray(good)
        raw[-4:] = protocol.float32_array([value]).tobytes()
        client.send(bytes(raw))
        assert client.poll(10000)
        error = protocol.decode(client.recv())
        assert isinstance(error, protocol.Error)
        assert error.code == "bad_frame" and error.answers == 2
        assert error.message.startswith("RANGES.ranges_m[0]: expected metres")
        assert error.message.endswith(message)
        client.send(protocol.encode(protocol.Decide(3, 0, 0.0, 0.0, 0.0, 0.0, 10.0, 0.0)))
        assert client.poll(10000)
        heading = protocol.decode(client.recv())
        assert isinstance(heading, protocol.Heading) and heading.answers == 3
    finally:
        client.close()
        context.term()
