"""``python -m sim.campaign ...``: ``auh-sil campaign ...`` before it is wired into auh-sil."""

from __future__ import annotations

import sys

from sim.campaign.cli import main

raise SystemExit(main(["campaign", *sys.argv[1:]]))
