"""``auh-bench``: the benchmarks."""

from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    print("auh-bench: the benchmarks: not built yet", file=sys.stderr)
    return 2
