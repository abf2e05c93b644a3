"""``python -m bench.load client ENDPOINT --index I --rate HZ --seconds S --start-at T``: one
load client's process, which ``auh-bench load`` spawns; it prints its cycles as one JSON object.
The run's own options belong to ``auh-bench load`` (:mod:`bench.cli`)."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from bench.load.client import client


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.load", description=__doc__)
    sub = parser.add_subparsers(dest="mode", required=True)
    one = sub.add_parser("client", help="(internal) one load client; prints its JSON")
    one.add_argument("endpoint")
    one.add_argument("--index", type=int, required=True)
    one.add_argument("--rate", type=float, required=True)
    one.add_argument("--seconds", type=float, required=True)
    one.add_argument("--start-at", type=float, required=True)
    args = parser.parse_args(argv)
    result: dict[str, Any] = client(
        args.endpoint, args.index, args.rate, args.seconds, args.start_at
    )
    json.dump(result, sys.stdout)
    sys.stdout.write("\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
