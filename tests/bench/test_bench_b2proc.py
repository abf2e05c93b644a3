"""bench.b2proc: the endpoint a loopback B2 bound, read from its READY line."""

from __future__ import annotations

from bench.b2proc import endpoint_of


def test_the_endpoint_is_the_word_after_ready_bind() -> None:
    """GIVEN B2's READY line with more fields after the endpoint WHEN read THEN the endpoint
    alone comes back."""
    line = "auh-b2 INFO READY bind=tcp://127.0.0.1:40123 security=plaintext"
    assert endpoint_of(line) == "tcp://127.0.0.1:40123"
