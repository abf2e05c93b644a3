"""``auh-b2``: the B2 avoider service."""

from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    print("auh-b2: the B2 avoider service is not built yet", file=sys.stderr)
    return 2
