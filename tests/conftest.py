"""How the suite shares the cores: ``make test`` runs it in two passes under pytest-xdist with
``--dist loadgroup``, and this hook decides which tests must stay on one worker.

A test file's tests share its module fixtures (a B2 process, an emulated userland, a staged
wheel), so by default a file is one group: splitting it would pay for those fixtures on each
worker. Every test that looks at a shared SIL flight (the ``flights`` fixture of
tests/scenarios) is in one group, so that each built-in scenario is still flown once. A test
that names its own ``xdist_group`` keeps it: a campaign-subset family, which spreads a file
whose tests share nothing, and the emulated ARMv7 flight.

The second pass runs the ``wallclock`` tests, whose outcome rests on deadlines, stall limits and
real-time plants. They are one group, so they run one after another on one worker and never
beside each other. The ARMv7 hardware flight is their one exception: it keeps a real-time plant
and needs one whole core for the emulated B1, so it runs on the other worker, beside them.

Without xdist the groups are inert markers.

Every test must leave the stop signals' handlers as it found them: a worker process runs many
tests, and a handler left behind by one (a B1 loop or a B2 service run in-process) would swallow
the Ctrl-C of a later test that checks what Ctrl-C does.
"""

from __future__ import annotations

import signal
from collections.abc import Iterator

import pytest

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


@pytest.fixture(autouse=True)
def _stop_signal_handlers_kept() -> Iterator[None]:
    before = {signum: signal.getsignal(signum) for signum in STOP_SIGNALS}
    yield
    changed = []
    for signum, handler in before.items():
        now = signal.getsignal(signum)
        if now is not handler:
            changed.append(f"{signal.Signals(signum).name}: {handler!r} -> {now!r}")
            signal.signal(signum, handler)
    assert not changed, "the test left stop-signal handlers changed: " + "; ".join(changed)


@pytest.fixture
def terminal_sigint() -> Iterator[None]:
    """SIGINT handled as in a program started from a terminal, for the test's run (and so at
    its default in any child started meanwhile). A test process started in the background by a
    shell without job control inherits SIGINT ignored, Python then leaves it ignored, and so
    does every child across exec: a Ctrl-C the test sends would never arrive."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    # tryfirst: xdist reads the markers in its own hook of the same name, after this one.
    for item in items:
        if item.get_closest_marker("xdist_group") is not None:
            continue
        fixtures = getattr(item, "fixturenames", ())
        if item.get_closest_marker("wallclock") is not None:
            group = "wallclock"
        elif "flights" in fixtures:
            group = "sil-flights"
        else:
            group = item.nodeid.split("::", 1)[0]
        item.add_marker(pytest.mark.xdist_group(group))
