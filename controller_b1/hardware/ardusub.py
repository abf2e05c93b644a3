"""An ArduSub autopilot over MAVLink as B1's ``Vehicle``, through ``pymavlink`` (ardupilotmega).

Endpoints as ``mavutil`` takes them: ``tcp:HOST:PORT`` (SITL, BlueOS's router), ``udpin:HOST:PORT``,
``udpout:HOST:PORT`` and ``serial:DEVICE:BAUD``. B1 is an onboard controller
(``MAV_TYPE_ONBOARD_CONTROLLER``, component 191) on the autopilot's system and sends its own
HEARTBEAT at 1 Hz.

At :meth:`ArduSubLink.start` it waits for the autopilot's HEARTBEAT (a submarine on ArduPilot),
asks for ``LOCAL_POSITION_NED`` and ``ATTITUDE`` with ``MAV_CMD_SET_MESSAGE_INTERVAL``, switches
to GUIDED and arms if the config says ``arm = true`` (else the operator arms). Motion is
``SET_POSITION_TARGET_LOCAL_NED`` in ``MAV_FRAME_LOCAL_NED``: a velocity along the commanded
heading plus the yaw, position, acceleration and yaw rate ignored (:data:`VELOCITY_YAW_MASK`),
depth kept (vz = 0). A thread owns the connection: it reads every message, keeps the pose and
the autopilot's status, sends the HEARTBEAT, and re-sends the latest setpoint at
``command_rate_hz`` (>= 5 Hz, well inside ArduSub's 3 s guided timeout) while the guard
(:mod:`.guard`) lets B1 command. Messages that are not the autopilot's (another system or
component) and bytes that do not parse are ignored and counted (:class:`LinkCounters`).
"""

from __future__ import annotations

import contextlib
import logging
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from controller_b1.drivers import VehicleState
from controller_b1.hardware import frames
from controller_b1.hardware.guard import FLY, HOLD, SILENT, AutopilotStatus, Guard, Verdict

log = logging.getLogger("auh-b1.autopilot")

COMPONENT_ID = mavlink.MAV_COMP_ID_ONBOARD_COMPUTER  # 191
VELOCITY_YAW_MASK = (
    mavlink.POSITION_TARGET_TYPEMASK_X_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_Y_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_Z_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_AX_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_AY_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_AZ_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
)
"""type_mask of a velocity + yaw setpoint: 0x9C7 (2503)."""
SUB_MODES: dict[int, str] = dict(mavutil.mode_mapping_sub)
SUB_MODE_NUMBERS = {name: number for number, name in SUB_MODES.items()}
GUIDED = SUB_MODE_NUMBERS["GUIDED"]


class AutopilotError(RuntimeError):
    """The autopilot cannot be reached or set up; the message says which and why."""


@dataclass(frozen=True)
class AutopilotSettings:
    arm: bool = False
    resume_on_guided: bool = False
    heartbeat_timeout_s: float = 3.0
    command_rate_hz: float = 10.0
    stream_rate_hz: float = 10.0
    connect_timeout_s: float = 30.0


@dataclass
class LinkCounters:
    """What came in: the autopilot's HEARTBEATs, messages from others (ignored), undecodable
    bytes (ignored), setpoints sent."""

    heartbeats: int = 0
    foreign: int = 0
    malformed: int = 0
    setpoints: int = 0


def mavutil_device(endpoint: str) -> tuple[str, dict[str, Any]]:
    """Our endpoint as mavutil's device string and options; a ValueError names what is wrong."""
    kind, _, rest = endpoint.partition(":")
    if kind in ("tcp", "udpin", "udpout") and rest.count(":") == 1 and rest.split(":")[1].isdigit():
        return endpoint, {}
    if kind == "serial":
        path, _, baud = rest.rpartition(":")
        if path and baud.isdigit():
            return path, {"baud": int(baud)}
    raise ValueError(
        f"autopilot {endpoint!r}: expected tcp:HOST:PORT, udpin:HOST:PORT, udpout:HOST:PORT "
        "or serial:DEVICE:BAUD"
    )


@dataclass(frozen=True)
class Pose:
    t_s: float
    north_m: float
    east_m: float
    vn_mps: float
    ve_mps: float


class ArduSubLink:
    """The connection and its thread. ``clock()``: the backend's time in seconds."""

    def __init__(
        self,
        endpoint: str,
        settings: AutopilotSettings,
        clock: Callable[[], float],
        gate: Callable[[], Verdict] | None = None,
        on_boot_time: Callable[[float], None] | None = None,
    ) -> None:
        self.endpoint = endpoint
        self.device, self.options = mavutil_device(endpoint)
        self.settings = settings
        self.clock = clock
        self.gate = gate
        self.on_boot_time = on_boot_time
        self.counters = LinkCounters()
        self.lock = threading.Lock()
        self.target: tuple[int, int] | None = None
        self.heartbeat_s: float | None = None
        self.mode = "UNKNOWN"
        self.armed = False
        self.pose: Pose | None = None
        self.yaw_rad: float | None = None
        self.yaw_rate_rps = 0.0
        self.acks: dict[int, int] = {}
        self.setpoint: tuple[float, float] | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._boot = time.monotonic()
        self.conn: Any = None

    # --- setup --------------------------------------------------------------------------------

    def start(self, take_control: bool = True) -> None:
        """Connect, find the autopilot, ask for the pose and, with ``take_control``, GUIDED
        and (if configured) arming. Raises AutopilotError."""
        try:
            self.conn = mavutil.mavlink_connection(
                self.device,
                source_system=1,
                source_component=COMPONENT_ID,
                dialect="ardupilotmega",
                autoreconnect=True,
                **self.options,
            )
        except Exception as exc:
            raise AutopilotError(f"autopilot {self.endpoint}: cannot open ({exc})") from None
        self.conn.robust_parsing = True
        self.conn.mav.robust_parsing = True
        self._thread = threading.Thread(target=self._run, name="mavlink", daemon=True)
        self._thread.start()
        deadline = time.monotonic() + self.settings.connect_timeout_s
        if not self._wait(lambda: self.target is not None, deadline):
            self.close()
            raise AutopilotError(
                f"autopilot {self.endpoint}: no ArduSub HEARTBEAT within "
                f"{self.settings.connect_timeout_s:.0f} s"
            )
        interval_us = 1e6 / self.settings.stream_rate_hz
        for message_id in (
            mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
            mavlink.MAVLINK_MSG_ID_ATTITUDE,
        ):
            self.command_long(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, message_id, interval_us)
        if not self._wait(lambda: self.pose is not None and self.yaw_rad is not None, deadline):
            self.close()
            raise AutopilotError(
                f"autopilot {self.endpoint}: no LOCAL_POSITION_NED/ATTITUDE (has the EKF an "
                "origin and a position estimate?)"
            )
        log.info(
            "autopilot %s: system %d component %d, mode %s, %s",
            self.endpoint,
            *self.target,  # type: ignore[misc]
            self.mode,
            "armed" if self.armed else "disarmed",
        )
        if not take_control:
            return
        if self.mode != "GUIDED":
            self.request_mode(GUIDED, deadline)
        if self.settings.arm and not self.armed:
            self.request_arm(deadline)
        elif not self.armed:
            log.warning("autopilot: disarmed, arm = false: waiting for the operator to arm")

    def request_mode(self, mode: int, deadline: float) -> None:
        self.command_long(
            mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, mode
        )
        self._wait(lambda: self.acks.get(mavlink.MAV_CMD_DO_SET_MODE) is not None, deadline)
        result = self.acks.get(mavlink.MAV_CMD_DO_SET_MODE)
        if result == mavlink.MAV_RESULT_ACCEPTED:
            # The guard goes by the HEARTBEAT's mode: wait for the one that confirms it.
            self._wait(lambda: self.mode == SUB_MODES.get(mode), deadline)
            log.info("autopilot: switched to %s", SUB_MODES.get(mode, mode))
        else:
            log.error("autopilot: %s refused (result %s): B1 waits", SUB_MODES.get(mode), result)

    def request_arm(self, deadline: float) -> None:
        self.command_long(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        self._wait(
            lambda: self.acks.get(mavlink.MAV_CMD_COMPONENT_ARM_DISARM) is not None, deadline
        )
        result = self.acks.get(mavlink.MAV_CMD_COMPONENT_ARM_DISARM)
        if result == mavlink.MAV_RESULT_ACCEPTED:
            self._wait(lambda: self.armed, deadline)
            log.info("autopilot: armed (arm = true)")
        else:
            log.error("autopilot: arming refused (result %s): waiting for the operator", result)

    def command_long(self, command: int, *params: float) -> None:
        values = [float(p) for p in params] + [0.0] * (7 - len(params))
        self.acks.pop(command, None)
        assert self.target is not None
        with self.lock:
            self.conn.mav.command_long_send(*self.target, command, 0, *values)

    def _wait(self, done: Callable[[], bool], deadline: float) -> bool:
        while not done():
            if time.monotonic() > deadline or self._stop.is_set():
                return False
            time.sleep(0.01)
        return True

    # --- the thread ---------------------------------------------------------------------------

    def _run(self) -> None:
        next_heartbeat = 0.0
        next_setpoint = 0.0
        period = 1.0 / self.settings.command_rate_hz
        while not self._stop.is_set():
            try:
                message = self.conn.recv_match(blocking=True, timeout=0.01)
            except Exception as exc:  # a dropped TCP link, a serial error
                log.warning("autopilot %s: read failed (%s)", self.endpoint, exc)
                time.sleep(0.1)
                message = None
            if message is not None:
                self.handle(message)
            now = time.monotonic()
            if now >= next_heartbeat:
                next_heartbeat = now + 1.0
                self._send_heartbeat()
            if now >= next_setpoint:
                next_setpoint = now + period
                self.resend()

    def handle(self, message: Any) -> None:
        """One received message: the autopilot's own are used, everything else counted."""
        kind = message.get_type()
        if kind == "BAD_DATA":
            self.counters.malformed += 1
            return
        source = (message.get_srcSystem(), message.get_srcComponent())
        if self.target is None:
            if (
                kind == "HEARTBEAT"
                and message.type == mavlink.MAV_TYPE_SUBMARINE
                and message.autopilot == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
            ):
                self.target = source
            else:
                # Before the autopilot's first HEARTBEAT nothing says whose a message is.
                if kind == "HEARTBEAT":
                    self.counters.foreign += 1
                return
        if source != self.target:
            self.counters.foreign += 1
            return
        if kind in ("LOCAL_POSITION_NED", "ATTITUDE") and self.on_boot_time is not None:
            self.on_boot_time(message.time_boot_ms / 1000.0)
        now = self.clock()
        if kind == "HEARTBEAT":
            if message.type != mavlink.MAV_TYPE_SUBMARINE:
                self.counters.foreign += 1
                return
            self.counters.heartbeats += 1
            self.heartbeat_s = now
            self.mode = SUB_MODES.get(message.custom_mode, f"MODE{message.custom_mode}")
            self.armed = bool(message.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
            self.resend()  # a mode change stops the setpoints at once
        elif kind == "LOCAL_POSITION_NED":
            self.pose = Pose(now, message.x, message.y, message.vx, message.vy)
        elif kind == "ATTITUDE":
            self.yaw_rad = message.yaw
            self.yaw_rate_rps = message.yawspeed
        elif kind == "COMMAND_ACK":
            self.acks[message.command] = message.result
        elif kind == "STATUSTEXT":
            log.info("autopilot says: %s", message.text)

    def _send_heartbeat(self) -> None:
        with self.lock:
            self.conn.mav.heartbeat_send(
                mavlink.MAV_TYPE_ONBOARD_CONTROLLER,
                mavlink.MAV_AUTOPILOT_INVALID,
                0,
                0,
                mavlink.MAV_STATE_ACTIVE,
            )

    def resend(self) -> None:
        """Send the latest setpoint if the gate still lets B1 command."""
        action = FLY if self.gate is None else self.gate().action
        if action == SILENT:
            self.setpoint = None
        setpoint = self.setpoint
        if setpoint is None or self.target is None:
            return
        speed, heading = setpoint
        if action == HOLD:
            speed = 0.0  # until the loop's next hold() fixes the yaw to keep
        north, east = frames.velocity_ned(speed, heading)
        with self.lock:
            self.conn.mav.set_position_target_local_ned_send(
                int((time.monotonic() - self._boot) * 1000) & 0xFFFFFFFF,
                *self.target,
                mavlink.MAV_FRAME_LOCAL_NED,
                VELOCITY_YAW_MASK,
                0.0,
                0.0,
                0.0,
                north,
                east,
                0.0,
                0.0,
                0.0,
                0.0,
                frames.heading_to_yaw_rad(heading),
                0.0,
            )
        self.counters.setpoints += 1

    def status(self) -> AutopilotStatus:
        return AutopilotStatus(self.heartbeat_s, self.mode, self.armed)

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=2.0)
        if self.conn is not None:
            with contextlib.suppress(Exception):
                self.conn.close()


class ArduSubVehicle:
    """The ``Vehicle``: the loop's commands through the guard to the autopilot.

    ``sonar_fault(t_s)``: what is wrong with the sounder, or None (a fault holds the vehicle)."""

    def __init__(
        self,
        link: ArduSubLink,
        guard: Guard,
        sonar_fault: Callable[[float], str | None],
        radius_m: float,
        max_speed_mps: float,
        max_yaw_rate_dps: float,
    ) -> None:
        self.link = link
        self.guard = guard
        self.sonar_fault = sonar_fault
        self.radius_m = radius_m
        self.max_speed_mps = max_speed_mps
        self.max_yaw_rate_dps = max_yaw_rate_dps
        self._held_heading: float | None = None
        self._verdict_lock = threading.Lock()
        self.verdict = Verdict(SILENT, "starting")
        self.pauses = 0
        link.gate = self.assess

    def assess(self) -> Verdict:
        """The guard's verdict now; a change is logged once."""
        with self._verdict_lock:
            t_s = self.link.clock()
            verdict = self.guard.assess(t_s, self.link.status(), self.sonar_fault(t_s))
            if verdict.action != self.verdict.action:
                if verdict.action == FLY:
                    log.warning("autopilot: B1 commands again: the mission goes on")
                else:
                    self.pauses += 1
                    what = "holding" if verdict.action == HOLD else "not commanding"
                    log.warning("paused, %s: %s", what, verdict.reason)
            self.verdict = verdict
            return verdict

    def state(self) -> VehicleState:
        link = self.link
        pose, yaw = link.pose, link.yaw_rad
        if pose is None or yaw is None:
            raise RuntimeError("autopilot: no pose yet")
        x_m, y_m = frames.ned_to_local(pose.north_m, pose.east_m)
        heading = frames.yaw_to_heading_deg(yaw)
        return VehicleState(
            link.clock(),
            x_m,
            y_m,
            heading,
            frames.surge_mps(pose.vn_mps, pose.ve_mps, heading),
            math.degrees(link.yaw_rate_rps),
        )

    def command(self, speed_mps: float, heading_deg: float) -> None:
        verdict = self.assess()
        if verdict.action == FLY:
            self._held_heading = None
            self._set(min(max(speed_mps, 0.0), self.max_speed_mps), heading_deg)
        else:
            self._hold(verdict)

    def hold(self) -> None:
        self._hold(self.assess())

    def _hold(self, verdict: Verdict) -> None:
        if verdict.action == SILENT:
            self._held_heading = None
            self.link.setpoint = None
            return
        if self._held_heading is None:
            self._held_heading = self.state().heading_deg if self.link.yaw_rad is not None else 0.0
        self._set(0.0, self._held_heading)

    def _set(self, speed_mps: float, heading_deg: float) -> None:
        self.link.setpoint = (speed_mps, heading_deg)
        self.link.resend()
