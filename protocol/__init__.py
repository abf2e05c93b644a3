"""The B1-B2 wire contract, protocol v4 (v3 and v2 are still read): typed messages, validated
msgpack frames, ZeroMQ sockets.

Pure standard library plus ``msgpack`` and ``pyzmq``: both boards import it, and B1 (ARMv7,
Debian armhf) has nothing else. See :mod:`protocol.messages` for the conventions.
"""

from protocol.codec import ProtocolError, decode, decode_versioned, encode
from protocol.fields import float32_value
from protocol.messages import (
    ERROR_CODES,
    MAX_FRAME_BYTES,
    MODES,
    PROTOCOL_VERSION,
    SEQ_MODULO,
    SUPPORTED_VERSIONS,
    TYPE_NAMES,
    UNKNOWN_RANGE_M,
    Decide,
    Error,
    Heading,
    Heartbeat,
    Hello,
    Message,
    Ranges,
    Welcome,
    bearing_at,
    float32_array,
    no_echo_m,
    ranges_bearings,
)

__all__ = [
    "ERROR_CODES",
    "MAX_FRAME_BYTES",
    "MODES",
    "PROTOCOL_VERSION",
    "SEQ_MODULO",
    "SUPPORTED_VERSIONS",
    "TYPE_NAMES",
    "UNKNOWN_RANGE_M",
    "Decide",
    "Error",
    "Heading",
    "Heartbeat",
    "Hello",
    "Message",
    "ProtocolError",
    "Ranges",
    "Welcome",
    "bearing_at",
    "decode",
    "decode_versioned",
    "encode",
    "float32_array",
    "float32_value",
    "no_echo_m",
    "ranges_bearings",
]
