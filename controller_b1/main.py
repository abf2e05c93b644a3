"""``auh-b1``: the B1 controller process."""

from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    print("auh-b1: the B1 controller loop is not built yet", file=sys.stderr)
    return 2
