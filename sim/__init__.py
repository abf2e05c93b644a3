"""The simulator: the simulated world, sonar and vehicle (a B1 backend), scenarios, the SIL
orchestrator, metrics, report and plots. Host only, except that B1 imports it when told to fly
the simulator.

``sim.load_scenario(name_or_path)`` loads a scenario (see :mod:`sim.scenario`); it is imported on
first use, so ``import sim`` stays cheap for the tools that do not need it.
"""

from __future__ import annotations

from typing import Any

__all__ = ["load_scenario"]


def __getattr__(name: str) -> Any:
    if name == "load_scenario":
        from sim.scenario import load_scenario

        return load_scenario
    raise AttributeError(f"module 'sim' has no attribute {name!r}")
