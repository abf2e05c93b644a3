"""The certainty grid VFH+ stage 1 reads: a rolling, vehicle-centred histogram grid fed by pings.

World cell (I, J) covers x in [I, I + 1) * cell_m east and y in [J, J + 1) * cell_m north. The
grid keeps the ``cells`` x ``cells`` world cells around the vehicle; cell (I, J) is stored at
``certainty[I mod cells, J mod cells]``, so an obstacle stays where it is in the world while the
vehicle moves and re-centring never copies memory: only the strips that leave the grid on one
side (and enter on the other) are cleared. A 2 km survey costs the same ``cells^2`` bytes as a
20 m one.

Updates (Borenstein and Koren's HIMM rule, as VFH+ uses it), per RANGES message:

* the cell of an echo goes up by ``echo_increment``, to ``certainty_max``; with a beam of
  non-zero width (``beam_width_deg``, from B1's HELLO), every cell on the beam's arc at the
  echo's range does, once (Moravec and Elfes' sonar model: the echo came from somewhere on that
  arc);
* every cell a beam crosses before its echo goes down by ``free_decrement``, to 0; under a wide
  beam (with ``cone_clear_tol_m``) so does every cell wholly inside its cone nearer than the echo
  less that tolerance, once (the cone before the nearest return is water);
* a no-echo beam (range ``max_range_m + 1``) goes down along its whole ``max_range_m``;
* an unknown range (65535) is skipped.

A cell at or above ``confirmed_certainty`` (two echoes' worth) is *confirmed*: free beams never
take it below that level again. Under a wide beam only a cell where some echo most likely came
from is (:func:`place_echoes`: the axis, narrowed by the pings either side of it in a
fan, as B1's ``controller_b1.arcecho`` does for its maps). Seafloor obstacles do not move, and
without this floor the tip of a sharp corner is forgotten: beams of a 1 deg sweep that pass the
tip by a few centimetres cross its 0.5 m cell without an echo, each taking one away, until VFH+
no longer sees the corner and steers the vehicle into it. A single spurious echo (one increment,
below the level) still fades.

All decrements of one message are applied before its increments. Both kinds saturate (at 0 and
at the cap), and applying them in two phases makes the result independent of the order of the
beams; it also means a grazing beam cannot erase an echo that another beam of the same sweep
has just put into a cell.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from avoider_b2.rolling import as_float32, clear_moved
from controller_b1.arcecho import RANGE_TOL_M, STATION_M
from protocol.messages import UNKNOWN_RANGE_M

# Constants the kernels below compile in. They are defined here rather than imported from
# another of our modules because numba's cache only notices changes to this file (65535 for
# "unknown" is the protocol's fixed MAVLink value, the same in every version).
_INF = math.inf
_MARGIN = 1e-6
DEG2RAD = math.pi / 180.0


@numba.njit(cache=True, error_model="numpy")
def _lower(
    grid: np.ndarray, si: int, sj: int, decrement: int, marks: np.ndarray, stamp: int
) -> None:
    if stamp > 0:
        if marks[si, sj] == stamp:
            return
        marks[si, sj] = stamp
    value = int(grid[si, sj]) - decrement
    grid[si, sj] = value if value > 0 else 0


@numba.njit(cache=True, error_model="numpy")
def _walk(
    grid: np.ndarray,
    start_i: int,
    start_j: int,
    start_si: int,
    start_sj: int,
    ux: float,
    uy: float,
    sx: float,
    sy: float,
    length: float,
    through_end: bool,
    decrement: int,
    marks: np.ndarray,
    stamp: int,
) -> tuple[int, int]:
    """Walk one beam from (``ux``, ``uy``) along (``sx``, ``sy``) for ``length`` (grid-relative
    cell units; the start cell is (``start_i``, ``start_j``), stored at [``start_si``,
    ``start_sj``]), decrementing every cell it leaves before ``length`` (and the last one too when
    ``through_end``). Returns the grid-relative cell holding the end point, or (-1, -1) when the
    beam leaves the grid first. With ``stamp`` > 0 a cell whose ``marks`` entry already holds
    ``stamp`` is left alone and every cell lowered is marked, so that the cone's clearing
    (:func:`_clear_cone`) does not lower the axis's cells a second time (``stamp`` 0: no marks,
    the thin beam's walk).

    Amanatides and Woo's traversal. The parameter t at which the beam crosses each cell boundary
    is computed afresh as (boundary - start) * (1 / direction) instead of being accumulated, so
    the numpy reference reproduces every step exactly. A beam through a cell corner steps both
    ways at once.
    """
    n = grid.shape[0]
    i = start_i
    j = start_j
    si = start_si
    sj = start_sj
    step_i = 1 if sx > 0.0 else -1
    step_j = 1 if sy > 0.0 else -1
    bx = i + 1 if sx > 0.0 else i
    by = j + 1 if sy > 0.0 else j
    inv_x = 1.0 / sx if sx != 0.0 else 0.0
    inv_y = 1.0 / sy if sy != 0.0 else 0.0
    tx = (bx - ux) * inv_x if sx != 0.0 else _INF
    ty = (by - uy) * inv_y if sy != 0.0 else _INF
    # A beam whose end point lies inside the grid never leaves it (the grid is convex), so
    # its cells need no bounds check: the common case of a 15 m sonar in a 64 m grid. The
    # margin keeps an end point on the grid's edge, where rounding could step the walk out,
    # on the checked path below.
    end_x = ux + sx * length
    end_y = uy + sy * length
    if _MARGIN <= end_x <= n - _MARGIN and _MARGIN <= end_y <= n - _MARGIN:
        while True:
            last = tx > length and ty > length
            if decrement > 0 and (through_end or not last):
                _lower(grid, si, sj, decrement, marks, stamp)
            if last:
                return i, j
            if tx <= ty:
                cross_y = ty <= tx
                i += step_i
                bx += step_i
                tx = (bx - ux) * inv_x
                si += step_i
                if si == n:
                    si = 0
                elif si < 0:
                    si = n - 1
                if not cross_y:
                    continue
            j += step_j
            by += step_j
            ty = (by - uy) * inv_y
            sj += step_j
            if sj == n:
                sj = 0
            elif sj < 0:
                sj = n - 1
    while 0 <= i < n and 0 <= j < n:
        last = tx > length and ty > length
        if decrement > 0 and (through_end or not last):
            _lower(grid, si, sj, decrement, marks, stamp)
        if last:
            return i, j
        cross_x = tx <= ty
        cross_y = ty <= tx
        if cross_x:
            i += step_i
            bx += step_i
            tx = (bx - ux) * inv_x
            si += step_i
            if si == n:
                si = 0
            elif si < 0:
                si = n - 1
        if cross_y:
            j += step_j
            by += step_j
            ty = (by - uy) * inv_y
            sj += step_j
            if sj == n:
                sj = 0
            elif sj < 0:
                sj = n - 1
    return -1, -1


@numba.njit(cache=True, error_model="numpy")
def _raise(grid: np.ndarray, si: int, sj: int, increment: int, cap: int) -> None:
    value = int(grid[si, sj]) + increment
    grid[si, sj] = value if value < cap else cap


@numba.njit(cache=True, error_model="numpy")
def _raise_arc(
    grid: np.ndarray,
    oxm: int,
    oym: int,
    ux: float,
    uy: float,
    bearing_deg: float,
    range_cells: float,
    half_width_deg: float,
    centre_i: int,
    centre_j: int,
    increment: int,
    cap: int,
    marks: np.ndarray,
    stamp: int,
) -> bool:
    """Raise every grid cell on the beam's arc at ``range_cells`` from the vehicle, from
    ``bearing_deg - half_width_deg`` to ``bearing_deg + half_width_deg``, once each: the
    sonar model of Moravec and Elfes, where an echo says only that something lies somewhere on
    that arc. The arc is sampled at most half a cell apart; ``marks[si, sj] == stamp`` says a
    cell was raised already for this ping (so a cell the arc re-enters is raised once).
    (``centre_i``, ``centre_j``) is the cell the beam's own walk ended in (-1: outside the
    grid), raised like the others. Returns whether any cell of the arc lay inside the grid."""
    n = grid.shape[0]
    landed = False
    if centre_i >= 0:
        si = (oxm + centre_i) % n
        sj = (oym + centre_j) % n
        marks[si, sj] = stamp
        _raise(grid, si, sj, increment, cap)
        landed = True
    half = half_width_deg * DEG2RAD
    samples = math.ceil(2.0 * half * range_cells / 0.5) + 1
    theta0 = bearing_deg * DEG2RAD - half
    dtheta = 2.0 * half / (samples - 1) if samples > 1 else 0.0
    for k in range(samples):
        theta = theta0 + k * dtheta
        i = math.floor(ux + range_cells * math.sin(theta))
        j = math.floor(uy + range_cells * math.cos(theta))
        if not (0 <= i < n and 0 <= j < n):
            continue
        si = (oxm + i) % n
        sj = (oym + j) % n
        if marks[si, sj] == stamp:
            continue
        marks[si, sj] = stamp
        _raise(grid, si, sj, increment, cap)
        landed = True
    return landed


@numba.njit(cache=True, error_model="numpy")
def _inside_cone(
    x: float, y: float, ux: float, uy: float, sx: float, sy: float, cos2: float, reach2: float
) -> bool:
    """Whether the point (``x``, ``y``) lies in the cone from (``ux``, ``uy``) along (``sx``,
    ``sy``) of half-angle acos(sqrt(``cos2``)), within sqrt(``reach2``) (cell units)."""
    vx = x - ux
    vy = y - uy
    d2 = vx * vx + vy * vy
    if d2 > reach2:
        return False
    dot = vx * sx + vy * sy
    return dot >= 0.0 and dot * dot >= d2 * cos2


@numba.njit(cache=True, error_model="numpy")
def _clear_cone(
    grid: np.ndarray,
    oxm: int,
    oym: int,
    ux: float,
    uy: float,
    bearing_deg: float,
    half_width_deg: float,
    length: float,
    decrement: int,
    marks: np.ndarray,
    stamp: int,
) -> None:
    """Lower every cell lying wholly inside the beam's cone nearer than ``length`` (cell units)
    by ``decrement``, skipping the cells ``marks`` holds ``stamp`` for (the axis lowered them).

    The sounder answers with the nearest return anywhere in its beam, so the cone before the
    echo is water, not only its axis (Moravec and Elfes' sonar model: the arc is where the echo
    may be, the sector before it is empty). The arc of a wall seen obliquely lies partly in the
    water before it; lowered by the axis alone, those cells outlived the pings that showed them
    clear and closed an 8.7 m passage between a corner and a post to VFH+. Only whole cells:
    a cell the cone's edge cuts may hold an obstacle beside the cone, such as a thin wall's
    tip that beams pass by (the cone is convex, so a cell is inside when its four corners
    are)."""
    if length <= 0.0:
        return
    n = grid.shape[0]
    half = half_width_deg * DEG2RAD
    theta = bearing_deg * DEG2RAD
    sx = math.sin(theta)
    sy = math.cos(theta)
    cos_half = math.cos(half)
    cos2 = cos_half * cos_half
    reach2 = length * length
    # The box of the apex, both edges' ends and the axis's end, grown by the arc's bulge.
    lo_x = min(ux, ux + length * sx)
    hi_x = max(ux, ux + length * sx)
    lo_y = min(uy, uy + length * sy)
    hi_y = max(uy, uy + length * sy)
    for side in (-1.0, 1.0):
        ex = ux + length * math.sin(theta + side * half)
        ey = uy + length * math.cos(theta + side * half)
        lo_x = min(lo_x, ex)
        hi_x = max(hi_x, ex)
        lo_y = min(lo_y, ey)
        hi_y = max(hi_y, ey)
    bulge = length * (1.0 - cos_half) + 1.0
    i_lo = max(0, math.floor(lo_x - bulge))
    i_hi = min(n - 1, math.floor(hi_x + bulge))
    j_lo = max(0, math.floor(lo_y - bulge))
    j_hi = min(n - 1, math.floor(hi_y + bulge))
    for i in range(i_lo, i_hi + 1):
        for j in range(j_lo, j_hi + 1):
            if not (
                _inside_cone(i, j, ux, uy, sx, sy, cos2, reach2)
                and _inside_cone(i + 1, j, ux, uy, sx, sy, cos2, reach2)
                and _inside_cone(i, j + 1, ux, uy, sx, sy, cos2, reach2)
                and _inside_cone(i + 1, j + 1, ux, uy, sx, sy, cos2, reach2)
            ):
                continue
            si = oxm + i
            if si >= n:
                si -= n
            sj = oym + j
            if sj >= n:
                sj -= n
            _lower(grid, si, sj, decrement, marks, stamp)


@numba.njit(cache=True, error_model="numpy")
def fuse_pings(
    grid: np.ndarray,
    ox: int,
    oy: int,
    ux: float,
    uy: float,
    cell_m: float,
    bearings_deg: np.ndarray,
    ranges_m: np.ndarray,
    max_range_m: float,
    increment: int,
    decrement: int,
    cap: int,
    trig: np.ndarray,
    ends: np.ndarray,
    fan: bool,
    fan_start_deg: float,
    fan_step_deg: float,
    half_width_deg: float,
    marks: np.ndarray,
    stamp: int,
    clear_marks: np.ndarray,
    cone_clear_tol_m: float,
) -> int:
    """Fuse one message's pings into the certainty grid (stage 1's input; see the module docs).

    ``grid`` is the rolling storage whose lower-left world cell is (``ox``, ``oy``); the vehicle
    is at (``ux``, ``uy``) cells from that corner. ``ranges_m`` (float32, metres;
    > ``max_range_m`` = no echo; 65535 = unknown) holds one ping each; their bearings (world,
    clockwise from north) are ``bearings_deg`` or, with ``fan``, ``fan_start_deg + p *
    fan_step_deg`` (RANGES' two forms, fused in one call either way). Returns the number of
    echoes that landed inside the grid.

    ``half_width_deg`` is half the sounder's beam width: 0 raises the one cell where the beam's
    ray ends (the paper's model); more raises every cell on the beam's arc at the echo's range
    (:func:`_raise_arc`; ``marks`` is its int64[n, n] workspace and ``stamp`` the first unused
    stamp, one per ping). The cells the ray crosses before its echo go down either way; under
    a wide beam with ``cone_clear_tol_m`` >= 0 so do the cells wholly inside its cone nearer
    than the echo less that tolerance, once each (:func:`_clear_cone`; ``clear_marks`` is its
    workspace, stamped like ``marks``).

    ``trig`` (float64[>= pings, 3]: bearing, sin, cos) remembers each ping slot's direction: a
    sweep pattern repeats from message to message, so the sine and cosine are reused when the
    bearing is the same as last time (start it with NaN bearings). ``ends`` (int64[>= pings, 2])
    is workspace.
    """
    n = grid.shape[0]
    pings = ranges_m.shape[0]
    max_cells = max_range_m / cell_m
    oxm = ox % n
    oym = oy % n
    i0 = math.floor(ux)
    j0 = math.floor(uy)
    si0 = (oxm + i0) % n
    sj0 = (oym + j0) % n
    cone = half_width_deg > 0.0 and cone_clear_tol_m >= 0.0 and decrement > 0
    for p in range(pings):
        r = ranges_m[p]
        ends[p, 0] = -2  # not an echo
        if r == UNKNOWN_RANGE_M:
            continue
        bearing = fan_start_deg + p * fan_step_deg if fan else float(bearings_deg[p])
        if trig[p, 0] != bearing:
            theta = bearing * DEG2RAD
            trig[p, 0] = bearing
            trig[p, 1] = math.sin(theta)
            trig[p, 2] = math.cos(theta)
        sx = trig[p, 1]
        sy = trig[p, 2]
        mark = stamp + p if cone else 0
        echo = r <= max_range_m
        length = r / cell_m if echo else max_cells
        i, j = _walk(
            grid, i0, j0, si0, sj0, ux, uy, sx, sy, length, not echo, decrement, clear_marks, mark
        )
        if cone:
            clear = (r - cone_clear_tol_m) / cell_m if echo else max_cells
            _clear_cone(
                grid, oxm, oym, ux, uy, bearing, half_width_deg, clear, decrement, clear_marks, mark
            )
        if echo:
            ends[p, 0] = i  # -1: an echo whose ray's end lies outside the grid
            ends[p, 1] = j
    landed = 0
    for p in range(pings):
        i = ends[p, 0]
        if half_width_deg > 0.0:
            if i == -2:
                continue
            if _raise_arc(
                grid,
                oxm,
                oym,
                ux,
                uy,
                trig[p, 0],
                ranges_m[p] / cell_m,
                half_width_deg,
                i,
                ends[p, 1],
                increment,
                cap,
                marks,
                stamp + p,
            ):
                landed += 1
            continue
        if i < 0:
            continue
        si = oxm + i
        if si >= n:
            si -= n
        sj = oym + ends[p, 1]
        if sj >= n:
            sj -= n
        _raise(grid, si, sj, increment, cap)
        landed += 1
    return landed


@numba.njit(cache=True, error_model="numpy")
def place_echoes(
    seq: np.ndarray,
    first: int,
    max_range_m: float,
    half_deg: float,
    cell_m: float,
    ox: int,
    oy: int,
    placed: np.ndarray,
) -> None:
    """Mark in ``placed`` the cell each echo of pings ``first`` .. n - 2 of ``seq`` most likely
    came from (rows x, y, bearing, range; ping i's neighbours are pings i - 1 and i + 1).

    A neighbour taken within ``STATION_M`` whose cone overlaps this one and met nothing as near
    (``RANGE_TOL_M``; both B1's, from ``controller_b1.arcecho``) leaves the rest of the cone; of
    that, a single neighbour that met something nearer points to the edge on its side; otherwise
    the middle is taken. The rule of
    ``controller_b1.arcecho.placed_bearing_deg``, which the tests hold it to."""
    n = seq.shape[0]
    cells = placed.shape[0]
    for i in range(first, n - 1):
        r = seq[i, 3]
        if not r <= max_range_m:
            continue  # no echo, unknown, or not a number
        lo, hi = -half_deg, half_deg
        nearer, edge = 0, 0.0
        for j in (i - 1, i + 1):
            if j < 0:
                continue
            rj = seq[j, 3]
            if rj != rj or rj == UNKNOWN_RANGE_M:
                continue
            if math.hypot(seq[j, 0] - seq[i, 0], seq[j, 1] - seq[i, 1]) > STATION_M:
                continue
            offset = (seq[j, 2] - seq[i, 2] + 180.0) % 360.0 - 180.0
            if not 1e-6 < abs(offset) < 2.0 * half_deg:
                continue
            if rj > max_range_m or rj > r + RANGE_TOL_M:
                # The other cone, offset - half .. offset + half, is clear at this range.
                if offset > 0.0:
                    hi = min(hi, offset - half_deg)
                else:
                    lo = max(lo, offset + half_deg)
            elif rj < r - RANGE_TOL_M:
                nearer += 1
                edge = 1.0 if offset > 0.0 else -1.0
        psi = 0.0
        if lo <= hi:
            psi = (hi if edge > 0.0 else lo) if nearer == 1 else 0.5 * (lo + hi)
        a = math.radians(seq[i, 2] + psi)
        ci = math.floor((seq[i, 0] + r * math.sin(a)) / cell_m)
        cj = math.floor((seq[i, 1] + r * math.cos(a)) / cell_m)
        if ox <= ci < ox + cells and oy <= cj < oy + cells:
            placed[ci % cells, cj % cells] = 1


class CertaintyGrid:
    """A rolling certainty grid centred on the vehicle (see the module docstring).

    The grid is anchored on the first pose it sees; every :meth:`fuse` and :meth:`recentre`
    then moves it so that the vehicle's cell is cell (cells // 2, cells // 2) of the grid.
    """

    def __init__(
        self,
        cell_m: float = 0.5,
        cells: int = 128,
        echo_increment: int = 3,
        free_decrement: int = 1,
        certainty_max: int = 15,
        confirmed_certainty: int = 0,
        beam_width_deg: float = 0.0,
        cone_clear_tol_m: float | None = None,
    ) -> None:
        if not 0.0 <= beam_width_deg <= 90.0:
            raise ValueError(f"beam_width_deg: must be in [0, 90], got {beam_width_deg}")
        if not cell_m > 0.0:
            raise ValueError(f"cell_m: must be > 0, got {cell_m}")
        if cells < 1:
            raise ValueError(f"cells: must be >= 1, got {cells}")
        if not 1 <= certainty_max <= 255:
            raise ValueError(f"certainty_max: must be in 1-255, got {certainty_max}")
        self.cell_m = float(cell_m)
        self.cells = int(cells)
        self.echo_increment = int(echo_increment)
        self.free_decrement = int(free_decrement)
        self.certainty_max = int(certainty_max)
        if not 0 <= confirmed_certainty <= certainty_max:
            raise ValueError(
                f"confirmed_certainty: must be in 0-{certainty_max}, got {confirmed_certainty}"
            )
        self.confirmed_certainty = int(confirmed_certainty)
        self.certainty = np.zeros((self.cells, self.cells), np.uint8)
        self.ox: int | None = None
        self.oy: int | None = None
        self.beam_width_deg = float(beam_width_deg)
        self._trig = np.full((0, 3), np.nan)
        self._ends = np.zeros((0, 2), np.int64)
        # The arc's once-per-ping marks (see _raise_arc); a stamp is never reused, so the
        # marks are never cleared.
        self._marks = np.zeros((self.cells, self.cells), np.int64)
        self._stamp = 1
        # Under a wide beam, its cone nearer than the echo less this is lowered (_clear_cone);
        # None: only the axis, as for a thin beam.
        if cone_clear_tol_m is not None and not 0.0 <= cone_clear_tol_m <= 15.0:
            raise ValueError(
                f"cone_clear_tol_m: must be in [0, 15] or None, got {cone_clear_tol_m}"
            )
        self.cone_clear_tol_m = cone_clear_tol_m
        self._clear_marks = np.zeros((self.cells, self.cells), np.int64)
        # Under a beam of non-zero width, the cells where some echo most likely came from
        # (place_echoes): only they are held at the confirmed level (see fuse).
        self.placed = np.zeros((self.cells, self.cells), np.uint8)
        # The last two pings fused (x, y, bearing, range): a ping is placed once the one after
        # it is known.
        self._tail = np.zeros((0, 4))
        self._no_bearings = np.zeros(0, np.float32)

    def world_cell(self, x_m: float, y_m: float) -> tuple[int, int]:
        """The world cell (I, J) holding the point (``x_m``, ``y_m``)."""
        return math.floor(x_m / self.cell_m), math.floor(y_m / self.cell_m)

    def recentre(self, x_m: float, y_m: float) -> None:
        """Move the grid so the vehicle at (``x_m``, ``y_m``) sits in its centre cell, forgetting
        the cells that fall out of it."""
        i, j = self.world_cell(x_m, y_m)
        ox, oy = i - self.cells // 2, j - self.cells // 2
        if self.ox is not None and self.oy is not None and (ox, oy) != (self.ox, self.oy):
            clear_moved(self.certainty, self.ox, self.oy, ox, oy)
            if self.beam_width_deg > 0.0:
                clear_moved(self.placed, self.ox, self.oy, ox, oy)
        self.ox, self.oy = ox, oy

    def fuse(
        self,
        x_m: float,
        y_m: float,
        bearings_deg: object,
        ranges_m: object,
        max_range_m: float,
        fan: tuple[float, float] | None = None,
    ) -> int:
        """Fuse pings taken at (``x_m``, ``y_m``); returns how many echoes landed in the grid.

        The bearings are ``bearings_deg`` (one per range) or, when ``fan`` is (start, step),
        ``start + i * step`` for ping i, and ``bearings_deg`` is ignored."""
        self.recentre(x_m, y_m)
        ranges = as_float32(ranges_m)
        if fan is None:
            bearings = as_float32(bearings_deg)
            if bearings.shape != ranges.shape:
                raise ValueError(f"{ranges.shape[0]} ranges for {bearings.shape[0]} bearings")
            start, step = 0.0, 0.0
        else:
            bearings = self._no_bearings
            start, step = float(fan[0]), float(fan[1])
        assert self.ox is not None and self.oy is not None
        pings = ranges.shape[0]
        if self._trig.shape[0] < pings:
            self._trig = np.full((pings, 3), np.nan)
            self._ends = np.zeros((pings, 2), np.int64)
        stamp = self._stamp
        self._stamp += pings
        confirmed = self.confirmed_certainty
        cone = self.beam_width_deg > 0.0
        held = self.certainty >= confirmed if confirmed else None
        if held is not None and cone:
            # An arc's cells are where the echo may have come from; only a cell some echo was
            # placed in is known to hold the obstacle. Held for good, the other arc cells, and
            # the axis of a beam that met an oblique wall at its edge, would keep the water in
            # front of the wall as a wall.
            np.logical_and(held, self.placed, out=held)
        landed = int(
            fuse_pings(
                self.certainty,
                int(self.ox),
                int(self.oy),
                float(x_m / self.cell_m - self.ox),
                float(y_m / self.cell_m - self.oy),
                self.cell_m,
                bearings,
                ranges,
                float(max_range_m),
                self.echo_increment,
                self.free_decrement,
                self.certainty_max,
                self._trig,
                self._ends,
                fan is not None,
                start,
                step,
                0.5 * self.beam_width_deg,
                self._marks,
                stamp,
                self._clear_marks,
                -1.0 if self.cone_clear_tol_m is None else self.cone_clear_tol_m,
            )
        )
        if held is not None:
            np.maximum(self.certainty, confirmed, out=self.certainty, where=held)
        if cone and confirmed:
            if fan is not None:
                bearings = np.mod(start + step * np.arange(pings), 360.0)
            self._place(x_m, y_m, bearings, ranges, max_range_m)
        return landed

    def _place(
        self, x_m: float, y_m: float, bearings: np.ndarray, ranges: np.ndarray, max_range_m: float
    ) -> None:
        """Mark the cells the echoes most likely came from (:func:`place_echoes`), each ping's
        once the one after it is known: the last ping waits for the next message."""
        tail = self._tail
        seq = np.empty((tail.shape[0] + ranges.shape[0], 4))
        seq[: tail.shape[0]] = tail
        batch = seq[tail.shape[0] :]
        batch[:, 0], batch[:, 1] = x_m, y_m
        batch[:, 2], batch[:, 3] = bearings, ranges
        self._tail = seq[-2:].copy()
        # With two pings kept, the first was placed already and only lends its range.
        first = 1 if tail.shape[0] == 2 else 0
        assert self.ox is not None and self.oy is not None
        place_echoes(
            seq,
            first,
            float(max_range_m),
            0.5 * self.beam_width_deg,
            self.cell_m,
            int(self.ox),
            int(self.oy),
            self.placed,
        )

    def certainty_at(self, x_m: float, y_m: float) -> int:
        """The certainty of the cell holding (``x_m``, ``y_m``); 0 outside the grid."""
        if self.ox is None or self.oy is None:
            return 0
        i, j = self.world_cell(x_m, y_m)
        if not (0 <= i - self.ox < self.cells and 0 <= j - self.oy < self.cells):
            return 0
        return int(self.certainty[i % self.cells, j % self.cells])

    def region(self) -> np.ndarray:
        """A copy of the grid in world order: ``region()[u, v]`` is world cell (ox + u, oy + v)."""
        if self.ox is None or self.oy is None:
            return self.certainty.copy()
        return np.roll(self.certainty, (-self.ox % self.cells, -self.oy % self.cells), axis=(0, 1))

    def window_origin(
        self, x_m: float, y_m: float, window_cells: int
    ) -> tuple[int, int, float, float]:
        """The ``window_cells`` window centred on the vehicle at (``x_m``, ``y_m``): the world
        cell (I0, J0) of its lower-left corner and the vehicle in window cell units (px, py).

        The storage holds world cell (I0, J0) at ``certainty[I0 % cells, J0 % cells]``, which is
        how :func:`avoider_b2.vfh.gather_active` reads it.
        """
        half = window_cells // 2
        fx, fy = x_m / self.cell_m, y_m / self.cell_m
        i, j = math.floor(fx), math.floor(fy)
        return i - half, j - half, fx - i + half, fy - j + half

    def window(self, x_m: float, y_m: float, window_cells: int) -> tuple[np.ndarray, float, float]:
        """A copy of the active window around (``x_m``, ``y_m``) as a plain array
        (``[u, v]`` = u cells east, v north of its lower-left cell) with the vehicle's (px, py)
        in window cell units; cells outside the grid read 0."""
        i0, j0, px, py = self.window_origin(x_m, y_m, window_cells)
        out = np.zeros((window_cells, window_cells), np.uint8)
        if self.ox is None or self.oy is None:
            return out, px, py
        row0, col0 = i0 - self.ox, j0 - self.oy
        region = self.region()
        u0, v0 = max(0, -row0), max(0, -col0)
        u1 = min(window_cells, self.cells - row0)
        v1 = min(window_cells, self.cells - col0)
        if u1 > u0 and v1 > v0:
            out[u0:u1, v0:v1] = region[row0 + u0 : row0 + u1, col0 + v0 : col0 + v1]
        return out, px, py

    def occupied(self) -> list[tuple[float, float, int]]:
        """Every non-zero cell as (x_m, y_m of its centre, certainty), for plots and tests."""
        if self.ox is None or self.oy is None:
            return []
        us, vs = np.nonzero(self.region())
        region = self.region()
        return [
            (
                (self.ox + u + 0.5) * self.cell_m,
                (self.oy + v + 0.5) * self.cell_m,
                int(region[u, v]),
            )
            for u, v in zip(us.tolist(), vs.tolist(), strict=True)
        ]
