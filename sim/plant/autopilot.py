"""A simulated ArduSub autopilot: the MAVLink subset B1 (and a ground station) uses, in front of
the simulator's vehicle. Messages are pymavlink's ardupilotmega dialect, MAVLink 2.

| MAVLink | what the plant does (as ArduSub 4.x) |
|---|---|
| HEARTBEAT out, 1 Hz | ``MAV_TYPE_SUBMARINE``, ``MAV_AUTOPILOT_ARDUPILOTMEGA``, ``MAV_MODE_FLAG_CUSTOM_MODE_ENABLED`` (+ ``SAFETY_ARMED`` when armed), ``custom_mode`` an ArduSub mode number (0 STABILIZE, 1 ACRO, 2 ALT_HOLD, 3 AUTO, 4 GUIDED, 7 CIRCLE, 9 SURFACE, 16 POSHOLD, 19 MANUAL); starts in MANUAL, disarmed |
| COMMAND_LONG ``MAV_CMD_DO_SET_MODE`` (176) / SET_MODE (11) | param2 / ``custom_mode`` a known mode: switched, ACK ACCEPTED; unknown: DENIED |
| COMMAND_LONG ``MAV_CMD_COMPONENT_ARM_DISARM`` (400) | param1 1 arms, 0 disarms; ACK ACCEPTED |
| COMMAND_LONG ``MAV_CMD_SET_MESSAGE_INTERVAL`` (511) | param1 message id (LOCAL_POSITION_NED 32, ATTITUDE 30), param2 interval in us (-1 stops, 0 the default); ACK ACCEPTED, other ids DENIED |
| other COMMAND_LONG | ACK UNSUPPORTED |
| SET_POSITION_TARGET_LOCAL_NED (84) | in GUIDED only, frames LOCAL_NED (1) and BODY_NED (8): velocity with position and acceleration ignored, yaw unless ``YAW_IGNORE``; other masks are refused (ArduSub flies positions too; the plant does not) |
| guided timeout | a velocity older than 3 s (``GUIDED_POSVEL_TIMEOUT_MS``) becomes zero |
| LOCAL_POSITION_NED (32) out | x north, y east, z 0 (depth is not simulated), velocities; 4 Hz until an interval is set |
| ATTITUDE (30) out | yaw (rad, clockwise from north, (-pi, pi]), yaw rate; 4 Hz until set |

The vehicle is the simulator's: it surges along its heading and turns at its own rate, so a
setpoint becomes ``command(speed, yaw)``, the speed being the velocity's part along the yaw (a
holonomic sideways part is not flown). Not GUIDED, disarmed, or a stale setpoint: it hovers.

Faults for tests: ``silent`` (nothing sent: a heartbeat loss), ``operator_mode(name)`` (the pilot
switches mode, as from a joystick), ``disarm()``.
"""  # noqa: E501 (the tables)

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from controller_b1.drivers import VehicleState
from controller_b1.hardware import frames

MODES = {
    "STABILIZE": 0,
    "ACRO": 1,
    "ALT_HOLD": 2,
    "AUTO": 3,
    "GUIDED": 4,
    "CIRCLE": 7,
    "SURFACE": 9,
    "POSHOLD": 16,
    "MANUAL": 19,
}
GUIDED = MODES["GUIDED"]
GUIDED_TIMEOUT_S = 3.0
DEFAULT_STREAM_S = 0.25
VELOCITY_IGNORES = (
    mavlink.POSITION_TARGET_TYPEMASK_X_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_Y_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_Z_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_AX_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_AY_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_AZ_IGNORE
)
STREAMS = (mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED, mavlink.MAVLINK_MSG_ID_ATTITUDE)


class _Sink:
    """Where the MAVLink encoder writes: collected until the transport takes them."""

    def __init__(self) -> None:
        self.chunks: list[bytes] = []

    def write(self, data: bytes) -> None:
        self.chunks.append(bytes(data))


class ArduSubAutopilot:
    """The autopilot's state machine. ``vehicle``: the sim vehicle to command (``command``,
    ``hold``); ``state()``: its true state; ``clock()``: the plant's time in seconds."""

    def __init__(self, vehicle: Any, state: Callable[[], VehicleState], clock: Callable[[], float]):
        self.vehicle = vehicle
        self.state = state
        self.clock = clock
        self.sink = _Sink()
        self.mav = mavlink.MAVLink(self.sink, srcSystem=1, srcComponent=1)
        self.mav.robust_parsing = True
        self.mode = MODES["MANUAL"]
        self.armed = False
        self.setpoint: tuple[float, float, float | None] | None = None
        self.setpoint_s = -math.inf
        self.intervals_s = dict.fromkeys(STREAMS, DEFAULT_STREAM_S)
        self.next_s: dict[int, float] = dict.fromkeys((0, *STREAMS), 0.0)
        self.silent = False
        self.received: dict[str, int] = {}
        self.refused = 0
        self.setpoints = 0
        self.setpoint_walls: list[float] = []
        """When each SET_POSITION_TARGET_LOCAL_NED came (wall clock), in any mode."""
        self.mode_walls: list[tuple[float, str]] = []
        """When each HEARTBEAT went out (wall clock) with the mode it reported."""
        self.heartbeats_seen: set[tuple[int, int, int]] = set()

    # --- in -----------------------------------------------------------------------------------

    def receive(self, data: bytes) -> None:
        try:
            messages = self.mav.parse_buffer(data) or []
        except mavlink.MAVError:
            messages = []
        for message in messages:
            self.handle(message)

    def handle(self, m: Any) -> None:
        kind = m.get_type()
        self.received[kind] = self.received.get(kind, 0) + 1
        if kind == "HEARTBEAT":
            self.heartbeats_seen.add((m.get_srcSystem(), m.get_srcComponent(), m.type))
        elif kind == "COMMAND_LONG":
            self._command(m)
        elif kind == "SET_MODE":
            self._set_mode(int(m.custom_mode))
        elif kind == "SET_POSITION_TARGET_LOCAL_NED":
            self._setpoint(m)

    def _ack(self, command: int, result: int) -> None:
        self.mav.command_ack_send(command, result)

    def _set_mode(self, number: int) -> bool:
        if number not in MODES.values():
            return False
        if number != self.mode:
            self.setpoint = None  # ArduSub starts a mode from a standstill
        self.mode = number
        return True

    def _command(self, m: Any) -> None:
        c = m.command
        if c == mavlink.MAV_CMD_DO_SET_MODE:
            ok = self._set_mode(int(m.param2))
            self._ack(c, mavlink.MAV_RESULT_ACCEPTED if ok else mavlink.MAV_RESULT_DENIED)
        elif c == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            self.armed = m.param1 >= 0.5
            self._ack(c, mavlink.MAV_RESULT_ACCEPTED)
        elif c == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL:
            message_id, interval_us = int(m.param1), m.param2
            if message_id not in self.intervals_s:
                self._ack(c, mavlink.MAV_RESULT_DENIED)
                return
            if interval_us < 0:
                self.intervals_s[message_id] = math.inf
            else:
                self.intervals_s[message_id] = interval_us / 1e6 or DEFAULT_STREAM_S
            self._ack(c, mavlink.MAV_RESULT_ACCEPTED)
        else:
            self._ack(c, mavlink.MAV_RESULT_UNSUPPORTED)

    def _setpoint(self, m: Any) -> None:
        self.setpoint_walls.append(time.monotonic())
        if self.mode != GUIDED:
            return
        mask = m.type_mask
        velocity_only = (mask & VELOCITY_IGNORES) == VELOCITY_IGNORES and not (
            mask & mavlink.POSITION_TARGET_TYPEMASK_VX_IGNORE
        )
        if m.coordinate_frame not in (mavlink.MAV_FRAME_LOCAL_NED, mavlink.MAV_FRAME_BODY_NED):
            velocity_only = False
        if not velocity_only:
            self.refused += 1
            return
        vn, ve = m.vx, m.vy
        heading = self.state().heading_deg
        if m.coordinate_frame == mavlink.MAV_FRAME_BODY_NED:
            rad = math.radians(heading)
            vn, ve = (
                vn * math.cos(rad) - ve * math.sin(rad),
                vn * math.sin(rad) + ve * math.cos(rad),
            )
        yaw = None if mask & mavlink.POSITION_TARGET_TYPEMASK_YAW_IGNORE else float(m.yaw)
        self.setpoint = (vn, ve, yaw)
        self.setpoint_s = self.clock()
        self.setpoints += 1

    # --- the vehicle --------------------------------------------------------------------------

    def fly(self) -> None:
        """Command the sim vehicle from the present setpoint (called every plant step)."""
        now = self.clock()
        fresh = self.setpoint is not None and now - self.setpoint_s <= GUIDED_TIMEOUT_S
        if not (self.armed and self.mode == GUIDED and fresh):
            self.vehicle.hold()
            return
        assert self.setpoint is not None
        vn, ve, yaw = self.setpoint
        if yaw is None:
            if math.hypot(vn, ve) < 1e-6:
                self.vehicle.hold()
                return
            heading = frames.yaw_to_heading_deg(math.atan2(ve, vn))
        else:
            heading = frames.yaw_to_heading_deg(yaw)
        speed = max(0.0, frames.surge_mps(vn, ve, heading))
        self.vehicle.command(speed, heading)

    # --- out ----------------------------------------------------------------------------------

    def outgoing(self) -> bytes:
        """What is due now (HEARTBEAT, the streams, ACKs already queued), as bytes."""
        now = self.clock()
        if not self.silent:
            if now >= self.next_s[0]:
                self.next_s[0] = now + 1.0
                self._heartbeat()
            for message_id in STREAMS:
                if now >= self.next_s[message_id]:
                    self.next_s[message_id] = now + self.intervals_s[message_id]
                    self._stream(message_id, now)
        data = b"".join(self.sink.chunks)
        self.sink.chunks.clear()
        return b"" if self.silent else data

    def _heartbeat(self) -> None:
        base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if self.armed:
            base |= mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        status = mavlink.MAV_STATE_ACTIVE if self.armed else mavlink.MAV_STATE_STANDBY
        self.mode_walls.append((time.monotonic(), self.mode_name))
        self.mav.heartbeat_send(
            mavlink.MAV_TYPE_SUBMARINE,
            mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
            base,
            self.mode,
            status,
        )

    def _stream(self, message_id: int, now: float) -> None:
        s = self.state()
        boot_ms = int(now * 1000) & 0xFFFFFFFF
        if message_id == mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED:
            north, east = frames.local_to_ned(s.x_m, s.y_m)
            vn, ve = frames.velocity_ned(s.speed_mps, s.heading_deg)
            self.mav.local_position_ned_send(boot_ms, north, east, 0.0, vn, ve, 0.0)
        else:
            self.mav.attitude_send(
                boot_ms,
                0.0,
                0.0,
                frames.heading_to_yaw_rad(s.heading_deg),
                0.0,
                0.0,
                math.radians(s.yaw_rate_dps),
            )

    # --- faults -------------------------------------------------------------------------------

    def operator_mode(self, name: str) -> None:
        """The pilot switches mode; the HEARTBEAT saying so goes out at once (the plant's step)."""
        self._set_mode(MODES[name])
        self.next_s[0] = 0.0

    def disarm(self) -> None:
        self.armed = False

    @property
    def mode_name(self) -> str:
        return next(name for name, number in MODES.items() if number == self.mode)
