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
"""

from __future__ import annotations

import pytest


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
