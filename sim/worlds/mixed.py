"""``mixed``: each world drawn from one of the other families, with that family's defaults.

The family is the stream's first draw, so ``mixed`` seed N is a world of the drawn family built
from the rest of the same stream; the scenario's name says which (``mixed-N-traps``).
"""

from __future__ import annotations

from dataclasses import dataclass

from protocol.tomlconf import build, field
from sim.worlds.base import AreaKnobs, Rules, WorldBuilder
from sim.worlds.catalog import BASE
from sim.worlds.draw import Draw

DESCRIPTION = "each world drawn from one of the other families"
RULES = Rules(edge="across", overlap=True)
"""The loosest rules: :func:`sim.worlds.validate` holds a ``mixed`` world to its drawn family's."""


@dataclass(frozen=True)
class Knobs(AreaKnobs):
    """The ``mixed`` family's knobs (the area's size is handed to the drawn family)."""

    families: tuple[str, ...] = field(tuple(BASE))
    """The families to draw from, each equally likely; default: all the others."""

    def __post_init__(self) -> None:
        if not self.families:
            raise ValueError("families: give at least one")
        for name in self.families:
            if name not in BASE:
                known = ", ".join(BASE)
                raise ValueError(f"families: unknown family {name!r} (known: {known})")


def make(draw: Draw, knobs: Knobs) -> WorldBuilder:
    """A world of a family drawn from ``knobs.families``."""
    module = BASE[draw.pick(knobs.families)]
    size = {k: v for k, v in (("width_m", knobs.width_m), ("height_m", knobs.height_m)) if v}
    builder: WorldBuilder = module.make(draw, build(module.Knobs, size, "worlds mixed"))
    return builder
