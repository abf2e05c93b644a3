"""Wire messages of protocol v4 between B1 (controller) and B2 (avoider).

Conventions, the same on the wire, in the cores and in files:

* World frame: x east, y north, metres; the survey area's origin is its south-west corner.
* Headings and bearings: degrees clockwise from north, in [0, 360).
* ``stamp_ns``: the sender's ``time.monotonic_ns()``; only differences on one host mean anything.
* ``seq``: uint32 per sender, wrapping; a reply names the ``seq`` it answers in ``answers``.
* Ranges: metres, little-endian float32 on the wire. The values follow MAVLink
  OBSTACLE_DISTANCE where the two overlap, in our unit: ``0`` means touching,
  ``max_range_m + 1`` means no echo within the maximum range (:func:`no_echo_m`), and ``65535``
  (0xFFFF) means unknown (:data:`UNKNOWN_RANGE_M`). "No echo" is never encoded as 0.

Every message is a frozen dataclass; :mod:`protocol.codec` turns them into one msgpack map per
ZeroMQ frame and back, validating every field.

Version 4 adds one optional field to version 3, and version 3 two to version 2 (which added the
geofence to version 1). Neither changes anything else, so v2 and v3 frames are still read (and
answered in their own version):

* DECIDE may carry ``safety_distance_m`` (v4): the safety distance d_s for this decision alone,
  at most the session's (HELLO's). B1 lowers it on a leg its map shows threading a passage only
  a little wider than 2 r_rs, which VFH+ at the session's d_s cannot fly (B2 answers ERROR
  ``refused`` to a value above the session's).

Version 3:

* RANGES may give evenly spaced bearings as ``bearing_start_deg`` and ``bearing_step_deg``
  instead of the ``bearings_deg`` array (one ping, or a fan of pings 1 deg apart, is then two
  numbers instead of 4 bytes a ping, and nothing per ping to check);
* HELLO may carry ``beam_width_deg``, the sounder's full beam width (0, or absent: one exact
  ray), with which B2 spreads an echo over the beam's arc.
"""

from __future__ import annotations

import array
from collections.abc import Iterable
from dataclasses import dataclass

PROTOCOL_VERSION = 4
"""The version this side sends (and, for a reply, the version of the request it answers)."""
SUPPORTED_VERSIONS = (2, 3, 4)
"""The versions this side reads."""
MAX_FRAME_BYTES = 64 * 1024
SEQ_MODULO = 2**32

UNKNOWN_RANGE_M = 65535.0
"""Range value for "unknown / not measured" (MAVLink's UINT16_MAX). B2 skips such pings."""

MODES = ("free", "avoiding", "blocked")
"""HEADING modes: ``free`` the target bearing itself is safe; ``avoiding`` VFH+ picked another
safe heading; ``blocked`` no sector is free, there is no heading and B1 must hover and sweep."""


def no_echo_m(max_range_m: float) -> float:
    """The range value meaning "no echo within ``max_range_m``" (MAVLink's max_distance + 1)."""
    return float(max_range_m) + 1.0


def float32_array(values: Iterable[float] = ()) -> array.array:
    """A float32 ``array.array`` (the in-memory form of a wire range/bearing array)."""
    return array.array("f", values)


@dataclass(frozen=True)
class Hello:
    """B1 -> B2: open (or reopen) a session. B2 answers WELCOME, or ERROR saying why it refuses.

    B2 starts a fresh certainty grid and VFH+ state for the sender on every HELLO.

    The geofence (protocol v2, optional): ``fence_m`` holds polygons as float32 x, y pairs in
    world metres, the survey area first and then the no-go zones; ``fence_margin_m`` grows the
    area into the fence the vehicle's centre must stay inside. Sent with every HELLO, so a
    restarted B2 has it again with the new session. Both or neither.
    """

    seq: int
    stamp_ns: int
    client: str
    vehicle_radius_m: float
    safety_distance_m: float
    sonar_max_range_m: float
    sectors: int
    max_yaw_rate_dps: float
    fence_margin_m: float | None = None
    fence_m: tuple[array.array, ...] | None = None
    beam_width_deg: float = 0.0
    """The sounder's full beam width (v3): an echo lies somewhere on the beam's arc at its range.
    0 is one exact ray, the paper's model."""


@dataclass(frozen=True)
class Welcome:
    """B2 -> B1: the handshake answer, with the VFH+ parameters B2 will use for this session."""

    seq: int
    stamp_ns: int
    answers: int
    params: dict[str, float]


@dataclass(frozen=True)
class Ranges:
    """B1 -> B2: pings taken at one vehicle pose, to fuse into the certainty grid. No reply.

    ``ranges_m[i]`` is the range of ping i (see the module docstring for "no echo" and
    "unknown"), a float32 array. Its world bearing is ``bearings_deg[i]``, a float32 array of the
    same length; or, when ``bearing_start_deg`` is set (v3, with ``bearings_deg`` empty),
    ``bearing_start_deg + i * bearing_step_deg`` wrapped into [0, 360) (:func:`bearing_at`).
    """

    seq: int
    stamp_ns: int
    x_m: float
    y_m: float
    heading_deg: float
    max_range_m: float
    bearings_deg: array.array
    ranges_m: array.array
    bearing_start_deg: float | None = None
    bearing_step_deg: float | None = None

    @property
    def fan(self) -> bool:
        """Whether the bearings are given as a start and a step (v3) rather than an array."""
        return self.bearing_start_deg is not None


def bearing_at(start_deg: float, step_deg: float, index: int) -> float:
    """Bearing ``index`` of a fan that starts at ``start_deg`` and steps ``step_deg``, in
    [0, 360): how RANGES' ``bearing_start_deg`` and ``bearing_step_deg`` are read."""
    value = (start_deg + index * step_deg) % 360.0
    return 0.0 if value >= 360.0 else value


def ranges_bearings(ranges: Ranges) -> array.array:
    """The bearings of every ping of ``ranges`` as a float32 array, whichever form it has."""
    if ranges.bearing_start_deg is None:
        return ranges.bearings_deg
    step = ranges.bearing_step_deg or 0.0
    start = ranges.bearing_start_deg
    return float32_array(bearing_at(start, step, i) for i in range(len(ranges.ranges_m)))


@dataclass(frozen=True)
class Decide:
    """B1 -> B2: ask for a safe desired heading towards the target waypoint from this pose.

    ``histograms`` asks B2 to add the stage outputs to the HEADING (for plots and logs).
    ``safety_distance_m`` (v4), when set, is d_s for this decision instead of the session's;
    it may only lower it (module docstring).
    """

    seq: int
    stamp_ns: int
    x_m: float
    y_m: float
    heading_deg: float
    target_x_m: float
    target_y_m: float
    speed_mps: float
    histograms: bool = False
    safety_distance_m: float | None = None


@dataclass(frozen=True)
class Heading:
    """B2 -> B1: the answer to the DECIDE whose seq is ``answers``.

    ``heading_deg`` is None exactly when ``mode == "blocked"``. ``compute_us`` is B2's kernel time
    for this decision. ``primary`` (float32 per sector), ``binary`` and ``masked`` (one byte per
    sector, 1 = blocked) are present only when the DECIDE asked for histograms.
    """

    seq: int
    stamp_ns: int
    answers: int
    heading_deg: float | None
    mode: str
    compute_us: float
    primary: array.array | None = None
    binary: bytes | None = None
    masked: bytes | None = None


@dataclass(frozen=True)
class Heartbeat:
    """Either way: I am alive. Carries nothing else."""

    seq: int
    stamp_ns: int


@dataclass(frozen=True)
class Error:
    """Either way: a request was refused. ``answers`` is the refused frame's seq when it could be
    read, else None. ``code`` is one of :data:`ERROR_CODES`; ``message`` is for humans."""

    seq: int
    stamp_ns: int
    answers: int | None
    code: str
    message: str


ERROR_CODES = (
    "bad_frame",  # not a protocol frame: not msgpack, too large, wrong field types or values
    "bad_version",  # a protocol version this side does not speak
    "no_session",  # RANGES/DECIDE before a successful HELLO
    "refused",  # HELLO (or DECIDE) with parameters B2 will not work with
    "unexpected",  # a well-formed message this side does not take (e.g. HEADING sent to B2)
    "internal",  # a fault inside B2 while serving a valid request; B2 keeps serving
)

Message = Hello | Welcome | Ranges | Decide | Heading | Heartbeat | Error

TYPE_NAMES: dict[type, str] = {
    Hello: "HELLO",
    Welcome: "WELCOME",
    Ranges: "RANGES",
    Decide: "DECIDE",
    Heading: "HEADING",
    Heartbeat: "HEARTBEAT",
    Error: "ERROR",
}
