"""``shapes``: concave survey areas (an L, a U, or an irregular polygon) with interior rocks.

The outline fills a drawn width x height box from the origin: an L is the box less a corner
(35-60 % of each side), a U the box less a notch in the middle of a side (30-50 % wide, 40-70 %
deep), and an irregular area a star-shaped polygon of 7-12 corners at 55-100 % of the radius,
one of them dented in deep, stretched to fill the box. Rocks are as in ``clutter``, wholly inside
the area and apart.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from controller_b1.planar import Point
from protocol.tomlconf import field
from sim.worlds.base import AreaKnobs, Rules, WorldBuilder, area_size, rounded
from sim.worlds.clutter import rock
from sim.worlds.draw import Draw

DESCRIPTION = "concave areas (L, U, irregular polygons) with interior obstacles"
RULES = Rules(edge="inside", overlap=False)
KINDS = ("L", "U", "irregular")


@dataclass(frozen=True)
class Knobs(AreaKnobs):
    """The ``shapes`` family's knobs."""

    kind: str | None = field(None, choices=KINDS)
    """The outline: "L", "U" or "irregular"; absent: drawn, each equally likely."""
    count: int | None = field(None, min=0, max=100)
    """Rocks inside; absent: drawn from 2-8."""
    max_size_m: float = field(10.0, min=2.0, max=100.0)
    """Largest rock across, metres (the smallest is 2 m)."""


def l_shape(draw: Draw, w: float, h: float) -> list[Point]:
    """The w x h box less one corner (the north-east one, mirrored to any)."""
    cw, ch = draw.uniform(0.35, 0.6) * w, draw.uniform(0.35, 0.6) * h
    pts = [(0.0, 0.0), (w, 0.0), (w, h - ch), (w - cw, h - ch), (w - cw, h), (0.0, h)]
    if draw.chance(0.5):
        pts = [(w - x, y) for x, y in pts]
    if draw.chance(0.5):
        pts = [(x, h - y) for x, y in pts]
    return pts


def u_shape_area(draw: Draw, w: float, h: float) -> list[Point]:
    """The w x h box less a notch in the middle of its top or bottom (turned for a tall box)."""
    tall = h > w
    long, short = (h, w) if tall else (w, h)
    nw, nd = draw.uniform(0.3, 0.5) * long, draw.uniform(0.4, 0.7) * short
    a = 0.5 * (long - nw)
    # Counter-clockwise, the notch in the top (y = short).
    pts = [
        (0.0, 0.0),
        (long, 0.0),
        (long, short),
        (a + nw, short),
        (a + nw, short - nd),
        (a, short - nd),
        (a, short),
        (0.0, short),
    ]
    if draw.chance(0.5):
        pts = [(long - x, short - y) for x, y in pts]
    if tall:
        pts = [(y, x) for x, y in reversed(pts)]
    return pts


def irregular(draw: Draw, w: float, h: float) -> list[Point]:
    """A star-shaped polygon filling the w x h box, one corner dented in."""
    n = draw.integer(7, 12)
    step = 2.0 * math.pi / n
    angles = sorted((k + draw.uniform(-0.3, 0.3)) * step for k in range(n))
    radii = [draw.uniform(0.55, 1.0) for _ in range(n)]
    # One deep dent between two far corners: half-way in from the chord joining them (taken at
    # the widest angle the jitter allows), so the outline is clearly concave.
    k = draw.integer(0, n - 1)
    radii[k - 1] = max(radii[k - 1], 0.85)
    radii[(k + 1) % n] = max(radii[(k + 1) % n], 0.85)
    radii[k] = 0.5 * 0.85 * math.cos(1.6 * step)
    pts = [(r * math.cos(a), r * math.sin(a)) for a, r in zip(angles, radii, strict=True)]
    x0, x1 = min(p[0] for p in pts), max(p[0] for p in pts)
    y0, y1 = min(p[1] for p in pts), max(p[1] for p in pts)
    return [(w * (x - x0) / (x1 - x0), h * (y - y0) / (y1 - y0)) for x, y in pts]


def make(draw: Draw, knobs: Knobs) -> WorldBuilder:
    """A shapes world."""
    w, h = area_size(draw, knobs)
    kind = draw.pick(KINDS) if knobs.kind is None else knobs.kind
    outline = {"L": l_shape, "U": u_shape_area, "irregular": irregular}[kind](draw, w, h)
    area = [(rounded(x), rounded(y)) for x, y in outline]
    builder = WorldBuilder("shapes", area, draw, RULES)
    count = draw.integer(2, 8) if knobs.count is None else knobs.count
    for _ in range(count):
        builder.place(lambda: rock(builder, 2.0, knobs.max_size_m, 0.3))
    return builder
