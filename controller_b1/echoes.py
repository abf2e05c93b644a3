"""Where the sounder has met echoes, as B1 remembers them: a sparse map of echo counts. Pure,
standard library only.

Two questions are asked of it every control step, and both must cost the same on a 20 m test
tank and a 1 km survey, so the map is a hash of cells rather than a list of points:

* is a *confirmed* echo within a radius of the vehicle? (then the avoidance loop stays closed
  while moving: :class:`controller_b1.pilot.Pilot`'s guarded motion);
* is a confirmed echo within the clearance r_rs of a waypoint? (then the waypoint is attempted).

An echo is confirmed when the cells around it (the 3 x 3 block of ``cell_m`` cells) hold at least
``confirm_hits`` echoes: a real obstacle returns echo after echo from the same place, while a
spurious echo (the realistic sounder's 0.5 %) comes once, and a single one must not mark a
waypoint unreachable or keep the vehicle deciding.

An echo is *refuted* by a later ping whose beam crossed its cell and met an echo well beyond it
(:meth:`EchoMap.refute_ray`): each such crossing takes one echo off the cell's count, as the
classic certainty grid's pass-through decrement does. Two sources of echoes where there is
water need it: spurious echoes that happen to fall together (a hovering sweep pings hundreds of
times from one spot), and an obstacle placed again from a navigation estimate that has drifted
since, which would otherwise grow by the drift and close passages. Only a ray that returned an
echo refutes: the nearest return in a cone at range r says the cone is clear up to r, while a
ray with no echo may be a dropout. The caller keeps the crossing short of the echo (the range
noise) and near the vehicle (a far ray grazing a face crosses cells that hold part of it).
"""

from __future__ import annotations

import math


def refute_reach_m(range_m: float | None, margin_m: float, limit_m: float) -> float:
    """How far along its beam a ping refutes echoes (:meth:`EchoMap.refute_ray`): up to
    ``margin_m`` short of its echo (the range noise and the cell the echo falls in), and no
    farther than ``limit_m`` from the vehicle, where a beam grazing an obstacle's face still
    crosses the face's cells at a steep enough angle to leave them behind the margin (from
    r_rs = 3 m off a face, a beam ending 6 m away meets it at 30 deg and crosses its row of
    0.5 m cells in 0.87 m). None (no echo: perhaps a dropout) refutes nothing."""
    if range_m is None:
        return 0.0
    return max(0.0, min(range_m - margin_m, limit_m))


class EchoMap:
    """Echo counts per ``cell_m`` cell (world frame), at most ``max_cells`` distinct cells: when
    full, new cells are dropped (the oldest knowledge is the least likely to matter, but dropping
    what is known near the vehicle would be worse; 200,000 cells of 0.5 m are 50,000 m^2 of
    obstacle faces, far more than any survey meets)."""

    def __init__(self, cell_m: float = 0.5, confirm_hits: int = 2, max_cells: int = 200_000):
        if not cell_m > 0.0:
            raise ValueError(f"cell_m: must be > 0, got {cell_m}")
        if confirm_hits < 1:
            raise ValueError(f"confirm_hits: must be >= 1, got {confirm_hits}")
        self.cell_m = float(cell_m)
        self.confirm_hits = int(confirm_hits)
        self.max_cells = int(max_cells)
        self._hits: dict[tuple[int, int], int] = {}
        self._confirmed: set[tuple[int, int]] = set()
        self._coarse: dict[tuple[int, int], list[tuple[float, float]]] = {}
        self.forgotten: set[tuple[int, int]] = set()
        """Confirmed cells B2's grid no longer holds (:meth:`forget_within`), until an echo or
        a look (:meth:`mark_seen`) puts them back."""
        self.looked: set[tuple[int, int]] = set()
        """Confirmed cells a look has been made for (:meth:`mark_seen`), until their next echo."""
        self.coarse_m = 4.0
        self._blocks = (math.inf, math.inf, -math.inf, -math.inf)
        """The smallest and largest coarse block column and row holding a confirmed echo."""

    def __len__(self) -> int:
        return len(self._hits)

    def _cell(self, x_m: float, y_m: float) -> tuple[int, int]:
        return math.floor(x_m / self.cell_m), math.floor(y_m / self.cell_m)

    def add(self, x_m: float, y_m: float) -> bool:
        """Count an echo at (``x_m``, ``y_m``). Returns True when it confirms its cell (the cell
        becomes confirmed now)."""
        cell = self._cell(x_m, y_m)
        if cell not in self._hits and len(self._hits) >= self.max_cells:
            return False
        self._hits[cell] = self._hits.get(cell, 0) + 1
        self.forgotten.discard(cell)
        self.looked.discard(cell)
        if cell in self._confirmed:
            return False
        i, j = cell
        around = sum(self._hits.get((i + di, j + dj), 0) for di in (-1, 0, 1) for dj in (-1, 0, 1))
        if around < self.confirm_hits:
            return False
        self._confirmed.add(cell)
        # A neighbour that the new echo confirms counts too: its block now holds enough.
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                other = (i + di, j + dj)
                if other != cell and other in self._hits and other not in self._confirmed:
                    self._confirmed.add(other)
                    self._note_coarse(other)
        self._note_coarse(cell)
        return True

    def refute_ray(self, x_m: float, y_m: float, ux: float, uy: float, reach_m: float) -> int:
        """A ping from (``x_m``, ``y_m``) along the unit vector (``ux``, ``uy``) crossed water up to
        ``reach_m``: each cell holding echoes that it crossed loses one. Returns how many cells
        lost an echo."""
        if reach_m <= 0.0 or not self._hits:
            return 0
        step = 0.5 * self.cell_m
        hits = self._hits
        floor, c = math.floor, self.cell_m
        crossed = {
            (floor((x_m + k * step * ux) / c), floor((y_m + k * step * uy) / c))
            for k in range(int(reach_m / step) + 1)
        }
        changed = [cell for cell in crossed if cell in hits]
        for cell in changed:
            left = hits[cell] - 1
            if left:
                hits[cell] = left
            else:
                del hits[cell]
        for cell in changed:
            self._recheck_around(cell)
        return len(changed)

    def _block_sum(self, cell: tuple[int, int]) -> int:
        i, j = cell
        hits = self._hits
        return sum(hits.get((i + di, j + dj), 0) for di in (-1, 0, 1) for dj in (-1, 0, 1))

    def _recheck_around(self, cell: tuple[int, int]) -> None:
        """After ``cell`` lost an echo: a confirmed cell within two of it stays confirmed only
        while it holds echoes and a block it shares with a holding cell still holds
        ``confirm_hits`` (the rule :meth:`add` confirms by)."""
        i, j = cell
        hits, confirmed = self._hits, self._confirmed
        for di in range(-2, 3):
            for dj in range(-2, 3):
                other = (i + di, j + dj)
                if other not in confirmed:
                    continue
                k, m = other
                if other in hits and any(
                    (k + a, m + b) in hits and self._block_sum((k + a, m + b)) >= self.confirm_hits
                    for a in (-1, 0, 1)
                    for b in (-1, 0, 1)
                ):
                    continue
                confirmed.discard(other)
                self._forget_coarse(other)

    def _forget_coarse(self, cell: tuple[int, int]) -> None:
        cx, cy = self.centre(cell)
        key = (math.floor(cx / self.coarse_m), math.floor(cy / self.coarse_m))
        centres = self._coarse.get(key)
        if centres is None:
            return
        centres.remove((cx, cy))
        if not centres:
            del self._coarse[key]
        # The blocks' bounds only ever grow: a bound wider than needed costs a search, no more.

    def _note_coarse(self, cell: tuple[int, int]) -> None:
        cx, cy = self.centre(cell)
        key = (math.floor(cx / self.coarse_m), math.floor(cy / self.coarse_m))
        self._coarse.setdefault(key, []).append((cx, cy))
        k0, l0, k1, l1 = self._blocks
        self._blocks = (min(k0, key[0]), min(l0, key[1]), max(k1, key[0]), max(l1, key[1]))

    def centre(self, cell: tuple[int, int]) -> tuple[float, float]:
        return ((cell[0] + 0.5) * self.cell_m, (cell[1] + 0.5) * self.cell_m)

    def confirmed(self, x_m: float, y_m: float) -> bool:
        """Whether the cell holding the point is a confirmed echo."""
        return self._cell(x_m, y_m) in self._confirmed

    def confirmed_within(self, x_m: float, y_m: float, radius_m: float) -> bool:
        """Whether a confirmed echo cell's centre lies within ``radius_m`` of the point: the
        guard and the rejoin ask it several times a step, so it stops at the first one."""
        r2 = radius_m * radius_m
        for centres in self._blocks_in(
            x_m - radius_m, y_m - radius_m, x_m + radius_m, y_m + radius_m
        ):
            for cx, cy in centres:
                if (cx - x_m) ** 2 + (cy - y_m) ** 2 <= r2:
                    return True
        return False

    def nearest_confirmed_m(self, x_m: float, y_m: float, radius_m: float) -> float:
        """The distance to the nearest confirmed echo cell's centre, or inf when none lies
        within ``radius_m``: :meth:`nearest_confirmed_to_segment_m` of the point alone."""
        return self.nearest_confirmed_to_segment_m((x_m, y_m), (x_m, y_m), radius_m)

    def nearest_confirmed_to_segment_m(
        self, a: tuple[float, float], b: tuple[float, float], radius_m: float
    ) -> float:
        """The distance from the segment a-b to the nearest confirmed echo cell's centre, or inf
        when none lies within ``radius_m`` of it. Only the coarse blocks round the segment's box
        are searched, once, so the cost follows the obstacle faces near the segment, not the
        map's size nor a query per step along it."""
        (ax, ay), (bx, by) = a, b
        dx, dy = bx - ax, by - ay
        length2 = dx * dx + dy * dy
        best2 = radius_m * radius_m
        found = False
        blocks = self._blocks_in(
            min(ax, bx) - radius_m,
            min(ay, by) - radius_m,
            max(ax, bx) + radius_m,
            max(ay, by) + radius_m,
        )
        for centres in blocks:
            for cx, cy in centres:
                f = 0.0 if length2 <= 0.0 else ((cx - ax) * dx + (cy - ay) * dy) / length2
                f = 0.0 if f < 0.0 else 1.0 if f > 1.0 else f
                d2 = (cx - ax - f * dx) ** 2 + (cy - ay - f * dy) ** 2
                if d2 <= best2:
                    best2 = d2
                    found = True
        return math.sqrt(best2) if found else math.inf

    def _blocks_in(
        self, x0_m: float, y0_m: float, x1_m: float, y1_m: float
    ) -> list[list[tuple[float, float]]]:
        """The confirmed centres of the coarse blocks the rectangle x0..x1, y0..y1 touches, block
        by block, in no particular order. Only those blocks are looked at, so the cost follows
        the obstacle faces there, not the map's size."""
        c = self.coarse_m
        k0, k1 = math.floor(x0_m / c), math.floor(x1_m / c)
        l0, l1 = math.floor(y0_m / c), math.floor(y1_m / c)
        bk0, bl0, bk1, bl1 = self._blocks
        if k1 < bk0 or k0 > bk1 or l1 < bl0 or l0 > bl1:
            return []  # the rectangle's blocks miss every block that holds an echo
        coarse = self._coarse
        if len(coarse) < (k1 - k0 + 1) * (l1 - l0 + 1):
            # Fewer blocks hold echoes than the rectangle touches: look at those.
            return [
                centres for (k, m), centres in coarse.items() if k0 <= k <= k1 and l0 <= m <= l1
            ]
        return [coarse[key] for key in _block_keys(k0, k1, l0, l1) if key in coarse]

    def forget_within(self, x0_m: float, y0_m: float, x1_m: float, y1_m: float) -> int:
        """The confirmed cells whose centres lie in the rectangle x0 <= x < x1, y0 <= y < y1
        have left B2's grid (:class:`controller_b1.b2window.B2Window`). Returns how many."""
        count = 0
        for centres in self._blocks_in(x0_m, y0_m, x1_m, y1_m):
            for cx, cy in centres:
                if x0_m <= cx < x1_m and y0_m <= cy < y1_m:
                    self.forgotten.add(self._cell(cx, cy))
                    count += 1
        return count

    def forget_all(self) -> None:
        """B2 started afresh (a new session): it holds none of the confirmed cells."""
        self.forgotten = set(self._confirmed)

    def forgotten_ahead(
        self,
        x_m: float,
        y_m: float,
        course_deg: float,
        far_m: float,
        half_width_m: float,
        max_off_deg: float,
        passed: bool = False,
    ) -> list[tuple[tuple[int, int], float]]:
        """The forgotten confirmed cells in the corridor ahead along ``course_deg`` (0 to
        ``far_m`` ahead, ``half_width_m`` either side, at most ``max_off_deg`` off the course as
        seen from the point), each with how far off the course it lies, in degrees: what B1
        remembers there and B2's grid does not, so VFH+ may answer "free" on a line past it.

        ``passed``: also the confirmed cells of the corridor no look has been made for
        (:meth:`mark_seen`) since their last echo. With ``half_width_m`` under r_rs, VFH+ never
        answers a heading past a cell B2's grid holds, so a heading flown past one is a heading
        B2 chose without it: its certainty there fell below the mask's level (beams grazing a
        face take one off at a time, so two echoes some seconds apart in one cell may never
        reach the level grazing cannot erase), while B1's memory confirms it from two echoes in
        one 3 x 3 block."""
        forgotten, looked = self.forgotten, self.looked
        if not (forgotten or passed):
            return []
        ux, uy = math.sin(math.radians(course_deg)), math.cos(math.radians(course_deg))
        reach = math.hypot(far_m, half_width_m)
        tan_off = math.tan(math.radians(min(max_off_deg, 89.0)))
        out: list[tuple[tuple[int, int], float]] = []
        for centres in self._blocks_in(x_m - reach, y_m - reach, x_m + reach, y_m + reach):
            for cx, cy in centres:
                dx, dy = cx - x_m, cy - y_m
                along = dx * ux + dy * uy
                across = abs(dx * uy - dy * ux)
                if not (0.0 < along <= far_m and across <= half_width_m):
                    continue
                if across > along * tan_off:
                    continue
                cell = self._cell(cx, cy)
                if cell in forgotten or (passed and cell not in looked):
                    out.append((cell, math.degrees(math.atan2(across, along))))
        return out

    def mark_seen(self, cells: list[tuple[int, int]]) -> None:
        """Count ``cells`` as looked at: no longer forgotten, and looked at until their next
        echo."""
        self.forgotten.difference_update(cells)
        self.looked.update(cells)

    def confirmed_cells(self) -> list[tuple[float, float]]:
        """The centres of every confirmed cell (for reports and tests)."""
        return [self.centre(cell) for cell in sorted(self._confirmed)]


def _block_keys(k0: int, k1: int, l0: int, l1: int) -> list[tuple[int, int]]:
    """The coarse blocks of the rectangle of block columns k0..k1 and rows l0..l1."""
    return [(k, m) for k in range(k0, k1 + 1) for m in range(l0, l1 + 1)]
