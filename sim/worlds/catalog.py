"""The families that build a world themselves, by name, in the issue's order (``mixed``, which
draws from these, is :mod:`sim.worlds.mixed`)."""

from __future__ import annotations

from types import ModuleType

from sim.worlds import clutter, corners, edges, gaps, shapes, traps, walls, waypoints

BASE: dict[str, ModuleType] = {
    "clutter": clutter,
    "corners": corners,
    "walls": walls,
    "traps": traps,
    "gaps": gaps,
    "edges": edges,
    "waypoints": waypoints,
    "shapes": shapes,
}
"""Each family's module: ``DESCRIPTION``, ``RULES``, ``Knobs`` and ``make(draw, knobs)``."""
