"""After every full SIL run, no auh-b1 or auh-b2 process of that run is left."""

from __future__ import annotations

from collections.abc import Callable

import pytest
from silrun import SilRun, leftovers

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("scenario", ["open", "paper-p2p", "paper-case1", "paper-case2"])
def test_a_finished_run_leaves_no_process(flights: Callable[..., SilRun], scenario: str) -> None:
    """GIVEN a finished run (whether or not its mission went well) WHEN the process table is
    searched THEN neither the B1 nor the B2 it started runs any more, and no process names its
    telemetry directory or its endpoint."""
    run = flights(scenario)
    b1, b2 = run.pids("b1"), run.pids("b2")
    assert len(b1) == 1 and len(b2) >= 1, run.stderr
    assert leftovers(run.out_dir, run.endpoint, b1 + b2) == []
