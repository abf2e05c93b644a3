"""Random worlds: scenario families for campaigns (``auh-sil worlds``).

``sim.worlds.generate(family, seed, **overrides)`` returns a :class:`sim.scenario.Scenario`,
the same for the same ``(family, seed)`` on every machine (:mod:`.draw`), that
``sim.scenario.dumps_scenario`` writes as a scenario file. :data:`FAMILIES` names the families
and :data:`DESCRIPTIONS` says in a line what each draws; each family is a module with its knobs
(``Knobs``, a checked dataclass) and its rules: :mod:`.clutter`, :mod:`.corners`, :mod:`.walls`,
:mod:`.traps`, :mod:`.gaps`, :mod:`.edges`, :mod:`.waypoints`, :mod:`.shapes` and :mod:`.mixed`.

Every world passes :func:`validate`. Shared parts: the builder, the size distribution and the
vehicle's numbers (:mod:`.base`), shapes and spatial tests (:mod:`.shapes_geo`), the command
(:mod:`.cli`) and its picture (:mod:`.plot`).
"""

from __future__ import annotations

from sim.worlds.generate import MODULES, generate, knobs_of
from sim.worlds.validate import FAMILY_NAMES, WorldError, validate

FAMILIES: tuple[str, ...] = FAMILY_NAMES
"""The family names, in the issue's order."""
DESCRIPTIONS: dict[str, str] = {name: MODULES[name].DESCRIPTION for name in FAMILIES}
"""One line per family: what its worlds hold."""

__all__ = ["DESCRIPTIONS", "FAMILIES", "WorldError", "generate", "knobs_of", "validate"]
