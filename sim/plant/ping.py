"""A simulated Blue Robotics Ping1D: answers ping-protocol requests as the device does.

Framing, checksums and payload layouts are brping's own (``PingParser``, ``PingMessage``, with
the Ping1D's message table: brping 0.2's table of every device maps some Ping1D ids to other
devices' messages), so the bytes are the real protocol's. What it answers:

| request | answer |
|---|---|
| ``general_request`` (6) for any id below, or the id itself with an empty payload (the legacy form ``brping.Ping1D`` uses) | that message |
| ``device_information`` (4), ``protocol_version`` (5) | type 1 (echo sounder), revision 1, firmware 3.29.0; protocol 1.0.0 |
| ``firmware_version`` (1200), ``device_id`` (1201), ``voltage_5`` (1202), ``speed_of_sound`` (1203), ``range`` (1204), ``mode_auto`` (1205), ``ping_interval`` (1206), ``gain_setting`` (1207), ``transmit_duration`` (1208), ``general_info`` (1210), ``ping_enable`` (1215) | the present settings |
| ``distance_simple`` (1211), ``distance`` (1212) | a fresh measurement from the sim sonar |
| ``set_device_id`` (1000), ``set_range`` (1001), ``set_speed_of_sound`` (1002), ``set_mode_auto`` (1003), ``set_ping_interval`` (1004), ``set_gain_setting`` (1005), ``set_ping_enable`` (1006) | applied, then ``ack`` (1) |
| anything else (profile, continuous_start, bootloader, ...) | ``nack`` (2) naming it |

A measurement: the sim sonar's range (metres at the water's true sound speed) is reported as the
device would with its configured speed of sound (``distance = r * c_set / c_water``), in mm,
confidence 100 for an echo; no echo (or pinging disabled) is the noise floor, a distance at
the far end of the scan with confidence 10. A sim dropout gets no answer at all.

Faults for tests (attributes): ``silent`` (no answers), ``corrupt`` (every reply's checksum
broken), ``collapse`` (confidence 0 on every reading).
"""  # noqa: E501 (the tables)

from __future__ import annotations

from collections.abc import Callable

from brping import definitions as d
from brping.pingmessage import PingMessage, PingParser

PAYLOADS = {**d.payload_dict_common, **d.payload_dict_ping1d}
"""The Ping1D's messages (brping's merged table lets the S500's shadow ids 1002, 1200, 1203 to
1207, 1211 and 1213)."""
FIRMWARE = (3, 29, 0)
PROTOCOL = (1, 0, 0)
ECHO_CONFIDENCE = 100
FLOOR_CONFIDENCE = 10

_GETTERS = frozenset(
    {
        d.COMMON_DEVICE_INFORMATION,
        d.COMMON_PROTOCOL_VERSION,
        d.PING1D_FIRMWARE_VERSION,
        d.PING1D_DEVICE_ID,
        d.PING1D_VOLTAGE_5,
        d.PING1D_SPEED_OF_SOUND,
        d.PING1D_RANGE,
        d.PING1D_MODE_AUTO,
        d.PING1D_PING_INTERVAL,
        d.PING1D_GAIN_SETTING,
        d.PING1D_TRANSMIT_DURATION,
        d.PING1D_GENERAL_INFO,
        d.PING1D_DISTANCE_SIMPLE,
        d.PING1D_DISTANCE,
        d.PING1D_PING_ENABLE,
    }
)


class Ping1DDevice:
    """The device's protocol state. ``measure()``: the sim sonar's reading, ``(True, range_m)``
    (range None: no echo) or ``(False, None)`` for a dropout. ``water_sound_mps``: the true sound
    speed of the simulated water."""

    def __init__(
        self,
        measure: Callable[[], tuple[bool, float | None]],
        water_sound_mps: float = 1500.0,
        device_id: int = 1,
    ) -> None:
        self.measure = measure
        self.water_sound_mps = water_sound_mps
        self.device_id = device_id
        self.parser = PingParser(payload_dict=PAYLOADS)
        self.speed_of_sound_mms = 1_500_000
        self.scan_start_mm = 0
        self.scan_length_mm = 30_000
        self.mode_auto = 1
        self.ping_interval_ms = 100
        self.gain_setting = 0
        self.ping_enable = 1
        self.ping_number = 0
        self.distance_mm = 0
        self.confidence = 0
        self.silent = False
        self.corrupt = False
        self.collapse = False
        self.requests = 0

    def receive(self, data: bytes) -> list[bytes]:
        """Bytes from the host; returns the replies, each one framed message."""
        replies: list[bytes] = []
        for byte in data:
            if self.parser.parse_byte(byte) == PingParser.NEW_MESSAGE:
                replies += self.answer(self.parser.rx_msg)
        if self.silent:
            return []
        if self.corrupt:
            replies = [reply[:-1] + bytes([(reply[-1] + 1) & 0xFF]) for reply in replies]
        return replies

    def answer(self, request: PingMessage) -> list[bytes]:
        self.requests += 1
        mid = request.message_id
        source = request.src_device_id
        if mid == d.COMMON_GENERAL_REQUEST:
            return self._get(request.requested_id, source)
        if mid in _GETTERS and request.payload_length == 0:
            return self._get(mid, source)
        if self._set(mid, request):
            return [self._pack(d.COMMON_ACK, source, acked_id=mid)]
        return [self._nack(mid, source, "not emulated")]

    def _set(self, mid: int, m: PingMessage) -> bool:
        if mid == d.PING1D_SET_DEVICE_ID:
            self.device_id = m.device_id
        elif mid == d.PING1D_SET_RANGE:
            self.scan_start_mm, self.scan_length_mm = m.scan_start, max(1000, m.scan_length)
        elif mid == d.PING1D_SET_SPEED_OF_SOUND:
            self.speed_of_sound_mms = m.speed_of_sound
        elif mid == d.PING1D_SET_MODE_AUTO:
            self.mode_auto = m.mode_auto
        elif mid == d.PING1D_SET_PING_INTERVAL:
            self.ping_interval_ms = m.ping_interval
        elif mid == d.PING1D_SET_GAIN_SETTING:
            self.gain_setting = m.gain_setting
        elif mid == d.PING1D_SET_PING_ENABLE:
            self.ping_enable = m.ping_enabled
        else:
            return False
        return True

    def _get(self, mid: int, dst: int) -> list[bytes]:
        if mid in (d.PING1D_DISTANCE_SIMPLE, d.PING1D_DISTANCE) and not self._measure():
            return []
        fields = self._fields(mid)
        if fields is None:
            return [self._nack(mid, dst, "not emulated")]
        return [self._pack(mid, dst, **fields)]

    def _measure(self) -> bool:
        """A fresh reading; False for a dropout (no answer)."""
        got, range_m = self.measure() if self.ping_enable else (True, None)
        if not got:
            return False
        self.ping_number += 1
        if range_m is None:
            self.distance_mm = self.scan_start_mm + self.scan_length_mm
            self.confidence = FLOOR_CONFIDENCE
        else:
            scale = self.speed_of_sound_mms / 1000.0 / self.water_sound_mps
            self.distance_mm = round(range_m * 1000.0 * scale)
            self.confidence = ECHO_CONFIDENCE
        if self.collapse:
            self.confidence = 0
        return True

    def _fields(self, mid: int) -> dict[str, int] | None:
        major, minor, patch = FIRMWARE
        table: dict[int, dict[str, int]] = {
            d.COMMON_DEVICE_INFORMATION: {
                "device_type": 1,
                "device_revision": 1,
                "firmware_version_major": major,
                "firmware_version_minor": minor,
                "firmware_version_patch": patch,
                "reserved": 0,
            },
            d.COMMON_PROTOCOL_VERSION: dict(
                zip(("version_major", "version_minor", "version_patch"), PROTOCOL, strict=True),
                reserved=0,
            ),
            d.PING1D_FIRMWARE_VERSION: {
                "device_type": 1,
                "device_model": 1,
                "firmware_version_major": major,
                "firmware_version_minor": minor,
            },
            d.PING1D_DEVICE_ID: {"device_id": self.device_id},
            d.PING1D_VOLTAGE_5: {"voltage_5": 5000},
            d.PING1D_SPEED_OF_SOUND: {"speed_of_sound": self.speed_of_sound_mms},
            d.PING1D_RANGE: {"scan_start": self.scan_start_mm, "scan_length": self.scan_length_mm},
            d.PING1D_MODE_AUTO: {"mode_auto": self.mode_auto},
            d.PING1D_PING_INTERVAL: {"ping_interval": self.ping_interval_ms},
            d.PING1D_GAIN_SETTING: {"gain_setting": self.gain_setting},
            d.PING1D_TRANSMIT_DURATION: {"transmit_duration": 100},
            d.PING1D_PING_ENABLE: {"ping_enabled": self.ping_enable},
            d.PING1D_GENERAL_INFO: {
                "firmware_version_major": major,
                "firmware_version_minor": minor,
                "voltage_5": 5000,
                "ping_interval": self.ping_interval_ms,
                "gain_setting": self.gain_setting,
                "mode_auto": self.mode_auto,
            },
            d.PING1D_DISTANCE_SIMPLE: {"distance": self.distance_mm, "confidence": self.confidence},
            d.PING1D_DISTANCE: {
                "distance": self.distance_mm,
                "confidence": self.confidence,
                "transmit_duration": 100,
                "ping_number": self.ping_number,
                "scan_start": self.scan_start_mm,
                "scan_length": self.scan_length_mm,
                "gain_setting": self.gain_setting,
            },
        }
        return table.get(mid)

    def _pack(self, mid: int, dst: int, **fields: int) -> bytes:
        message = PingMessage(mid, payload_dict=PAYLOADS)
        for name, value in fields.items():
            setattr(message, name, value)
        message.src_device_id = self.device_id
        message.dst_device_id = dst
        return bytes(message.pack_msg_data())

    def _nack(self, mid: int, dst: int, why: str) -> bytes:
        message = PingMessage(d.COMMON_NACK, payload_dict=PAYLOADS)
        message.nacked_id = mid
        message.nack_message = why.encode("ascii")
        message.src_device_id = self.device_id
        message.dst_device_id = dst
        return bytes(message.pack_msg_data())
