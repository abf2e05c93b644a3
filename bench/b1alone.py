"""B1 on its own: its modules imported, connected to a real B2 and looping, without the sim.

``python -m bench.b1alone ENDPOINT [--seconds S] [--period P]`` imports every module the
B1 process loads in flight (through :mod:`controller_b1.main`), opens the session with B1's link
client and sends the benchmark's RANGES + DECIDE once per control period, taking each HEADING.
It prints one JSON line: the cycles, the answers, the CPU time of the loop (every thread of the
process), and which heavy modules ended up loaded. The
parent reads the peak RSS from ``os.wait4``: this is the footprint B1 has on its board.

Nothing here may import numpy or the simulator (they are not on B1's board); the JSON says so.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import controller_b1.main  # noqa: F401 - the point is to load what auh-b1 loads
from bench.payload import (
    MAX_RANGE_M,
    SPEED_MPS,
    TARGET_AHEAD_M,
    WALL_AHEAD_M,
    hello_params,
    wall_ranges_m,
)
from controller_b1.link import B2Link
from protocol import Heading

HEAVY_MODULES = ("numpy", "numba", "matplotlib", "psutil", "sim.world", "sim.backend")


def loop(endpoint: str, seconds: float, period_s: float) -> dict[str, object]:
    """HELLO until WELCOME, then RANGES + DECIDE every ``period_s`` for ``seconds``."""
    bearings = [float(b) for b in range(360)]
    ranges = wall_ranges_m(bearings, WALL_AHEAD_M, MAX_RANGE_M)
    link = B2Link(
        endpoint,
        hello_params("auh-bench-b1-alone"),
    )
    cycles = answered = 0
    loop_cpu_s = 0.0
    try:
        link.hello()
        give_up = time.monotonic() + 30.0
        while not link.welcomed:
            if time.monotonic() > give_up:
                raise ConnectionError(f"B2 at {endpoint} sent no WELCOME")
            link.receive(0.1)
        start = time.monotonic()
        cpu_start_s = time.process_time()
        while time.monotonic() - start < seconds:
            tick = time.monotonic()
            link.ranges(0.0, 0.0, 0.0, MAX_RANGE_M, bearings, ranges)
            seq, _ = link.decide(0.0, 0.0, 0.0, (0.0, TARGET_AHEAD_M), SPEED_MPS)
            cycles += 1
            deadline = tick + period_s
            while (left := deadline - time.monotonic()) > 0:
                if any(isinstance(m, Heading) and m.answers == seq for m in link.receive(left)):
                    answered += 1
                    break
            time.sleep(max(0.0, deadline - time.monotonic()))
        loop_cpu_s = time.process_time() - cpu_start_s
    finally:
        link.close()
    return {
        "cycles": cycles,
        "answered": answered,
        # Every thread of the process (the link's I/O thread too), the loop only.
        "loop_cpu_s": loop_cpu_s,
        "heavy_modules_loaded": sorted(m for m in HEAVY_MODULES if m in sys.modules),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.b1alone", description=__doc__)
    parser.add_argument("endpoint")
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--period", type=float, default=0.1, help="B1's control period, s")
    args = parser.parse_args(argv)
    json.dump(loop(args.endpoint, args.seconds, args.period), sys.stdout)
    sys.stdout.write("\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
