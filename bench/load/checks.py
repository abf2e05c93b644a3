"""What each load client's answers are checked against (pure but for the in-process reference):
the side every heading must turn to, and the headings one B2 session alone gives its frames."""

from __future__ import annotations

from typing import Any

from bench import stats
from bench.load.world import obstacle, turns_right, world
from controller_b1.geo import signed_diff_deg
from protocol import Heading, decode, encode

REFERENCE_CYCLES = 40
"""Cycles the in-process reference serves; the answer must be steady over its last quarter, and
every later cycle of a client must give that steady answer."""
SAME_HEADING_DEG = 1e-6
"""Two headings this close (across north too) are the same answer."""


def reference_headings(index: int, cycles: int = REFERENCE_CYCLES) -> list[float | None]:
    """The headings (degrees, None when blocked) that one B2 session alone gives client
    ``index`` over ``cycles`` RANGES + DECIDE cycles after its HELLO, served in-process."""
    from avoider_b2.config import B2Config
    from avoider_b2.service import LOG, B2Service

    quiet = LOG.level
    LOG.setLevel("WARNING")
    try:
        service = B2Service(B2Config())
        w = world(index)
        service.handle(b"ref", [encode(w.hello(1))], 0.0, 0)
        out: list[float | None] = []
        for cycle in range(cycles):
            service.handle(b"ref", [encode(w.ranges(2 + 2 * cycle))], 0.0, 0)
            reply = service.handle(b"ref", [encode(w.decide(3 + 2 * cycle))], 0.0, 0)
            assert reply is not None
            heading = decode(reply)
            if not isinstance(heading, Heading):
                raise RuntimeError(f"reference B2 answered {heading}")
            out.append(heading.heading_deg)
    finally:
        LOG.setLevel(quiet)
    return out


def wrong_side(heading_deg: float | None, right: bool) -> bool:
    """True when ``heading_deg`` does not turn the way it must from the track (north): right,
    a clockwise turn in (0, 180); left, an anticlockwise one. A blocked answer (None), straight
    ahead or straight back is wrong too."""
    if heading_deg is None:
        return True
    turn_deg = signed_diff_deg(heading_deg, 0.0)
    return not (0.0 < turn_deg < 180.0) if right else not turn_deg < 0.0


def compare(headings: list[float | None], reference: list[float | None]) -> tuple[int, int | None]:
    """How many of a client's ``headings`` differ from ``reference`` extended by its last value,
    and the index of the first that does (None: all match)."""
    steady = reference[-1]
    diffs = 0
    first = None
    for i, got in enumerate(headings):
        want = reference[i] if i < len(reference) else steady
        same = (got is None and want is None) or (
            got is not None
            and want is not None
            and abs(signed_diff_deg(got, want)) <= SAME_HEADING_DEG
        )
        if not same:
            diffs += 1
            first = i if first is None else first
    return diffs, first


def client_figures(raw: dict[str, Any], reference: list[float | None]) -> dict[str, Any]:
    """One client's row of the ``auh-bench load`` JSON from what its process printed
    (:func:`bench.load.client.client`) and its lone-session ``reference``: counts, the answers
    checked for side and against the reference, and its latency figures."""
    index = raw["index"]
    diffs, first = compare(raw["headings"], reference)
    right = turns_right(index)
    wrong = sum(1 for h in raw["headings"] if wrong_side(h, right))
    ref_tail = reference[-REFERENCE_CYCLES // 4 :]
    return {
        "index": index,
        "obstacle": obstacle(index).__dict__,
        "must_turn": "right" if right else "left",
        "steady_heading_deg": reference[-1],
        "reference_steady": len(set(ref_tail)) == 1,
        "decides_sent": raw["decides_sent"],
        "headings_received": raw["headings_received"],
        "lost": raw["decides_sent"] - raw["headings_received"],
        "lost_cycles": raw["lost_cycles"],
        "timeouts": raw["timeouts"],
        "late_starts": raw["late_starts"],
        "unsent": raw["unsent"],
        "wrong_side": wrong,
        "reference_mismatches": diffs,
        "first_mismatch": first,
        **{k: v for k, v in stats.latency_stats(raw["latencies_ns"]).items() if k != "n"},
    }
