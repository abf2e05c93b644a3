"""``python -m sim.plant SCENARIO|FILE.toml [--mavlink tcp:HOST:PORT] [--ping udp:HOST:PORT]
[--pty PATH] [--profile NAME] [--seed N] [--speedup N] [--out DIR]``

Starts the plant (:mod:`sim.plant.plant`) and prints ``READY mavlink=... ping=...`` once both
endpoints listen (port 0 picks a free one, and READY names it). SIGTERM or SIGINT stops it and
writes the truth records into ``--out``. ``--speedup N`` runs the simulation N times faster than
real time; B1's hardware backend follows (it keeps the autopilot's clock).
"""

from __future__ import annotations

import argparse
import signal
import sys
from types import FrameType

from sim.backend import make_backend
from sim.plant.plant import Plant


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="python -m sim.plant", description=__doc__.split("\n\n")[1]
    )
    parser.add_argument("scenario", help="a built-in scenario name or a scenario file")
    parser.add_argument(
        "--mavlink", default="tcp:127.0.0.1:5760", help="the autopilot's TCP server"
    )
    parser.add_argument("--ping", default="udp:127.0.0.1:9090", help="the Ping1D's UDP socket")
    parser.add_argument("--pty", help="also serve the Ping1D on a pty, symlinked here")
    parser.add_argument("--profile", help="sim profile (ideal, realistic)")
    parser.add_argument("--seed", type=int, help="the simulator's seed")
    parser.add_argument("--out", help="where the truth records go at the end")
    parser.add_argument(
        "--speedup", type=float, default=1.0, help="simulated seconds per wall second (default 1)"
    )
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    try:
        backend = make_backend(
            args.scenario, seed=args.seed, out_dir=args.out, profile=args.profile
        )
        plant = Plant(backend, args.mavlink, args.ping, args.pty, args.speedup)
    except (ValueError, OSError) as exc:
        print(f"sim.plant: {exc}", file=sys.stderr)
        return 2

    def on_signal(signum: int, frame: FrameType | None) -> None:
        plant.stop()

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    print(plant.ready_line(), flush=True)
    try:
        plant.run()
    finally:
        plant.close()
    print(f"stopped t_s={backend.now_s():.1f} collisions={backend.collisions}", flush=True)
    return 0
