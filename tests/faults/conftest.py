"""Fixtures of the fault tests: one real auh-b2 per module."""

from __future__ import annotations

import sys
from collections.abc import Iterator

import pytest
from faultrun import start_and_wait


@pytest.fixture(scope="module")
def b2_endpoint(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    child, match = start_and_wait(
        [sys.executable, "-m", "avoider_b2", "--bind", "tcp://127.0.0.1:0", "--plaintext"],
        r"READY bind=(\S+)",
        tmp_path_factory.mktemp("b2") / "b2.log",
    )
    try:
        yield match.group(1)
    finally:
        child.stop()
