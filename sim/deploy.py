"""``auh-deploy``: the deploy tool."""

from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    print("auh-deploy: the deploy tool: not built yet", file=sys.stderr)
    return 2
