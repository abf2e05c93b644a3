"""``auh-sil``: the software-in-the-loop orchestrator."""

from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    print("auh-sil: the software-in-the-loop orchestrator: not built yet", file=sys.stderr)
    return 2
