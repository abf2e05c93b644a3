"""``python -m bench.fuzz good ENDPOINT [--rate HZ] [--seconds S]``: the good client's process,
which ``auh-bench fuzz`` spawns beside the campaign; it prints its cycles as one JSON object.
The campaign's own options belong to ``auh-bench fuzz`` (:mod:`bench.cli`)."""

from __future__ import annotations

import argparse
import json
import sys

from bench.fuzz.good import good_client


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.fuzz", description=__doc__)
    sub = parser.add_subparsers(dest="mode", required=True)
    good = sub.add_parser("good", help="(internal) the well-behaved client")
    good.add_argument("endpoint")
    good.add_argument("--rate", type=float, default=100.0)
    good.add_argument("--seconds", type=float)
    args = parser.parse_args(argv)
    json.dump(good_client(args.endpoint, args.rate, args.seconds), sys.stdout)
    sys.stdout.write("\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
