"""``generate(family, seed, **overrides)``: one random world as a :class:`sim.scenario.Scenario`.

The family's module draws the world into a :class:`~sim.worlds.base.WorldBuilder` from the
stream of ``(family, seed)``; the builder's TOML-shaped table goes through
:func:`sim.scenario.scenario_from_table`, so every check of the scenario loader applies, and
then :func:`sim.worlds.validate.validate`.
"""

from __future__ import annotations

from types import ModuleType
from typing import Any

from protocol.tomlconf import ConfigError, build
from sim.scenario import Scenario, scenario_from_table
from sim.worlds import mixed
from sim.worlds.base import AreaKnobs
from sim.worlds.catalog import BASE
from sim.worlds.draw import Draw
from sim.worlds.validate import FAMILY_NAMES, validate

MODULES: dict[str, ModuleType] = {**BASE, "mixed": mixed}
"""Every family's module, by name."""


def family_module(family: str) -> ModuleType:
    """The module of ``family``, or a ConfigError naming it and the known ones."""
    try:
        return MODULES[family]
    except KeyError:
        raise ConfigError(
            f"worlds: {family!r}: unknown family (known: {', '.join(FAMILY_NAMES)})"
        ) from None


def knobs_of(family: str, overrides: dict[str, Any]) -> AreaKnobs:
    """The family's knobs with ``overrides`` applied, checked (an unknown knob or a value out
    of range is a ConfigError naming it)."""
    knobs: AreaKnobs = build(family_module(family).Knobs, overrides, f"worlds {family}")
    return knobs


def world_name(family: str, seed: int, drawn: str) -> str:
    """``FAMILY-SEED``, or ``mixed-SEED-DRAWN`` for a ``mixed`` world."""
    return f"{family}-{seed}" if drawn == family else f"{family}-{seed}-{drawn}"


def generate(family: str, seed: int, **overrides: Any) -> Scenario:
    """The world ``seed`` of ``family``: the same for the same arguments on any machine.

    ``overrides`` set the family's knobs (see each family's ``Knobs``). Raises ConfigError for
    an unknown family or knob, or a bad value.
    """
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError(f"worlds {family}: seed: must be an integer >= 0, got {seed!r}")
    knobs = knobs_of(family, overrides)
    builder = family_module(family).make(Draw(family, seed), knobs)
    name = world_name(family, seed, builder.family)
    scenario = scenario_from_table(builder.table(name, seed), f"worlds {family} seed {seed}")
    validate(scenario, family)
    return scenario
