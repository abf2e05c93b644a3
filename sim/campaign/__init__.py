"""``auh-sil campaign``: many SIL missions over built-in scenarios, scenario files or random
worlds, on a local process pool or a ``dask.distributed`` cluster, resumable, with one CSV row
per mission, a summary and the pictures of the worst missions.

The stages, one module each: the mission list from the command line (:mod:`.plan`), one mission
flown and scored into a row (:mod:`.mission`), the executors that fly them (:mod:`.executors`),
result files, ``campaign.json`` and ``campaign.csv`` (:mod:`.results`), the pure statistics
(:mod:`.stats`), the progress line (:mod:`.progress`), the pictures (:mod:`.plots`) and the
command line (:mod:`.cli`).
"""

from __future__ import annotations

from sim.campaign.cli import add_parser, run
from sim.campaign.plan import Runner

__all__ = ["Runner", "add_parser", "run"]
