"""bench.fuzz.malicious: the malicious sizes, each under libzmq's limit and refused by decode."""

from __future__ import annotations

import pytest

from bench.fuzz import malicious
from protocol import MAX_FRAME_BYTES, ProtocolError, decode


def test_every_malicious_frame_fits_under_libzmq_and_is_refused_as_bad_frame() -> None:
    """GIVEN the malicious frames
    WHEN each is decoded
    THEN the names are unique, every frame is under libzmq's 1 MiB (so it reaches B2), the
    over-64k ones are over the frame limit, and decode refuses each with bad_frame."""
    frames = malicious.malicious_frames()
    names = [name for name, _ in frames]
    assert len(set(names)) == len(names) == 12
    for name, frame in frames:
        assert len(frame) <= malicious.LIBZMQ_MAX_MSG_BYTES, name
        with pytest.raises(ProtocolError) as refused:
            decode(frame)
        assert refused.value.code == "bad_frame", name
    sizes = dict(frames)
    assert len(sizes["over_64k"]) == MAX_FRAME_BYTES + 1
    assert len(sizes["over_64k_valid_prefix"]) > MAX_FRAME_BYTES
    assert sizes["str32_4g"][:5] == b"\xdb\xff\xff\xff\xff"
