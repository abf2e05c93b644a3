"""B2 logs refused frames without flooding the journal; every one is still answered."""

from __future__ import annotations

import logging

import pytest

from avoider_b2.config import B2Config
from avoider_b2.service import B2Service
from protocol import Error, decode


def test_a_flood_of_bad_frames_logs_a_bounded_number_of_lines(
    caplog: pytest.LogCaptureFixture,
) -> None:
    """GIVEN 500 garbage frames within one second WHEN B2 serves them THEN all 500 get an
    ERROR, at most 20 are logged, and the next window says how many were left out."""
    service = B2Service(B2Config())
    with caplog.at_level(logging.WARNING, logger="auh-b2"):
        replies = [service.handle(b"x", [b"\xc1"], 0.5 + i * 1e-3, 0) for i in range(500)]
        assert all(isinstance(decode(r), Error) for r in replies if r is not None)
        assert sum(r is not None for r in replies) == 500
        assert len(caplog.records) == 20
        service.handle(b"x", [b"\xc1"], 2.0, 0)
    assert caplog.records[-2].getMessage() == "480 more refused frames not logged in the last 1 s"
    assert "bad_frame: frame: not msgpack" in caplog.records[-1].getMessage()
