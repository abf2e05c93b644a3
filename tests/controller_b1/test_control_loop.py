"""controller_b1.loop.ControlLoop, stepped by hand against a fake backend and a fake link to B2,
with the wall clock (B2's deadlines and the session) injected and stepped by the test, as
PX4-Avoidance tests its failsafe by stepping time: GIVEN a situation, WHEN time passes or B2
answers, THEN the pilot's mode, the vehicle's commands, the frames on the link and the summary's
counters are what the failsafe and the session rules say."""

from __future__ import annotations

import dataclasses
import itertools
import json
import logging
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from controller_b1.config import B1Config
from controller_b1.drivers import MissionSpec, Ping, VehicleState
from controller_b1.link import LinkCounters
from controller_b1.loop import ControlLoop
from controller_b1.pilot import Mode, MotionConfig
from controller_b1.sweep import SweepConfig
from controller_b1.telemetry import Telemetry
from protocol import Error, Heading, Message, Welcome, float32_array

START = (0.0, 0.0)
TARGET = (0.0, 100.0)
OBSTACLE_M = 4.0
"""Range of the rock ahead, inside the 5 m danger range: the first ping makes the pilot sweep."""


class WallClock:
    """Monotonic nanoseconds that move only when the test (or a wait on the fake link) says."""

    def __init__(self) -> None:
        self.now_ns = 5_000_000_000

    def __call__(self) -> int:
        return self.now_ns

    def advance(self, seconds: float) -> None:
        self.now_ns += round(seconds * 1e9)


class FakeVehicle:
    """Turns to the commanded heading at once and moves at the commanded speed; records every
    command (``("command", speed, heading)`` or ``("hold",)``)."""

    max_speed_mps = 0.8
    max_yaw_rate_dps = 30.0
    radius_m = 1.0

    def __init__(self, backend: FakeBackend) -> None:
        self._backend = backend
        self.x_m, self.y_m = START
        self.heading_deg = 0.0
        self.speed_mps = 0.0
        self.commands: list[tuple[Any, ...]] = []

    def state(self) -> VehicleState:
        return VehicleState(
            self._backend.t_s, self.x_m, self.y_m, self.heading_deg, self.speed_mps, 0.0
        )

    def command(self, speed_mps: float, heading_deg: float) -> None:
        self.commands.append(("command", speed_mps, heading_deg))
        self.speed_mps, self.heading_deg = speed_mps, heading_deg

    def hold(self) -> None:
        self.commands.append(("hold",))
        self.speed_mps = 0.0

    def move(self, dt_s: float) -> None:
        bearing = math.radians(self.heading_deg)
        self.x_m += self.speed_mps * dt_s * math.sin(bearing)
        self.y_m += self.speed_mps * dt_s * math.cos(bearing)


class FakeSonar:
    """Echoes from a rock dead ahead of the start: ``OBSTACLE_M`` within 20 deg of north."""

    max_range_m = 15.0
    ping_period_s = 0.1

    def __init__(self, backend: FakeBackend) -> None:
        self._backend = backend
        self.echo: Callable[[float], float | None] = lambda bearing: (
            OBSTACLE_M if min(bearing, 360.0 - bearing) <= 20.0 else None
        )

    def ping(self) -> Ping | None:
        heading = self._backend.vehicle.heading_deg
        return Ping(self._backend.t_s, heading, self.echo(heading))


class FakeBackend:
    """The ``controller_b1.drivers.Backend`` protocol: a vehicle, a sonar and a clock."""

    def __init__(self) -> None:
        self.t_s = 0.0
        self.vehicle = FakeVehicle(self)
        self.sonar = FakeSonar(self)
        self.mission = MissionSpec("straight", (), *START, 0.0, TARGET, 10.0, 0.2)

    def now_s(self) -> float:
        return self.t_s

    def advance(self, dt_s: float) -> None:
        self.vehicle.move(dt_s)
        self.t_s += dt_s

    def close(self) -> None:
        pass


class FakeLink:
    """The link the loop uses (``controller_b1.link.Link``). Every frame B1 sends is kept in
    ``sent`` as (type, seq); ``b2`` plays B2: called with each frame, it returns B2's replies,
    which wait in the inbox for the next ``receive``. A ``receive`` with nothing to read takes its
    whole timeout on the wall clock (plus a microsecond: a poll is never free)."""

    endpoint = "tcp://127.0.0.1:5555"

    def __init__(self, clock: WallClock) -> None:
        self.clock = clock
        self.hello_seq: int | None = None
        self.welcome: Welcome | None = None
        self.counters = LinkCounters()
        self.sent: list[tuple[str, int]] = []
        self.inbox: list[Message] = []
        self.handshake_checks: list[tuple[int, int, int, str]] = []
        self.decide_ns: list[int] = []
        self.b2: Callable[[str, int], list[Message]] = self.welcoming_b2
        self.on_wait: Callable[[], None] = lambda: None
        """Called by every ``receive`` that finds nothing (after its wait)."""
        self._seq = 0

    @staticmethod
    def welcoming_b2(kind: str, seq: int) -> list[Message]:
        """B2 that welcomes every HELLO and never answers a DECIDE."""
        return [Welcome(1, 0, seq, {"alpha_deg": 1.0})] if kind == "HELLO" else []

    @property
    def welcomed(self) -> bool:
        return self.welcome is not None

    def _send(self, kind: str) -> int:
        self._seq += 1
        self.sent.append((kind, self._seq))
        self.counters.sent += 1
        self.inbox.extend(self.b2(kind, self._seq))
        return self._seq

    def hello(self) -> int:
        self.welcome = None
        self.hello_seq = self._seq + 1
        return self._send("HELLO")

    def ranges(self, *args: Any) -> bool:
        self._send("RANGES")
        return True

    def decide(self, *args: Any, **kwargs: Any) -> tuple[int, int]:
        self.decide_ns.append(self.clock())
        return self._send("DECIDE"), self.decide_ns[-1]

    def heartbeat(self) -> bool:
        self._send("HEARTBEAT")
        return True

    def receive(self, timeout_s: float) -> list[Message]:
        if not self.inbox:
            self.clock.advance(timeout_s + 1e-6)
            self.on_wait()
            return []
        out, self.inbox = self.inbox, []
        for message in out:
            if isinstance(message, Welcome) and message.answers == self.hello_seq:
                self.welcome = message
        return out

    def check_handshake(self, now_ns: int, after_hellos: int, repeat_ns: int, key: str) -> bool:
        self.handshake_checks.append((now_ns, after_hellos, repeat_ns, key))
        return False

    def kinds(self) -> list[str]:
        return [kind for kind, _ in self.sent]

    def last(self, kind: str) -> int:
        return [seq for k, seq in self.sent if k == kind][-1]


@dataclasses.dataclass
class Rig:
    loop: ControlLoop
    backend: FakeBackend
    link: FakeLink
    clock: WallClock

    def step(self, count: int = 1) -> None:
        """``count`` control steps, a control period of wall time each (as in real time)."""
        for _ in range(count):
            self.loop.step()
            self.clock.advance(self.loop.config.control_period_s)

    def step_until(self, done: Callable[[], bool], limit: int = 500) -> int:
        for steps in range(1, limit + 1):
            self.step()
            if done():
                return steps
        raise AssertionError(f"not reached within {limit} steps")

    def counters(self) -> dict[str, Any]:
        return self.loop.summary(self.backend.vehicle.state(), 0.0)


def _rig(realtime: bool = False, telemetry: Telemetry | None = None) -> Rig:
    clock = WallClock()
    backend = FakeBackend()
    link = FakeLink(clock)
    # The paper's rules (act on the first echo, the +-14 deg sweep): these tests are about the
    # loop's mechanics, and count the pings of one sweep.
    config = dataclasses.replace(
        B1Config(),
        realtime=realtime,
        motion=MotionConfig(confirm_radius_m=0.0, guard_radius_m=0.0),
        sweep=SweepConfig(danger_half_width_deg=0.0),
    )
    loop = ControlLoop(
        config, backend, link, telemetry or Telemetry(None), wall_ns=clock, sleep=clock.advance
    )
    return Rig(loop, backend, link, clock)


def _decide_in_flight(rig: Rig) -> int:
    """GIVEN part: welcomed, the rock ahead seen, the sweep done and a DECIDE sent. Its seq."""
    rig.step_until(lambda: "DECIDE" in rig.link.kinds())
    return rig.link.last("DECIDE")


def _decisions_csv(directory: Path) -> list[list[str]]:
    lines = (directory / "decisions.csv").read_text().splitlines()
    return [line.split(",") for line in lines[1:]]


def test_the_first_welcome_starts_the_pilot_and_the_rock_ahead_makes_it_sweep_then_decide(
    tmp_path: Path,
) -> None:
    """GIVEN B2 welcomes the HELLO WHEN the loop steps THEN it leaves the initial hold to cruise,
    the first ping (the rock at 4 m) makes it hover and sweep the 29-bearing fan, streaming each
    ping as RANGES, and only then does it send a DECIDE; trajectory.csv has a row per step with
    the mode's plain value."""
    telemetry = Telemetry(tmp_path)
    rig = _rig(realtime=True, telemetry=telemetry)
    rig.step()
    assert rig.link.kinds() == ["HELLO"] and rig.loop.pilot.mode == Mode.HOLD
    rig.step()
    assert rig.loop.pilot.mode == Mode.SWEEP
    _decide_in_flight(rig)
    kinds = rig.link.kinds()
    assert kinds.count("RANGES") == 1 + 29 and kinds[-1] == "DECIDE"
    assert kinds.index("RANGES") > kinds.index("HELLO")
    telemetry.close()
    rows = (tmp_path / "trajectory.csv").read_text().splitlines()[1:]
    assert len(rows) == rig.counters()["steps"]
    modes = [row.split(",")[4] for row in rows]
    assert modes[:2] == ["hold", "sweep"] and set(modes) == {"hold", "sweep"}
    assert rows[0].endswith(",hold,") and rows[1].endswith(",sweep,")  # no desired heading


def test_while_no_fresh_heading_the_vehicle_hovers_and_a_stale_one_is_ignored() -> None:
    """GIVEN a DECIDE in flight (real time: the loop only polls) WHEN steps pass within the
    deadline, and a HEADING answering an older seq arrives THEN every step commands hold, the
    vehicle stays put, and the stale HEADING is counted, not flown."""
    rig = _rig(realtime=True)
    seq = _decide_in_flight(rig)
    vehicle = rig.backend.vehicle
    where = (vehicle.x_m, vehicle.y_m)
    vehicle.commands.clear()
    rig.step(3)
    rig.link.inbox.append(Heading(90, 0, seq - 1, 90.0, "avoiding", 10.0))
    rig.step()
    assert vehicle.commands == [("hold",)] * 4
    assert (vehicle.x_m, vehicle.y_m) == where
    assert rig.loop.pilot.mode == Mode.SWEEP and rig.loop.decisions.pending is not None
    counters = rig.counters()
    assert counters["stale_replies"] == 1 and counters["decisions"] == 0
    assert counters["holds"] == 0 and counters["timeouts"] == 0


def test_in_real_time_a_fresh_heading_waiting_at_the_next_step_is_flown() -> None:
    """GIVEN a DECIDE in flight in real time WHEN its fresh answer waits at the next step THEN
    the vehicle flies it."""
    rig = _rig(realtime=True)
    seq = _decide_in_flight(rig)
    rig.link.inbox.append(Heading(90, 0, seq, 90.0, "avoiding", 10.0))
    rig.step()
    assert rig.loop.pilot.mode == Mode.AVOID


def test_a_fresh_heading_is_flown_and_recorded(tmp_path: Path) -> None:
    """GIVEN B2 answers every DECIDE at once (lockstep) WHEN the sweep's DECIDE goes out THEN
    the answer is taken in the same step (no time spent waiting), the pilot avoids on B2's
    heading, the vehicle turns to it and then moves along it, and the decision is counted with
    its round trip and written to decisions.csv."""
    telemetry = Telemetry(tmp_path)
    rig = _rig(telemetry=telemetry)

    def answering_b2(kind: str, seq: int) -> list[Message]:
        if kind == "DECIDE":
            primary = float32_array([0.123456, 2.0])
            return [Heading(90, 0, seq, 90.0, "avoiding", 10.0, primary, b"\x00\x01", b"\x01\x01")]
        return FakeLink.welcoming_b2(kind, seq)

    rig.link.b2 = answering_b2
    seq = _decide_in_flight(rig)
    assert rig.clock() - rig.link.decide_ns[-1] == 100_000_000  # one control period, no wait
    assert rig.loop.pilot.mode == Mode.AVOID and rig.loop.decisions.pending is None
    vehicle = rig.backend.vehicle
    rig.step(2)
    assert vehicle.commands[-2] == ("command", 0.0, 90.0)  # 76 deg off: turn on the spot first
    assert vehicle.commands[-1] == ("command", pytest.approx(0.4), 90.0)
    counters = rig.counters()
    assert counters["decisions"] == 1 and counters["holds"] == 0
    assert counters["b2_rtt_us"] == {"p50": 0.0, "p99": 0.0, "max": 0.0}
    telemetry.close()
    rows = _decisions_csv(tmp_path)
    assert [(row[0], row[7], row[8]) for row in rows] == [(str(seq), "90.00", "avoiding")]
    (record,) = [
        json.loads(line) for line in (tmp_path / "histograms.jsonl").read_text().splitlines()
    ]
    assert (record["decision"], record["episode"], record["seq"]) == (1, 1, seq)
    assert record["target_deg"] == pytest.approx(0.0, abs=1.0)  # the target is due north
    assert record["primary"] == [0.1235, 2.0] and record["binary"] == [0, 1]
    assert record["masked"] == [1, 1] and record["params"] == {"alpha_deg": 1.0}


def test_in_real_time_a_decide_unanswered_past_the_deadline_holds_and_is_asked_again(
    tmp_path: Path,
) -> None:
    """GIVEN a DECIDE in flight in real time and a silent B2 WHEN the 0.5 s wall-clock deadline
    passes THEN the step that finds it expired holds (timeouts 1, holds 1, a ``timeout`` row);
    WHEN its answer comes too late THEN it is stale, not flown; WHEN the 0.5 s retry period has
    passed THEN B1 asks again with a new seq, and a second timeout is no new hold."""
    telemetry = Telemetry(tmp_path)
    rig = _rig(realtime=True, telemetry=telemetry)
    seq = _decide_in_flight(rig)
    rig.step_until(lambda: rig.loop.pilot.mode == Mode.HOLD, limit=10)
    waited_ns = rig.clock() - rig.link.decide_ns[-1]
    assert 500_000_000 < waited_ns <= 600_000_000 + 10_000  # found at the next step's poll
    assert rig.loop.decisions.pending is None
    assert rig.counters()["timeouts"] == 1 and rig.counters()["holds"] == 1
    rig.link.inbox.append(Heading(90, 0, seq, 90.0, "avoiding", 10.0))
    rig.step()
    assert rig.counters()["stale_replies"] == 1 and rig.loop.pilot.mode == Mode.HOLD
    assert rig.link.kinds().count("DECIDE") == 2 and rig.link.last("DECIDE") > seq
    rig.step_until(lambda: rig.counters()["timeouts"] == 2, limit=10)
    counters = rig.counters()
    assert counters["holds"] == 1 and counters["decisions"] == 0
    telemetry.close()
    rows = _decisions_csv(tmp_path)
    assert [(row[0], row[8]) for row in rows] == [
        (str(seq), "timeout"),
        (str(rig.link.last("DECIDE")), "timeout"),
    ]


def _slow_b2(rig: Rig, answer_after_s: float) -> None:
    """B2 welcomes every HELLO and answers every DECIDE ``answer_after_s`` of wall time later
    (a loaded host): the wall clock moves on, the backend's does not."""

    def slow(kind: str, seq: int) -> list[Message]:
        if kind == "DECIDE":
            rig.clock.advance(answer_after_s)
            return [Heading(90, 0, seq, 90.0, "avoiding", 10.0)]
        return FakeLink.welcoming_b2(kind, seq)

    rig.link.b2 = slow


def test_in_lockstep_a_slow_answer_is_flown_and_in_real_time_it_holds() -> None:
    """GIVEN B2 answering each DECIDE 800 ms of wall time later (past the 500 ms deadline), the
    simulated clock unmoved meanwhile WHEN the sweep's DECIDE goes out THEN in lockstep the
    answer is flown in that step (no timeout, no hold, the backend's clock where it was when
    B1 asked), while in real time the same answer is too late: B1 holds and counts it stale."""
    lockstep = _rig()
    _slow_b2(lockstep, 0.8)
    _decide_in_flight(lockstep)
    assert lockstep.loop.pilot.mode == Mode.AVOID and lockstep.loop.decisions.pending is None
    counters = lockstep.counters()
    assert counters["decisions"] == 1 and counters["timeouts"] == 0 and counters["holds"] == 0
    assert counters["b2_rtt_us"]["max"] == pytest.approx(800_000.0)

    real_time = _rig(realtime=True)
    _slow_b2(real_time, 0.8)
    _decide_in_flight(real_time)
    assert real_time.loop.pilot.mode == Mode.HOLD
    counters = real_time.counters()
    assert counters["decisions"] == 0 and counters["timeouts"] == 1 and counters["holds"] == 1
    real_time.step()
    assert real_time.counters()["stale_replies"] == 1
    assert real_time.counters()["decisions"] == 0


def test_in_lockstep_a_silent_b2_holds_at_the_stall_limit(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    """GIVEN a DECIDE in flight in lockstep and a silent B2 (dead or stopped, its connection
    still up) WHEN the loop waits THEN it waits the whole 5 s stall limit within that one step
    (in slices of at most a control period, the backend's clock unmoved), then holds (timeouts
    1, holds 1, a ``timeout`` row) saying the stall limit passed; the late answer is stale."""
    telemetry = Telemetry(tmp_path)
    rig = _rig(telemetry=telemetry)
    waits: list[float] = []
    rig.link.on_wait = lambda: (
        waits.append(rig.backend.t_s) if rig.loop.decisions.pending is not None else None
    )
    with caplog.at_level(logging.WARNING, logger="auh-b1"):
        seq = _decide_in_flight(rig)
    stall_s = rig.loop.config.failsafe.lockstep_stall_s
    waited_s = (rig.clock() - rig.link.decide_ns[-1]) / 1e9 - rig.loop.config.control_period_s
    assert stall_s < waited_s < stall_s + 0.001
    assert len(waits) == round(stall_s / rig.loop.config.control_period_s)
    assert set(waits) == {rig.backend.t_s}  # the simulation stood still
    assert rig.loop.pilot.mode == Mode.HOLD and rig.loop.decisions.pending is None
    counters = rig.counters()
    assert counters["timeouts"] == 1 and counters["holds"] == 1 and counters["decisions"] == 0
    assert f"no HEADING for DECIDE {seq} in 5 s of wall time" in caplog.text
    assert "failsafe.lockstep_stall_s" in caplog.text
    rig.link.inbox.append(Heading(90, 0, seq, 90.0, "avoiding", 10.0))
    rig.step()
    assert rig.counters()["stale_replies"] == 1 and rig.loop.pilot.mode == Mode.HOLD
    telemetry.close()
    first = _decisions_csv(tmp_path)[0]
    assert (first[0], first[8]) == (str(seq), "timeout")


def _dying_b2(rig: Rig) -> Callable[[str, int], list[Message]]:
    """B2 that welcomes every HELLO and dies at each DECIDE: the next receive finds that the
    socket monitor reported the connection dropped."""

    def drop() -> None:
        rig.link.counters.disconnects += 1
        rig.link.on_wait = lambda: None

    def b2(kind: str, seq: int) -> list[Message]:
        if kind == "DECIDE":
            rig.link.on_wait = drop
            return []
        return FakeLink.welcoming_b2(kind, seq)

    return b2


def test_in_lockstep_a_dropped_connection_gives_up_the_decide_at_once() -> None:
    """GIVEN B2 dies as a DECIDE goes out (the socket monitor reports the connection dropped)
    WHEN the loop waits for the answer THEN in lockstep it holds at once, without waiting out
    the stall limit (timeouts 1, holds 1); in real time the wall-clock deadline alone counts,
    so the DECIDE stays in flight."""

    lockstep = _rig()
    lockstep.link.b2 = _dying_b2(lockstep)
    _decide_in_flight(lockstep)
    waited_ns = lockstep.clock() - lockstep.link.decide_ns[-1] - 100_000_000
    assert waited_ns <= lockstep.loop.config.control_period_s * 1e9 + 1_000  # one slice
    assert lockstep.loop.pilot.mode == Mode.HOLD and lockstep.loop.decisions.pending is None
    assert lockstep.counters()["timeouts"] == 1 and lockstep.counters()["holds"] == 1

    real_time = _rig(realtime=True)
    real_time.link.b2 = _dying_b2(real_time)
    _decide_in_flight(real_time)
    real_time.step()
    assert real_time.loop.pilot.mode == Mode.SWEEP and real_time.loop.decisions.pending
    assert real_time.counters()["timeouts"] == 0


def test_in_lockstep_steps_run_unpaced_but_holding_for_b2_is_paced() -> None:
    """GIVEN the lockstep loop running and B2 dying at the first DECIDE WHEN it holds for want
    of an answer THEN its steps until then took no wall time of their own (as fast as B2
    answers), while each step spent holding waits out a control period on the wall clock, so
    the simulated clock does not spin while B2 is away."""
    rig = _rig()
    rig.link.b2 = _dying_b2(rig)
    steps: list[tuple[str, int]] = []
    advance = rig.backend.advance

    def record_and_advance(dt_s: float) -> None:
        steps.append((rig.loop.pilot.mode.value, rig.clock()))
        advance(dt_s)
        if sum(1 for mode, _ in steps if mode == "hold") == 10:
            rig.loop.stop.set()

    rig.backend.advance = record_and_advance  # type: ignore[method-assign]
    assert rig.loop.run() == 0
    first_hold = next(i for i, (mode, _) in enumerate(steps) if mode == "hold")
    gaps = [later - earlier for (_, earlier), (_, later) in itertools.pairwise(steps)]
    assert first_hold > 20 and max(gaps[: first_hold - 1]) < 1_000_000  # under 1 ms each
    assert min(gaps[first_hold:]) >= 100_000_000  # a control period each
    assert rig.counters()["timeouts"] >= 1 and rig.counters()["holds"] == 1


def test_in_lockstep_a_stop_while_waiting_for_an_answer_ends_the_wait() -> None:
    """GIVEN a DECIDE in flight in lockstep and a silent B2 WHEN SIGTERM sets the stop flag
    0.3 s into the wait THEN the step returns within a slice, not at the stall limit."""
    rig = _rig()
    rig.link.b2 = lambda kind, seq: FakeLink.welcoming_b2(kind, seq) if kind == "HELLO" else []

    def stop_after_300_ms() -> None:
        if rig.link.decide_ns and rig.clock() - rig.link.decide_ns[-1] >= 300_000_000:
            rig.loop.stop.set()

    rig.link.on_wait = stop_after_300_ms
    _decide_in_flight(rig)
    waited_ns = rig.clock() - rig.link.decide_ns[-1] - 100_000_000
    assert 300_000_000 <= waited_ns < 300_010_000
    assert rig.counters()["timeouts"] == 0 and rig.loop.decisions.pending is not None


def _stop_at(rig: Rig, t_s: float) -> None:
    """Set the loop's stop flag once the backend's clock reaches ``t_s``."""
    advance = rig.backend.advance

    def advance_and_stop(dt_s: float) -> None:
        advance(dt_s)
        if rig.backend.t_s >= t_s - 1e-9:
            rig.loop.stop.set()

    rig.backend.advance = advance_and_stop  # type: ignore[method-assign]


def test_in_lockstep_the_first_step_waits_for_the_welcome(tmp_path: Path) -> None:
    """GIVEN B2 that welcomes only the third HELLO (2 s of wall time after the first)
    WHEN the lockstep loop runs THEN until the WELCOME it only says HELLO, once a second
    (checking the CURVE handshake after each): the backend is not stepped, the vehicle is only
    held, and nothing is recorded; the first recorded step is the first flown one, at
    t_s=0.10, already out of hold; every row is a flown step."""
    telemetry = Telemetry(tmp_path)
    rig = _rig(telemetry=telemetry)
    rig.link.b2 = lambda kind, seq: [Welcome(1, 0, seq, {})] if kind == "HELLO" and seq == 3 else []
    waits: list[tuple[float, list[tuple[Any, ...]]]] = []
    rig.link.on_wait = lambda: waits.append((rig.backend.t_s, list(rig.backend.vehicle.commands)))
    _stop_at(rig, 1.0)
    assert rig.loop.run() == 0
    telemetry.close()
    kinds = rig.link.kinds()
    assert kinds[:3] == ["HELLO"] * 3 and "HELLO" not in kinds[3:] and "RANGES" in kinds
    assert len(rig.link.handshake_checks) == 2  # the two HELLOs the loop sent (run sent one)
    assert len(waits) >= 20 and {t for t, _ in waits[:20]} == {0.0}
    assert {tuple(commands) for _, commands in waits[:20]} == {(("hold",),)}
    rows = (tmp_path / "trajectory.csv").read_text().splitlines()[1:]
    assert len(rows) == rig.counters()["steps"] == 10
    assert rows[0].startswith("0.10,") and "hold" not in {row.split(",")[4] for row in rows}
    assert rig.backend.t_s == pytest.approx(1.0)


def test_in_lockstep_a_stop_while_waiting_for_the_session_ends_cleanly(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    """GIVEN a B2 that never answers WHEN the lockstep loop is stopped (SIGTERM) 2.5 s after
    it started THEN run() returns 0, having said HELLO every second and never stepped the
    backend nor recorded a step; its log says why the mission never started, and mission.json
    records an incomplete mission of 0 steps."""
    telemetry = Telemetry(tmp_path)
    rig = _rig(telemetry=telemetry)
    rig.link.b2 = lambda kind, seq: []
    started_ns = rig.clock()
    rig.link.on_wait = lambda: (
        rig.loop.stop.set() if rig.clock() - started_ns >= 2_500_000_000 else None
    )
    with caplog.at_level(logging.INFO, logger="auh-b1"):
        assert rig.loop.run() == 0
    telemetry.close()
    assert rig.link.kinds() == ["HELLO"] * 3
    assert rig.backend.t_s == 0.0 and rig.backend.vehicle.commands[0] == ("hold",)
    assert set(rig.backend.vehicle.commands) == {("hold",)}
    assert "waiting for B2 at tcp://127.0.0.1:5555: holding" in caplog.text
    assert "stopped while waiting for B2 at tcp://127.0.0.1:5555" in caplog.text
    assert "the mission never started" in caplog.text
    assert (tmp_path / "trajectory.csv").read_text().splitlines()[1:] == []
    mission = json.loads((tmp_path / "mission.json").read_text())
    assert mission["steps"] == 0 and mission["completed"] is False


def test_in_real_time_the_loop_steps_and_holds_while_waiting_for_the_welcome() -> None:
    """GIVEN B2 that welcomes only the second HELLO WHEN the real-time loop runs THEN it steps
    and holds meanwhile, as on hardware (the vehicle's time goes on whatever B1 waits for)."""
    rig = _rig(realtime=True)
    rig.link.b2 = lambda kind, seq: [Welcome(1, 0, seq, {})] if kind == "HELLO" and seq == 2 else []
    _stop_at(rig, 1.5)
    assert rig.loop.run() == 0
    kinds = rig.link.kinds()
    assert rig.counters()["steps"] == 15 and kinds[:2] == ["HELLO"] * 2
    assert "HELLO" not in kinds[2:] and "RANGES" in kinds


def test_a_refused_decide_holds_at_once_without_waiting_out_the_deadline(tmp_path: Path) -> None:
    """GIVEN B2 answers the DECIDE with ERROR WHEN the loop reads it THEN it holds in the same
    step (no time spent waiting for the deadline), counts B2's error and the hold but no
    timeout, and writes a ``refused`` row."""
    telemetry = Telemetry(tmp_path)
    rig = _rig(telemetry=telemetry)

    def refusing_b2(kind: str, seq: int) -> list[Message]:
        if kind == "DECIDE":
            return [Error(80, 0, seq, "bad_value", "target_x_m: not finite")]
        return FakeLink.welcoming_b2(kind, seq)

    rig.link.b2 = refusing_b2
    _decide_in_flight(rig)
    assert rig.clock() - rig.link.decide_ns[-1] == 100_000_000  # one control period, no wait
    assert rig.loop.pilot.mode == Mode.HOLD and rig.loop.decisions.pending is None
    counters = rig.counters()
    assert counters["holds"] == 1 and counters["timeouts"] == 0 and counters["decisions"] == 0
    assert counters["link"]["errors"] == 1
    telemetry.close()
    assert [row[8] for row in _decisions_csv(tmp_path)] == ["refused"]


def test_no_session_makes_b1_handshake_again_and_hold_a_decision_meanwhile(
    caplog: pytest.LogCaptureFixture,
) -> None:
    """GIVEN a welcomed loop WHEN B2 answers ``no_session`` (it restarted) THEN the session is
    gone, the pilot's next wish for a decision is held for want of a session (holds 1, no
    DECIDE), and a HELLO goes out within one HELLO period."""
    rig = _rig(realtime=True)
    rig.link.b2 = lambda kind, seq: [Welcome(1, 0, seq, {})] if kind == "HELLO" and seq == 1 else []
    rig.step(2)
    assert rig.link.welcomed and rig.loop.pilot.mode == Mode.SWEEP
    rig.link.inbox.append(Error(70, 0, None, "no_session", "who are you"))
    with caplog.at_level(logging.WARNING, logger="auh-b1"):
        rig.step()
    assert not rig.link.welcomed
    assert "B2 lost our session (restarted?): handshaking again" in caplog.text
    assert rig.link.kinds().count("HELLO") == 1
    assert rig.step_until(lambda: rig.link.kinds().count("HELLO") == 2) <= 10
    rig.step_until(lambda: rig.loop.pilot.mode == Mode.HOLD, limit=100)
    assert "DECIDE" not in rig.link.kinds()
    assert rig.counters()["holds"] == 1 and rig.counters()["link"]["errors"] == 1


def test_a_new_sessions_welcome_drops_the_decide_in_flight_and_sweeps_afresh() -> None:
    """GIVEN a DECIDE in flight WHEN B2 restarts (``no_session``) and welcomes the new HELLO THEN
    the DECIDE is forgotten (no timeout), the pilot sweeps the whole fan again for B2's empty
    grid, and the next DECIDE follows only that sweep's 29 pings."""
    rig = _rig(realtime=True)
    _decide_in_flight(rig)
    rig.link.inbox.append(Error(70, 0, None, "no_session", ""))
    rig.step()
    rig.step_until(lambda: rig.link.welcomed, limit=20)
    assert rig.loop.pilot.mode == Mode.SWEEP and rig.loop.decisions.pending is None
    hello = len(rig.link.sent)
    rig.step_until(lambda: rig.link.kinds().count("DECIDE") == 2)
    after = rig.link.kinds()[hello:]
    assert after.count("RANGES") == 29 and after[-1] == "DECIDE"
    assert rig.counters()["timeouts"] == 0


def test_an_unwelcomed_loop_checks_the_handshake_after_every_hello_and_holds() -> None:
    """GIVEN B2 never answers WHEN the loop steps for 3.5 s THEN it says HELLO every second,
    asks the link to check the CURVE handshake after each (with the configured HELLO count,
    ten HELLO periods between two reports and the pinned key's file), only ever holds the
    vehicle, and the leg's clock stands still."""
    rig = _rig(realtime=True)
    rig.link.b2 = lambda kind, seq: []
    leg_started_s = rig.loop.mission.progress.leg_started_s
    rig.step(35)
    security = rig.loop.config.security
    assert rig.link.kinds() == ["HELLO"] * 4
    assert [check[1:] for check in rig.link.handshake_checks] == [
        (security.handshake_hellos, 10_000_000_000, security.server_key)
    ] * 4
    times = [check[0] for check in rig.link.handshake_checks]
    gaps = [later - earlier for earlier, later in itertools.pairwise(times)]
    assert all(1e9 <= gap < 1.1e9 for gap in gaps)
    assert set(rig.backend.vehicle.commands) == {("hold",)}
    assert rig.loop.mission.progress.leg_started_s == pytest.approx(leg_started_s + 3.5)
    assert rig.counters()["steps"] == 35 and rig.counters()["welcome"] == {}


@pytest.mark.parametrize(
    ("passed_rule", "beam_deg", "side_m"),
    [(False, 0.0, 1.0), (True, 0.0, 1.0), (True, 10.0, 1.0), (True, 0.0, 2.5)],
)
def test_a_confirmed_echo_b2_has_dropped_beside_an_avoid_heading_calls_a_look(
    passed_rule: bool, beam_deg: float, side_m: float
) -> None:
    """GIVEN an area mission hovering 1.6 m east of a corner it confirmed long ago, the water
    round it pinged, and B2 answering a heading that passes the corner 0.5 m off (18 deg off
    its bearing) WHEN B2's window has dropped the corner (``EchoMap.forget_within``) THEN a
    look is called, wide enough to take the corner in, and the corner counts as seen: no second
    look. WHEN B2's window still holds it THEN, with ``look_passed_echoes`` and an exact ray, a
    look is called all the same (VFH+ never answers a heading 0.5 m past a cell its grid holds,
    so B2 has lost it); without the rule, under a 10 deg cone (where the two boards place
    echoes differently), or with a corridor 3.5 m either side (wider than r_rs = 3 m, where
    VFH+ passes cells by design), the corridor check leaves the corner to VFH+ (no look)."""
    area = ((0.0, 0.0), (60.0, 0.0), (60.0, 60.0), (0.0, 60.0))
    here, corner = (30.0, 30.0), (28.545, 30.61)  # the corner 1.58 m off, bearing 293 deg
    answers: dict[bool, tuple[bool, float]] = {}
    for dropped in (False, True):
        rig = _rig()
        rig.backend.mission = MissionSpec("area", area, *here, 0.0, None, 5.0, 0.2)
        rig.backend.sonar.beam_width_deg = beam_deg  # type: ignore[attr-defined]
        config = rig.loop.config
        config = dataclasses.replace(
            config,
            sweep=dataclasses.replace(
                config.sweep, look_passed_echoes=passed_rule, look_corridor_side_m=side_m
            ),
        )
        loop = ControlLoop(config, rig.backend, rig.link, Telemetry(None), wall_ns=rig.clock)
        rig.backend.vehicle.x_m, rig.backend.vehicle.y_m = here
        assert loop.revisits is not None
        cmap = loop.revisits.map
        for bearing in range(0, 360):
            u = math.radians(bearing)
            cmap.mark_free_ray(*here, here[0] + 12.0 * math.sin(u), here[1] + 12.0 * math.cos(u))
        for _ in range(3):
            loop.mission.note_echo(*corner)
            loop.revisits.echo(*corner)
        if dropped:
            assert loop.mission.echoes.forget_within(20.0, 20.0, 40.0, 40.0) == 1
        loop.pilot.mode, loop.pilot.desired_deg = Mode.AVOID, 311.5
        state = rig.backend.vehicle.state()
        looks = loop._unseen_ahead(state, (30.0, 50.0))
        answers[dropped] = (looks, loop.pilot.look_half_width_deg)
        assert not loop._unseen_ahead(state, (30.0, 50.0))
    passed = passed_rule and beam_deg == 0.0 and side_m < 2.0
    assert answers[False][0] is passed
    for looks, half_width in [answers[True]] + ([answers[False]] if passed else []):
        assert looks and 311.5 - half_width <= 293.0  # the look's fan spans the corner's bearing
