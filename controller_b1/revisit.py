"""Revisits of what the lanes missed, and the way out of dead ends (issue 13 item 5; after BA*,
boustrophedon plus A* backtracking, and C*, which finds coverage holes and covers them).

Pure and standard library only (it runs on B1). World frame: x east, y north, metres; headings
clockwise from north in degrees. Takes the :class:`~controller_b1.covermap.CoverMap`, the pose
and the geometry as arguments; owns no clock and no socket.

:func:`plan_revisits`, in stages:

1. **Regions**: the map's uncovered regions of at least ``min_region_m2``.
2. **Passes**: each region gets short boustrophedon passes parallel to the main lanes, spaced
   w_t like them and centred on the region by the main plan's edge rule (``ceil(D / w_t)`` lanes
   over a region D deep). Each pass runs along the safe cells (r_rs plus ``route_margin_m``
   from every echo, and that margin inside the fence line) that the vehicle's safe component
   holds; where the centre line of a strip is not safe the pass slides
   across, as far as the swath still reaches the whole strip, to the line that keeps the most.
   **2b. Spot passes**: what those passes leave of the regions' water the beam has crossed
   (where an obstacle stood on every line that keeps a whole strip in the swath: a pocket
   between rocks) gets passes on any safe line parallel to the lanes whose swath reaches it,
   greedily the one that sweeps the most (:func:`spot_passes`).
3. **Unreachable**: what the plan leaves uncovered (found by sweeping its path into a copy of
   the coverage), region by region of at least ``min_region_m2``, gets a reason: ``narrow``
   (reachable inside the fence only closer than that clearance to an echo: through a passage
   narrower than twice it, or it lies within it of echoes and beyond the swath's reach),
   ``fence``
   (reachable only from outside the fence) or ``enclosed`` (no way past the echoes at all: the
   inside of an obstacle seen all round, if its ``free_m2`` is 0).
4. **Order**: a region's passes are cut into chains where an obstacle stands between one
   pass's end and the next one's start; the chains are ordered nearest-next from the vehicle,
   then 2-opt (reversing a run of chains flies each of them backwards), also from the index
   order; the shorter wins, so the transit is never longer than flying the chains in index
   order (by straight-line distance).
5. **Transits**: between passes, the straight line if it is clear, else A* over the safe
   cells (on blocks of 3 x 3 cells first), pulled straight (:class:`.gridpath.Router`).

:func:`controller_b1.deadend.find_escape` is the dead-end helper that goes with it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Final

from controller_b1.coverage.frame import lane_frame, to_world
from controller_b1.coverage.plan import LANE_END, LANE_START, TRANSIT, Waypoint
from controller_b1.covermap import CoverMap, Region, stamp_capsule
from controller_b1.gridpath import (
    Router,
    clear_disk,
    clearance_mask,
    echo_cell_mask,
    line_clear,
    nearest_set_cell,
    path_length_m,
)
from controller_b1.gridruns import Components
from controller_b1.planar import Point
from controller_b1.tour import order_segments
from protocol.tomlconf import field

MAX_SPOT_PASSES: Final = 3
"""Stage 2b's passes per missed region at most: each is a transit there and back, and three
lines 2 w apart sweep 30 m across, deeper than any pocket the strips leave."""
MIN_SPOT_M2: Final = 4.0
"""The least beam-crossed area one stage 2b pass must sweep: a 2 x 2 m patch."""

ENCLOSED: Final = "enclosed"
NARROW: Final = "narrow"
FENCE: Final = "fence"


@dataclass(frozen=True)
class RevisitConfig:
    """Revisits of uncovered regions. None of these come from the paper: each is our choice."""

    enabled: bool = True
    """Plan revisits once the lanes are done."""
    cell_m: float = field(0.5, min=0.05, max=10.0)
    """The coverage map's cell: a tenth of the 5 m swath, a fifth of the 2 m vehicle (grown
    automatically if the area would need more than ``max_cells``)."""
    margin_m: float = field(5.0, min=0.0, max=100.0)
    """The map's margin around the area's bounding box: room for the fence and the swath."""
    max_cells: int = field(1_000_000, min=1000, max=20_000_000)
    """The map's largest grid: 2 bytes per cell while flying; planning raised the peak RSS by
    5 bytes per cell on the 300 x 200 m benchmark and 7.5 on 1200 x 800 m (5 of them for a
    transit that needs A* over the whole grid), so 1M cells bound a plan to about 10 MB."""
    max_rounds: int = field(2, min=0, max=10)
    """Revisit phases after the lanes: the second flies what the first could not finish (an
    obstacle found on a pass); what is left after the last is reported. 0: no revisits."""
    max_replans: int = field(0, min=0, max=100)
    """Times a round is planned again, from the map as it is then, after it gave a waypoint up
    (inside or against an obstacle, in a pocket echoes close off, or its leg out of time,
    which ``stall_radius_m`` then keeps later plans out of). A plan treats water no ping has
    crossed as free, so its passes and transits can run through the inside of an obstacle it
    has not seen all round, and once the vehicle finds one the rest of the old plan still
    does. A new plan that leaves more water ``narrow`` than the old one is not flown. Bounded,
    since each plan costs B1 up to 0.5 s (300 x 200 m). 0 by default, a round flies as
    planned: 16 (with ``stall_radius_m`` 1) cut realistic ``mixed``, ``traps`` and
    ``corners`` 1-30's summed time by 5-12 % and took missions under 0.98 from 6 to 4 on
    ``mixed``, but before the ``narrow`` rule it took ideal ``corners`` 6, 30 and 33 under
    0.99 and realistic ``corners`` 20 0.912 -> 0.705, and with it ideal ``corners`` 6 and 33
    stay under 0.99 and realistic ``corners`` p5 falls 0.912 -> 0.903 (README, "Revisits")."""
    stall_radius_m: float = field(0.0, min=0.0, max=10.0)
    """Around the end of a revisit leg that ran out of time (its waypoint attempted over the
    leg's budget or ``mission.blocked_attempt_s``), the cells later plans of the mission keep
    out of, metres (r_r, 1 m, with ``max_replans``). Such a leg mostly ends in a passage the
    plan found r_rs clear and VFH+ in B2 does not fly (a face its grid holds in the water, the
    fence's stop line); planned through it again, each of the transit's waypoints behind it
    took its own budget, and on realistic ``mixed`` 3 nine of them took 2,800 s in all. 0 by
    default: plans route through it as before."""
    min_region_m2: float = field(10.0, min=0.0)
    """Smallest uncovered region worth a revisit: about a 3 x 3 m patch, under which the transit
    costs more path than the area is worth."""
    echo_min_hits: int = field(2, min=1, max=1000)
    """Echoes in a cell before planning treats it as an obstacle: a single spurious echo (0.5 %
    of pings in the realistic profile) must not close a passage; real obstacles are hit many
    times per sweep."""
    cone_clearing: bool = False
    """Under a beam of non-zero width, forget the map's echo positions a cone's axis passed
    short of its first return (:meth:`CoverMap.clear_points`): an echo placed in the water
    beside a face (a wide beam's arc, a drifted estimate) otherwise stays for good and narrows
    every passage the plan looks through. Off by default: on the realistic profile (dead
    reckoning, 6.8 m off the truth by then) it also forgot where an obstacle had been met on
    an earlier pass, and the vehicle later met that obstacle's corner on its blind side
    (README, "Navigation on unseen worlds"). With position fixes (the ``aided`` profile) it
    raised the lowest coverage of 30 worlds from 0.918 to 0.939 with no contact."""
    clear_margin_m: float = field(0.5, min=0.0, max=10.0)
    """How far short of its first return a cone's axis clears (``cone_clearing``): ten times
    the realistic range noise."""
    unknown_cost: float = field(1.25, min=1.0, max=100.0)
    """A* cost per metre over cells neither swept nor passed by a ping, relative to known ones."""
    route_margin_m: float = field(0.0, min=0.0, max=10.0)
    """How much farther than r_rs B1's routes (revisit passes and transits, planned detours) keep
    from confirmed echoes, and how far inside the fence line they stay. VFH+ in B2 does not
    always fly a corridor that is exactly r_rs clear (its obstacle cells are a grid cell wide,
    its sectors 5 deg, and its fence band stops the centre short of the fence line): a route
    through one can end in a stall, the vehicle turning back and forth at its mouth until the
    waypoint's budget runs out. 0 by default, so that B1 plans through every passage the
    coverage metric calls reachable (2 r_rs wide). 1 m, over 30 ``mixed`` ideal worlds: median
    path 1.73 -> 1.59 times the ideal, mission time -25 %, worst fence excursion 1.81 -> 1.05 m,
    but lowest reachable coverage 0.893 -> 0.861 and a contact on one world (README)."""
    centre_slack_m: float = field(0.2, min=0.0, max=1.0)
    """For an exact ray (``Geometry.centre_routes``): how much nearer than r_rs (plus
    ``route_margin_m``) the centres of a route's cells may come to a confirmed echo. The
    coverage metric calls a passage reachable from 2 r_rs wide, but the centres of 0.5 m cells
    fall anywhere across it: in one just over 2 r_rs wide, no chain of centres may keep r_rs
    from both sides, and what lies behind it is reported narrow. Alone it was not enough:
    planned through passages VFH+ in B2 does not fly at the session's d_s, the revisits gave
    up more of their waypoints (ideal ``corners`` 100 fell 0.998 -> 0.936 and flew 87,106 s
    instead of 6,579 s); with ``passage_safety_m`` the legs through them are decided at a
    lower d_s, and ideal ``corners`` 1-100 left no mission under 0.99 for 4 (README)."""
    passage_safety_m: float = field(1.25, min=0.0, max=100.0)
    """For an exact ray (``Geometry.centre_routes``, as ``centre_slack_m``): the safety distance
    d_s VFH+ in B2 keeps on a revisit leg that threads a passage: one
    whose straight line from the pose to its waypoint keeps r_r plus this from every confirmed
    echo but not r_rs. Sent on that leg's DECIDEs (protocol v4), and a round's waypoint is given
    up as against an obstacle only within r_r plus this of one. B2 grows every obstacle cell
    by r_rs on a grid of 0.5 m cells, so a passage a little wider than 2 r_rs, which the
    coverage metric calls reachable, is one VFH+ at the session's d_s flies only from within a
    few tenths of a metre of its middle. 1.25 m (of the 2 m d_s) leaves a 6.2 m passage, which
    B2's cells narrow to about 5.7 m, 1.2 m of play for the centre. 0 (or d_s and more): every
    leg keeps d_s."""
    dead_end_window_m: float = field(60.0, min=1.0, max=2000.0)
    """How far (Chebyshev, metres) the escape search looks for the way out of a pocket: twice
    the 30 m deepest trap of the ``traps`` family."""


DEFAULT_CONFIG: Final = RevisitConfig()


@dataclass(frozen=True)
class Geometry:
    """What a revisit plan needs of the vehicle and the main plan: ``radius_m`` r_r,
    ``safety_m`` d_s (the clearance kept is r_rs = r_r + d_s), ``swath_m`` the one-side swath w,
    ``lane_spacing_m`` w_t and ``lane_heading_deg`` the main lanes' heading.

    ``centre_routes``: routes keep r_rs at their cells' centres (a leg over them r_rs less half
    a cell's diagonal), or r_rs less ``RevisitConfig.centre_slack_m`` in a revisit plan, so a
    passage a little wider than 2 r_rs is flown; False: at every point of
    their cells, so it takes up to three cells more. B1 sets it for an exact ray and clears it
    under a beam of non-zero width: there B2's grid holds a face a few tenths of a metre into
    the water, VFH+ does not fly such passages, and routes planned through them cost coverage
    and time (README, "Navigation on unseen worlds")."""

    radius_m: float
    safety_m: float
    swath_m: float
    lane_spacing_m: float
    lane_heading_deg: float
    centre_routes: bool = True

    @property
    def clearance_m(self) -> float:
        """r_rs = r_r + d_s."""
        return self.radius_m + self.safety_m

    def check(self) -> None:
        """Raise ValueError naming the first bad field."""
        for name in ("radius_m", "swath_m", "lane_spacing_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name}: must be a finite number > 0, got {value!r}")
        if not (math.isfinite(self.safety_m) and self.safety_m >= 0.0):
            raise ValueError(f"safety_m: must be a finite number >= 0, got {self.safety_m!r}")
        if not math.isfinite(self.lane_heading_deg):
            raise ValueError(f"lane_heading_deg: must be finite, got {self.lane_heading_deg!r}")


@dataclass(frozen=True)
class Pass:
    """One revisit pass, world metres, in the direction it is flown."""

    start: Point
    end: Point

    def reversed(self) -> Pass:
        """The same pass flown the other way."""
        return Pass(self.end, self.start)


@dataclass(frozen=True)
class Unreachable:
    """A region no revisit can reach, and why: :data:`NARROW`, :data:`FENCE` or
    :data:`ENCLOSED`."""

    region: Region
    reason: str


@dataclass(frozen=True)
class RevisitPlan:
    """The revisits in flying order. ``waypoints``: transit, lane_start and lane_end waypoints
    from the pose on; ``regions``: the regions revisited, in flying order; ``unreachable``: the
    regions (of at least ``min_region_m2``) the plan leaves uncovered, with their reasons;
    ``transit_m`` and ``passes_m``: the lengths flown between passes and along them, metres."""

    waypoints: tuple[Waypoint, ...]
    regions: tuple[Region, ...]
    unreachable: tuple[Unreachable, ...]
    transit_m: float
    passes_m: float


class _Grids:
    """The masks and labels one planning call shares."""

    def __init__(
        self, cmap: CoverMap, config: RevisitConfig, clearance_m: float, centres: bool
    ) -> None:
        self.cmap, self.config = cmap, config
        self.safe = clearance_mask(
            cmap,
            clearance_m,
            config.echo_min_hits,
            fence_inset_m=config.route_margin_m,
            whole_cells=True,
            centres=centres,
        )
        for x, y in cmap.stalls:
            clear_disk(cmap, self.safe, x, y, config.stall_radius_m)
        self.safe_parts = Components(self.safe, cmap.rows, cmap.cols)
        self._raw: dict[bool, Components] = {}

    def safe_label(self, p: Point) -> int:
        """The safe component of the point's cell, or -1."""
        c = self.cmap.cell_m
        col = math.floor((p[0] - self.cmap.x0_m) / c)
        row = math.floor((p[1] - self.cmap.y0_m) / c)
        return self.safe_parts.label_at(row, col)

    def drop_raw(self) -> None:
        """Free the masks :meth:`raw` built."""
        self._raw.clear()

    def raw(self, fenced: bool) -> Components:
        """Components of the cells holding no confirmed echo: inside the fence, or anywhere."""
        if fenced not in self._raw:
            cmap = self.cmap
            if fenced:
                mask = cmap.mask_of_runs(cmap.fence_runs)
            else:
                mask = bytearray(b"\x01") * (cmap.cols * cmap.rows)
            echo_cell_mask(cmap, self.config.echo_min_hits, mask)
            self._raw[fenced] = Components(mask, cmap.rows, cmap.cols)
        return self._raw[fenced]


def cover_map(
    area_points: Sequence[Sequence[float]],
    config: RevisitConfig = DEFAULT_CONFIG,
    fence_margin_m: float = 0.0,
    confirm_blocks: bool = False,
) -> CoverMap:
    """The coverage map of a survey area as ``config`` sizes it (:meth:`CoverMap.for_area`);
    ``fence_margin_m``: how far past the area's edge revisits may go (at most ``margin_m``);
    ``confirm_blocks``: :attr:`CoverMap.confirm_blocks`."""
    return CoverMap.for_area(
        area_points,
        config.cell_m,
        config.margin_m,
        fence_margin_m,
        config.max_cells,
        confirm_blocks,
    )


def plan_revisits(
    cmap: CoverMap,
    pose: Sequence[float],
    geometry: Geometry,
    config: RevisitConfig = DEFAULT_CONFIG,
    ahead: Sequence[Sequence[float]] = (),
) -> RevisitPlan:
    """Plan the revisits of ``cmap``'s uncovered regions from ``pose`` (x, y), world metres.
    ``ahead``: points the remaining plan will still fly (its next waypoints, say): a region
    holding one is left to the plan, so revisits can be planned before the lanes are done, for
    the holes the lanes have already closed off. Raises ValueError naming a bad argument. See
    the module docstring for the stages."""
    geometry.check()
    start = (float(pose[0]), float(pose[1]))
    if not all(math.isfinite(v) for v in start):
        raise ValueError(f"pose: must be finite, got {pose!r}")
    clearance = geometry.clearance_m + config.route_margin_m
    if geometry.centre_routes:
        clearance -= config.centre_slack_m
    grids = _Grids(cmap, config, clearance, geometry.centre_routes)
    entry, label = _entry(cmap, grids, start, clearance)
    regions = cmap.uncovered_regions(config.min_region_m2, config.echo_min_hits)
    later = [cmap.cell_of(float(p[0]), float(p[1])) for p in ahead]
    regions = [r for r in regions if not any(i >= 0 and r.holds(i) for i in later)]
    planned: list[tuple[Region, list[Pass]]] = []
    for region in regions:
        passes = region_passes(cmap, grids, region, label, geometry) if label >= 0 else []
        if passes:
            planned.extend((region, chain) for chain in chains(cmap, grids.safe, passes))
    if label >= 0:
        strip_passes = [p for _, chain in planned for p in chain]
        for region in _missed_by(cmap, strip_passes, geometry.swath_m, config, later):
            planned.extend((region, [p]) for p in spot_passes(cmap, grids, region, label, geometry))
    origin = entry[-1] if entry else start
    order = order_segments(origin, [(p[0].start, p[-1].end) for _, p in planned])
    waypoints = [Waypoint(x, y, TRANSIT) for x, y in entry]
    here = origin
    transit_m = path_length_m(start, entry)
    passes_m = 0.0
    router = Router(cmap, grids.safe, config.unknown_cost)
    flown_regions: dict[int, Region] = {}
    for index, flipped in order:
        region, passes = planned[index]
        flown_regions.setdefault(id(region), region)
        if flipped:
            passes = [p.reversed() for p in reversed(passes)]
        for flown in passes:
            legs = router.route(here, flown.start)
            transit_m += path_length_m(here, legs)
            waypoints.extend(Waypoint(x, y, TRANSIT) for x, y in legs[:-1])
            waypoints.append(Waypoint(*flown.start, LANE_START))
            waypoints.append(Waypoint(*flown.end, LANE_END))
            passes_m += math.dist(flown.start, flown.end)
            here = flown.end
    left = _left_over(cmap, start, waypoints, geometry.swath_m, config, later)
    unreachable = tuple(Unreachable(r, _reason(cmap, grids, r, start)) for r in left)
    return RevisitPlan(
        tuple(waypoints), tuple(flown_regions.values()), unreachable, transit_m, passes_m
    )


def _left_over(
    cmap: CoverMap,
    start: Point,
    waypoints: list[Waypoint],
    swath_m: float,
    config: RevisitConfig,
    later: list[int],
) -> list[Region]:
    """Stage 3: the regions of at least ``min_region_m2`` the plan leaves uncovered, found on a
    copy of the coverage with the plan's path swept into it: the regions no pass reaches, and
    the parts of planned ones that the passes cannot (behind a narrow passage, or within r_rs
    of echoes and beyond the swath's reach)."""
    predicted = bytearray(cmap.covered)
    here = start
    for wp in waypoints:
        stamp_capsule(cmap, predicted, here[0], here[1], wp.x_m, wp.y_m, swath_m)
        here = (wp.x_m, wp.y_m)
    regions = cmap.uncovered_regions(config.min_region_m2, config.echo_min_hits, predicted)
    return [r for r in regions if not any(i >= 0 and r.holds(i) for i in later)]


def _missed_by(
    cmap: CoverMap, passes: list[Pass], swath_m: float, config: RevisitConfig, later: list[int]
) -> list[Region]:
    """Stage 2b's regions: what the strips' passes leave uncovered, of at least
    ``min_region_m2`` of water the beam has crossed (the inside of an obstacle never is)."""
    predicted = bytearray(cmap.covered)
    for flown in passes:
        stamp_capsule(cmap, predicted, *flown.start, *flown.end, swath_m)
    regions = cmap.uncovered_regions(config.min_region_m2, config.echo_min_hits, predicted)
    return [
        r
        for r in regions
        if r.free_m2 >= config.min_region_m2 and not any(i >= 0 and r.holds(i) for i in later)
    ]


def spot_passes(
    cmap: CoverMap, grids: _Grids, region: Region, label: int, geometry: Geometry
) -> list[Pass]:
    """Stage 2b: passes for what a region's strips could not fly. A strip's pass must keep the
    whole strip inside the swath, so where an obstacle stands on every such line (a pocket
    between rocks, say) the strip is left out. Here any line parallel to the lanes whose swath
    reaches the missed water is a candidate: greedily, the safe stretch that sweeps the most
    of its beam-crossed cells, cut to the part that does, while one still sweeps
    :data:`MIN_SPOT_M2` of them (at most :data:`MAX_SPOT_PASSES` per region)."""
    along, across = lane_frame(geometry.lane_heading_deg % 180.0)
    c = cmap.cell_m
    reach = geometry.swath_m - 0.5 * c
    reach2 = reach * reach
    cols, x0, y0 = cmap.cols, cmap.x0_m, cmap.y0_m
    left: list[Point] = []
    for index in region.cells():
        if cmap.free[index]:
            row, col = divmod(index, cols)
            x, y = x0 + (col + 0.5) * c, y0 + (row + 0.5) * c
            left.append((x * along[0] + y * along[1], x * across[0] + y * across[1]))
    least = max(1, math.ceil(MIN_SPOT_M2 / (c * c)))
    out: list[Pass] = []
    while len(left) >= least and len(out) < MAX_SPOT_PASSES:
        s_lo, s_hi = min(p[0] for p in left), max(p[0] for p in left)
        t_lo, t_hi = min(p[1] for p in left), max(p[1] for p in left)
        best: tuple[int, float, float, float] = (0, 0.0, 0.0, 0.0)
        t = t_lo - reach
        while t <= t_hi + reach + 1e-9:
            near = [p for p in left if abs(p[1] - t) <= reach]
            if len(near) > best[0]:
                span = (s_lo - reach, s_hi + reach)
                for a, b, _ in _safe_stretches(cmap, grids, label, along, across, t, span):
                    swept = [p[0] for p in near if _within(p, a, b, t, reach2)]
                    if len(swept) > best[0]:
                        best = (len(swept), *_cut(a, b, min(swept), max(swept), c), t)
            t += c
        count, a, b, t = best
        if count < least:
            break
        out.append(Pass(to_world((a, t), along, across), to_world((b, t), along, across)))
        left = [p for p in left if not _within(p, a, b, t, reach2)]
    return out


def _cut(a: float, b: float, lo: float, hi: float, cell_m: float) -> tuple[float, float]:
    """The part of the safe stretch s in [a, b] abreast of the missed cells it sweeps, which lie
    between s = ``lo`` and ``hi``, never beyond the stretch: the pass must not start or end off
    it, in water it did not find safe, from where no route leads on. Cells the swath reaches
    only past one end (a pocket beside the stretch's end) are swept from that end, by the
    stretch's last cell."""
    start, end = max(a, lo), min(b, hi)
    if start >= b:
        return max(a, b - cell_m), b
    if end <= a:
        return a, min(b, a + cell_m)
    return start, end


def _within(p: Point, a: float, b: float, t: float, reach2: float) -> bool:
    """Whether lane-frame point ``p`` lies within the swath of the stretch s in [a, b] at t."""
    ds = a - p[0] if p[0] < a else (p[0] - b if p[0] > b else 0.0)
    dt = p[1] - t
    return ds * ds + dt * dt <= reach2


def chains(cmap: CoverMap, safe: bytearray, passes: list[Pass]) -> list[list[Pass]]:
    """A region's passes cut where the next one's start is out of sight of the last one's end
    (an obstacle between them): each piece is ordered as a whole with the other regions', so
    the vehicle is not sent round an obstacle and back between two neighbouring passes."""
    out = [[passes[0]]]
    for flown in passes[1:]:
        if line_clear(cmap, safe, out[-1][-1].end, flown.start):
            out[-1].append(flown)
        else:
            out.append([flown])
    return out


def _entry(
    cmap: CoverMap, grids: _Grids, start: Point, clearance_m: float
) -> tuple[list[Point], int]:
    """How the plan starts: from a safe cell, the vehicle's own if it is safe, else the nearest
    one within r_rs plus a cell (a step away from the wall it is near). Returns the transit
    points to it (none if the vehicle's cell is safe) and its safe component (-1: none near)."""
    label = grids.safe_label(start)
    if label >= 0:
        return [], label
    index = nearest_set_cell(cmap, grids.safe, start[0], start[1], clearance_m + cmap.cell_m)
    if index < 0:
        return [], -1
    point = cmap.centre_of(index)
    return [point], grids.safe_label(point)


def _reason(cmap: CoverMap, grids: _Grids, region: Region, start: Point) -> str:
    """Why no pass reaches ``region`` (see the module docstring)."""
    row, c0, _ = region.runs[0]
    c = cmap.cell_m
    col = math.floor((start[0] - cmap.x0_m) / c)
    srow = math.floor((start[1] - cmap.y0_m) / c)
    for fenced, reason in ((True, NARROW), (False, FENCE)):
        parts = grids.raw(fenced)
        mine = parts.label_at(srow, col)
        if mine >= 0 and parts.label_at(row, c0) == mine:
            return reason
    return ENCLOSED


def region_passes(
    cmap: CoverMap, grids: _Grids, region: Region, label: int, geometry: Geometry
) -> list[Pass]:
    """The boustrophedon passes over ``region`` along safe cells of component ``label``: strip
    by strip across the lanes, alternating direction (see the module docstring)."""
    along, across = lane_frame(geometry.lane_heading_deg % 180.0)
    spacing = geometry.lane_spacing_m
    c = cmap.cell_m
    strips = _strips(cmap, region, along, across, spacing)
    reach = geometry.swath_m - 0.5 * c
    out: list[Pass] = []
    forward = True
    for t_lane, t_lo, t_hi, s_lo, s_hi in strips:
        stretches = _best_stretches(
            cmap, grids, label, along, across, (t_lane, t_hi - reach, t_lo + reach), (s_lo, s_hi)
        )
        if not forward:
            stretches = [(b, a, t) for a, b, t in reversed(stretches)]
        for s_a, s_b, t in stretches:
            out.append(Pass(to_world((s_a, t), along, across), to_world((s_b, t), along, across)))
        if stretches:
            forward = not forward
    return out


def _strips(
    cmap: CoverMap, region: Region, along: Point, across: Point, spacing: float
) -> list[tuple[float, float, float, float, float]]:
    """The region's strips across the lanes: (lane t, cells' t min and max, s min and max), the
    lanes spaced ``spacing`` and centred on the region by the main plan's edge rule. s and t
    are linear along a run, so a run whose two ends fall in one strip is taken by its ends."""
    c, x0, y0 = cmap.cell_m, cmap.x0_m, cmap.y0_m
    ends = []
    for row, c0, c1 in region.runs:
        y = y0 + (row + 0.5) * c
        xa, xb = x0 + (c0 + 0.5) * c, x0 + (c1 - 0.5) * c
        ends.append((row, c0, c1, y, xa, xb))
    ts = [x * across[0] + y * across[1] for _, _, _, y, xa, xb in ends for x in (xa, xb)]
    t_min, t_max = min(ts), max(ts)
    depth = t_max - t_min + c
    count = max(1, math.ceil(depth / spacing - 1e-9))
    first = t_min - 0.5 * c + 0.5 * (depth - (count - 1) * spacing)
    bounds = [[math.inf, -math.inf, math.inf, -math.inf] for _ in range(count)]

    def strip(t: float) -> int:
        return min(count - 1, max(0, round((t - first) / spacing)))

    def add(s: float, t: float) -> None:
        b = bounds[strip(t)]
        b[0], b[1] = min(b[0], t), max(b[1], t)
        b[2], b[3] = min(b[2], s), max(b[3], s)

    for _, c0, c1, y, xa, xb in ends:
        sa, ta = xa * along[0] + y * along[1], xa * across[0] + y * across[1]
        sb, tb = xb * along[0] + y * along[1], xb * across[0] + y * across[1]
        if strip(ta) == strip(tb):
            add(sa, ta)
            add(sb, tb)
            continue
        for col in range(c0, c1):
            x = x0 + (col + 0.5) * c
            add(x * along[0] + y * along[1], x * across[0] + y * across[1])
    return [
        (first + k * spacing, b[0], b[1], b[2], b[3]) for k, b in enumerate(bounds) if b[0] <= b[1]
    ]


def _best_stretches(
    cmap: CoverMap,
    grids: _Grids,
    label: int,
    along: Point,
    across: Point,
    ts: tuple[float, float, float],
    ss: tuple[float, float],
) -> list[tuple[float, float, float]]:
    """The safe stretches (s from, s to, t) of the lane line that keeps the most of [s_lo, s_hi]:
    the strip's own line first, then lines slid across within [t_min, t_max] a cell at a time."""
    t_lane, t_min, t_max = ts
    c = cmap.cell_m
    best: list[tuple[float, float, float]] = []
    best_len = -1.0
    full = ss[1] - ss[0]
    for k in range(0, 2 * math.ceil(max(t_lane - t_min, t_max - t_lane) / c) + 1):
        offset = (k + 1) // 2 * c * (1 if k % 2 else -1)
        t = t_lane + offset
        if k and not (t_min <= t <= t_max):
            continue
        stretches = _safe_stretches(cmap, grids, label, along, across, t, ss)
        length = sum(b - a for a, b, _ in stretches) + 1e-9 * len(stretches)
        if length > best_len + 1e-9:
            best, best_len = stretches, length
        if best_len >= full:
            break
    return best


def _safe_stretches(
    cmap: CoverMap,
    grids: _Grids,
    label: int,
    along: Point,
    across: Point,
    t: float,
    ss: tuple[float, float],
) -> list[tuple[float, float, float]]:
    """Maximal runs of the line t = const, s in [s_lo, s_hi] (sampled every half cell), whose
    cells are safe and in component ``label``, as (s from, s to, t). Along a row or a column
    every point between two samples lies in one of their cells; on a slanted line the cells
    between are checked too (the line may clip a third cell's corner)."""
    s_lo, s_hi = ss
    step = 0.5 * cmap.cell_m
    count = max(1, math.ceil((s_hi - s_lo) / step - 1e-9)) + 1
    slanted = along[0] != 0.0 and along[1] != 0.0
    out: list[tuple[float, float, float]] = []
    run_from: float | None = None
    prev = s_lo
    last_point: Point | None = None
    for n in range(count):
        s = min(s_lo + n * step, s_hi)
        point = to_world((s, t), along, across)
        ok = grids.safe_label(point) == label
        if ok and slanted and run_from is not None and last_point is not None:
            ok = line_clear(cmap, grids.safe, last_point, point)
        last_point = point
        if ok and run_from is None:
            run_from = s
        elif not ok and run_from is not None:
            out.append((run_from, prev, t))
            run_from = None
        prev = s
    if run_from is not None:
        out.append((run_from, prev, t))
    return out
