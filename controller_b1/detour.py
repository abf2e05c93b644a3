"""Planned detours: a look-ahead route on B1's own map when VFH+ leads away from the lane.

VFH+ is a local method. It steers towards the target along the free valley its cost function
prefers, and two of that function's three terms (mu2 for the current heading, mu3 for the last
choice) hold on to a side once taken. Where an obstacle lies close to the fence, or several
stand together, the side it holds on to can lead tens of metres away from the rejoin point,
along the fence or into the next lanes: a local minimum. Ulrich and Borenstein's own answer is
VFH* (2000): look ahead with A* over the same map before committing to a direction.

B1 does that with what it already keeps: the coverage map's confirmed echoes
(:class:`controller_b1.covermap.CoverMap`) and the fence. VFH+ alone decides while it makes
headway towards the target. When the vehicle has drifted ``stall_m`` farther from the target
than it has been since the target was set, the detour is **planned**: a route over cells at
least r_rs plus the routes' margin (``revisit.route_margin_m``) from every confirmed echo and
that margin inside the fence line (:mod:`controller_b1.gridpath`), and
B2 is asked for a heading towards the route's first corner instead of the lane target. VFH+
still guards every step, so an obstacle the map does not know yet (unknown cells are allowed
in the route, as for revisits) is still avoided, and the route is planned again every
``replan_s`` as the map learns. The route ends once the target is in sight over safe cells, or
the target moves to another waypoint.

The safe mask is kept up to date incrementally (a cell's disk cleared when the map confirms
it, given back when it no longer does), so a plan costs one budgeted A* in a window, never a
rebuild of the map. For an exact ray it is exactly the mask a revisit plan builds
(``centres``: r_rs kept at cell centres from each echo position, with the map's own rule for
which echoes are confirmed), so that :meth:`Detour.enclosed` never shuts a passage the
revisits route through. Pure: times are arguments.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from controller_b1.covermap import CoverMap
from controller_b1.gridpath import (
    clear_border,
    clear_echo,
    line_clear,
    nearest_set_cell,
    pull_straight,
    windowed_astar,
)
from controller_b1.planar import Point
from protocol.tomlconf import field

POCKET_M2 = 200.0
"""The largest pocket :meth:`Detour.enclosed` calls closed off: the inside of a 10 m rock less
r_rs all round is 155 m2; open water floods past this at once."""


@dataclass(frozen=True)
class DetourConfig:
    """Planned detours (none of these come from the paper: each is our choice)."""

    enabled: bool = True
    """Plan a route on B1's map when VFH+ leads away from the target (needs the revisit
    coverage map: area missions with ``revisit.enabled``)."""
    stall_m: float = field(4.0, min=0.5, max=100.0)
    """How much farther from the target than its nearest since the target was set the vehicle
    may get before the detour is planned: more than a sweep's drift and a VFH+ side-step, less
    than a lane spacing."""
    replan_s: float = field(3.0, min=0.1, max=600.0)
    """How often a planned detour is planned again (mission time), as the map learns."""
    unknown_cost: float = field(2.0, min=1.0, max=100.0)
    """A route's cost per metre over water neither swept nor pinged through, against 1 over
    known water: the route keeps to what the sonar has seen where that is about as short, since
    VFH+ can only avoid the side of an obstacle the beam has met."""
    max_expansions: int = field(4000, min=100, max=1_000_000)
    """The A*'s budget, in cells expanded: a route round a 40 m obstacle, about 20 ms on the
    host. No route within it: VFH+ alone goes on."""
    passed_m: float = field(2.0, min=0.1, max=20.0)
    """A route corner this near counts as passed, and the next one is the target."""
    moved_target_m: float = field(3.0, min=0.1, max=100.0)
    """A target that moves this far is a new one (a rejoin point beyond a new echo, the next
    waypoint): the nearest distance is measured again from it."""


class Detour:
    """The detour state of one mission (:meth:`target` every decision; :meth:`on_echo` every
    echo the coverage map records)."""

    def __init__(
        self,
        cmap: CoverMap,
        clearance_m: float,
        min_hits: int,
        config: DetourConfig,
        fence_inset_m: float = 0.0,
        centres: bool = False,
    ) -> None:
        self.cmap = cmap
        self.clearance_m = clearance_m
        self.min_hits = min_hits
        self.config = config
        # For an exact ray the revisit routes keep r_rs at their cells' centres from each
        # echo's exact position (Geometry.centre_routes). The detour's mask must keep the same
        # rule: were it stricter, ``enclosed`` would call a passage the revisit plan routes
        # through closed, and the waypoint beyond it would be given up.
        self.centres = centres
        self._fence = _fence_mask(cmap, fence_inset_m)
        self.safe = bytearray(self._fence)
        self._cleared: dict[int, int] = {}
        """The confirmed cells whose disks are cleared from ``safe``, with how many of their
        echo positions were (0: the whole cell)."""
        self.plans = 0
        self._anchor: Point | None = None
        self._nearest_m = math.inf
        self._route: list[Point] = []
        self._planned_s = -math.inf
        self._engaged = False

    # -- the map -------------------------------------------------------------------------------

    def on_echo(self, x_m: float, y_m: float) -> None:
        """An echo the coverage map just counted: the cells it confirms (its own, or with
        :attr:`CoverMap.confirm_blocks` any within two of it) are cleared to r_rs, and so is a
        position it added to a cell already cleared."""
        cmap = self.cmap
        index = cmap.cell_of(x_m, y_m)
        if index < 0:
            return
        cleared, hits = self._cleared, cmap.echo_hits
        for k in self._near(index):
            if k in cleared:
                if k == index and self.centres:
                    self._clear_added(k)
            elif k in hits and cmap.confirmed(k, self.min_hits):
                self._clear(k)

    def on_refuted(self, cells: list[int]) -> None:
        """Cells that lost echoes (:meth:`CoverMap.refute_ray`, :meth:`CoverMap.clear_points`):
        each cleared cell near them that is no longer confirmed gives its disk back, less the
        disks of the cells still cleared that reach into it."""
        cmap, cleared = self.cmap, self._cleared
        lost = {
            k
            for c in cells
            for k in self._near(c)
            if k in cleared and not cmap.confirmed(k, self.min_hits)
        }
        if not lost:
            return
        fence, cols = self._fence, cmap.cols
        # Both disks reach ceil(r / c) + 1 cells past their own cell.
        reach = 2 * math.ceil(self.clearance_m / cmap.cell_m) + 2
        for k in lost:
            del cleared[k]
        again: set[int] = set()
        for k in lost:
            for lo, hi in _disk_spans(cmap, k, self.clearance_m):
                self.safe[lo:hi] = fence[lo:hi]
            row, col = divmod(k, cols)
            j_lo, j_hi = max(0, col - reach), min(cols, col + reach + 1)
            for i in range(max(0, row - reach), min(cmap.rows, row + reach + 1)):
                base = i * cols
                again.update(j for j in range(base + j_lo, base + j_hi) if j in cleared)
        for k in again:
            self._clear(k)

    def _near(self, index: int) -> list[int]:
        """The cells whose confirmation an echo more or less in ``index`` can change."""
        if not self.cmap.confirm_blocks:
            return [index]
        # A cell's block rule reads the blocks of its neighbours: two cells either way.
        return self.cmap.cells_around(index, 2)

    def _clear(self, index: int) -> None:
        """Clear confirmed cell ``index``'s disk: with ``centres``, the cells whose centre lies
        within r_rs of one of its echo positions (or of its square, once it keeps none), the
        rule of :func:`controller_b1.gridpath.echo_dilation`; else every cell within r_rs of
        its square."""
        cmap = self.cmap
        if self.centres:
            clear_echo(cmap, index, self.clearance_m, self.safe, centres=True)
        else:
            _clear_disk(cmap, index, self.clearance_m, self.safe)
        self._cleared[index] = len(cmap.echo_points.get(index) or ())

    def _clear_added(self, index: int) -> None:
        """With ``centres``: the positions cleared cell ``index`` gained since it was cleared,
        or its whole square once it keeps none (more than ``POINTS_PER_CELL``)."""
        cmap = self.cmap
        points = cmap.echo_points.get(index) or []
        done = self._cleared[index]
        if len(points) == done:
            return
        if not points:
            clear_echo(cmap, index, self.clearance_m, self.safe, centres=True)
        else:
            for point in points[done:]:
                clear_echo(cmap, index, self.clearance_m, self.safe, centres=True, point=point)
        self._cleared[index] = len(points)

    # -- the target ----------------------------------------------------------------------------

    def enclosed(self, here: Point, point: Point) -> bool:
        """Whether ``point`` lies in a pocket of safe cells that confirmed echoes (and the
        fence) close off from the vehicle at ``here``: a flood from its nearest safe cell that
        runs out of cells within :data:`POCKET_M2` without meeting the vehicle's. The inside
        of an obstacle the beam has seen all round is such a pocket. A revisit planned while
        one side of it was unseen can send the vehicle there, and VFH+ then circles it until
        the leg's budget runs out (about 300 s a waypoint)."""
        cmap, safe = self.cmap, self.safe
        reach = self.clearance_m + 2.0 * cmap.cell_m
        goal = nearest_set_cell(cmap, safe, point[0], point[1], reach)
        if goal < 0:
            return False  # against an echo: the mission's own rule judges that
        mine = nearest_set_cell(cmap, safe, here[0], here[1], reach)
        cols = cmap.cols
        limit = math.ceil(POCKET_M2 / (cmap.cell_m * cmap.cell_m))
        seen = {goal}
        frontier = [goal]
        while frontier:
            index = frontier.pop()
            if index == mine:
                return False
            col = index % cols
            for step in (-cols, cols, -1 if col > 0 else 0, 1 if col < cols - 1 else 0):
                k = index + step
                if step and 0 <= k < len(safe) and safe[k] and k not in seen:
                    if len(seen) >= limit:
                        return False
                    seen.add(k)
                    frontier.append(k)
        return True

    @property
    def engaged(self) -> bool:
        """Whether the current target is a planned route's corner."""
        return self._engaged

    @property
    def routing(self) -> bool:
        """Whether the last target was a route's corner. Engaged with no route left (the
        target in sight over safe cells), the target is the lane's own."""
        return self._engaged and bool(self._route)

    def target(self, t_s: float, here: Point, goal: Point) -> Point:
        """Where to ask B2 for a heading towards: ``goal`` (the lane target) while the vehicle
        makes headway, else the planned route's next corner."""
        config = self.config
        if self._anchor is None or math.dist(self._anchor, goal) > config.moved_target_m:
            self._reset(goal)
        distance = math.dist(here, goal)
        self._nearest_m = min(self._nearest_m, distance)
        if not self._engaged:
            if distance <= self._nearest_m + config.stall_m:
                return goal
            self._engaged = True
        if t_s - self._planned_s >= config.replan_s:
            self._planned_s = t_s
            self._route = self._plan(here, goal)
        while self._route and math.dist(here, self._route[0]) <= config.passed_m:
            self._route.pop(0)
        if not self._route:
            return goal
        return self._route[0]

    def _reset(self, goal: Point) -> None:
        self._anchor = goal
        self._nearest_m = math.inf
        self._route = []
        self._planned_s = -math.inf
        self._engaged = False

    def _plan(self, here: Point, goal: Point) -> list[Point]:
        """The route's corners to ``goal`` over safe cells (``goal`` last), or [] (in sight
        already, or no route within the budget: VFH+ alone)."""
        cmap, safe = self.cmap, self.safe
        self.plans += 1
        if line_clear(cmap, safe, here, goal):
            return []
        # The vehicle may stand inside r_rs (VFH+ lets it pass that close), and the goal
        # against an echo: both attach to the nearest safe cell.
        reach = self.clearance_m + 2.0 * cmap.cell_m
        a = nearest_set_cell(cmap, safe, here[0], here[1], reach)
        b = nearest_set_cell(cmap, safe, goal[0], goal[1], reach)
        if a < 0 or b < 0:
            return []
        known = (cmap.covered, cmap.free)
        cells = windowed_astar(
            cmap, safe, a, b, self.config.max_expansions, known, self.config.unknown_cost
        )
        if cells is None:
            return []
        start = cmap.centre_of(a)
        corners = pull_straight(cmap, safe, start, [cmap.centre_of(k) for k in cells[1:]])
        return [*corners[:-1], goal]


def _fence_mask(cmap: CoverMap, inset_m: float) -> bytearray:
    """1 for the cells wholly inside the fence drawn ``inset_m`` nearer the area
    (:meth:`CoverMap.route_fence_runs`), the grid's border clear."""
    mask = cmap.mask_of_runs(cmap.route_fence_runs(inset_m))
    clear_border(mask, cmap.cols, cmap.rows)
    return mask


def _disk_spans(cmap: CoverMap, index: int, radius_m: float) -> list[tuple[int, int]]:
    """The index spans, row by row, of every cell that comes within ``radius_m`` of cell
    ``index``'s square."""
    cols, c = cmap.cols, cmap.cell_m
    row, col = divmod(index, cols)
    reach = math.ceil(radius_m / c)
    spans = []
    for di in range(-reach, reach + 1):
        i = row + di
        if not 0 <= i < cmap.rows:
            continue
        # The gap between the two squares' nearest edges, in rows; the columns within reach.
        gap = max(0, abs(di) - 1) * c
        if gap > radius_m:
            continue
        half = math.floor(math.sqrt(radius_m * radius_m - gap * gap) / c) + 1
        lo, hi = max(0, col - half), min(cols, col + half + 1)
        spans.append((i * cols + lo, i * cols + hi))
    return spans


def _clear_disk(cmap: CoverMap, index: int, radius_m: float, mask: bytearray) -> None:
    """Clear every cell that comes within ``radius_m`` of cell ``index``'s square."""
    zeros = bytes(cmap.cols)
    for lo, hi in _disk_spans(cmap, index, radius_m):
        mask[lo:hi] = zeros[: hi - lo]
