"""``python -m sim.campaign ...``: the same as ``auh-sil campaign ...``, flying with sim.sil.

This module may import sim.sil (nothing imports it); the package itself must not, since sim.sil
imports the package for its subcommand.
"""

from __future__ import annotations

import sys

from sim.campaign.cli import main
from sim.campaign.plan import Runner
from sim.sil import RunOptions, run_mission

raise SystemExit(main(["campaign", *sys.argv[1:]], Runner(RunOptions, run_mission)))
