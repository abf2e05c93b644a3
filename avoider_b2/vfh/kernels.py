"""The compiled VFH+ kernels: every ``numba.njit(cache=True)`` function of stages 1-4.

They live in one file on purpose. numba's cache checks only the source file of the function it
loads, not the files of the functions it calls, so a kernel that calls into another file keeps
running the old callee after that file changes. With every kernel here, any edit invalidates all
of them together.

Units inside the kernels are cells (1 cell = ``cell_m`` metres) so that the paper's
m = c^2 (a - b d^2) and a - b ((w_s - 1)/2)^2 = 1 read as printed. Angles are degrees clockwise
from north; sector k is the direction k * alpha, alpha = 360 / n.
"""

from __future__ import annotations

import math

import numba
import numpy as np

RAD2DEG = 180.0 / math.pi
DEG2RAD = math.pi / 180.0


# --- angles --------------------------------------------------------------------------------------


@numba.njit(cache=True, error_model="numpy")
def wrap360(angle_deg: float) -> float:
    """``angle_deg`` in [0, 360). Float ``%`` can round a tiny negative up to exactly 360."""
    if 0.0 <= angle_deg < 360.0:
        return angle_deg + 0.0  # + 0.0 turns -0.0 into 0.0
    wrapped = angle_deg % 360.0
    if wrapped >= 360.0:
        return 0.0
    return wrapped + 0.0  # + 0.0 turns -0.0 into 0.0


@numba.njit(cache=True, error_model="numpy")
def wrap180(angle_deg: float) -> float:
    """``angle_deg`` in (-180, 180]: the signed turn, positive clockwise (to the right)."""
    if -180.0 < angle_deg <= 180.0:
        return angle_deg + 0.0
    # One turn either way, the common case of a difference of two angles in [0, 360); the
    # subtraction is exact there (Sterbenz), so it equals the general path below bit for bit.
    if 180.0 < angle_deg <= 540.0:
        return angle_deg - 360.0
    if -360.0 < angle_deg <= -180.0:
        return angle_deg + 360.0
    wrapped = wrap360(angle_deg)
    if wrapped > 180.0:
        return wrapped - 360.0
    return wrapped


@numba.njit(cache=True, error_model="numpy")
def angle_between(a_deg: float, b_deg: float) -> float:
    """The paper's Delta(a, b): the unsigned wrapped difference of two directions, in [0, 180]."""
    return abs(wrap180(a_deg - b_deg))


# --- stage 1: active window and primary polar histogram -------------------------------------------

MAGNITUDE_QUANTUM = 1024.0
"""Magnitudes are summed as integers of 1/1024: the sum is then exact and independent of the
order of the cells, so the difference-array histogram below equals a direct per-sector sum to
the last bit (the numpy reference checks this sector for sector)."""


@numba.njit(cache=True, error_model="numpy")
def gather_active(
    grid: np.ndarray,
    row0: int,
    col0: int,
    size: int,
    px_cells: float,
    py_cells: float,
    radius_cells: float,
    out_dx: np.ndarray,
    out_dy: np.ndarray,
    out_c: np.ndarray,
) -> int:
    """The active window: occupied cells within ``radius_cells`` of the vehicle (stage 1's input).

    ``grid`` is a square certainty array read with wrap-around (the rolling grid's storage, or a
    plain window with ``row0 = col0 = 0``); ``grid[i, j]`` is the cell i columns east and j rows
    north. The window is ``size`` x ``size`` cells whose lower-left cell is ``grid[row0, col0]``;
    the vehicle is at (``px_cells``, ``py_cells``) in window cell units (cell (u, v) has its
    centre at (u + 0.5, v + 0.5)). Only the disc d <= radius = (w_s - 1)/2 is active: the
    square's corners would see sqrt(2) further along the diagonals, and there
    a - b d^2 < 1 (negative for a > 2).

    Writes each active cell's offset from the vehicle (``out_dx`` east, ``out_dy`` north, cells)
    and certainty ``out_c``, in order of u then v; returns how many there are. Allocates nothing.
    """
    n_grid = grid.shape[0]
    r2 = radius_cells * radius_cells
    count = 0
    gi = row0 % n_grid
    gj0 = col0 % n_grid
    wrap_v = n_grid - gj0  # window rows v >= wrap_v are stored from column 0 again
    for u in range(size):
        dx = u + 0.5 - px_cells
        dx2 = dx * dx
        if dx2 <= r2:
            # Two contiguous stretches of the storage row, so the scan has no wrap test per
            # cell (a plain scan of the column beats clipping it to the disc's chord).
            for stretch in range(2):
                if stretch == 0:
                    v_lo, v_hi, shift = 0, min(size, wrap_v), gj0
                else:
                    v_lo, v_hi, shift = max(0, wrap_v), size, gj0 - n_grid
                for v in range(v_lo, v_hi):
                    c = grid[gi, v + shift]
                    if c != 0:
                        dy = v + 0.5 - py_cells
                        if dx2 + dy * dy <= r2:
                            out_dx[count] = dx
                            out_dy[count] = dy
                            out_c[count] = c
                            count += 1
        gi += 1
        if gi == n_grid:
            gi = 0
    return count


@numba.njit(cache=True, error_model="numpy")
def primary_histogram(
    dx: np.ndarray,
    dy: np.ndarray,
    certainty: np.ndarray,
    count: int,
    a: float,
    b: float,
    r_rs_cells: float,
    scratch: np.ndarray,
    out: np.ndarray,
) -> None:
    """VFH+ stage 1, the primary polar histogram H^P (paper eqs. 1-4).

    For each active cell (offset ``dx``, ``dy`` in cells, certainty c):

    * beta = atan2(dx, dy): its direction, degrees clockwise from north (eq. 1 in our frame);
    * m = c^2 (a - b d^2), d in cells (eq. 2);
    * gamma = asin(r_rs / d) (eq. 3), r_rs = r_r + d_s in cells; when d <= r_rs the vehicle is
      inside the enlarged cell and gamma is 90 deg: every direction with a component towards
      the cell is blocked by it;
    * m is added to every sector k with k * alpha in [beta - gamma, beta + gamma] (eq. 4). A
      sector direction outside that interval passes the cell by more than r_rs, so at a coarse
      alpha a far cell may fall between two sector directions and block neither.

    ``out`` (float64[n]) receives H^P (n = len(out), alpha = 360 / n); ``scratch`` is int64[n + 1]
    workspace. Each cell costs O(1) (a difference array over the sectors, in whole 1/1024 units
    of m so the result is exact), then one pass over the sectors.
    """
    n = out.shape[0]
    alpha = 360.0 / n
    for k in range(n + 1):
        scratch[k] = 0
    everywhere = 0
    for i in range(count):
        d2 = dx[i] * dx[i] + dy[i] * dy[i]
        c = float(certainty[i])
        m_q = math.floor(c * c * (a - b * d2) * MAGNITUDE_QUANTUM + 0.5)
        d = math.sqrt(d2)
        beta = math.atan2(dx[i], dy[i]) * RAD2DEG
        gamma = 90.0 if d <= r_rs_cells else math.asin(r_rs_cells / d) * RAD2DEG
        lo = math.ceil((beta - gamma) / alpha)
        hi = math.floor((beta + gamma) / alpha)
        if hi < lo:
            continue
        if hi - lo + 1 >= n:
            everywhere += m_q
            continue
        # |beta| <= 180 and gamma <= 90 keep lo and hi within one turn of [0, n).
        lo_k = lo + n if lo < 0 else lo
        hi_k = hi + n if hi < 0 else hi
        scratch[lo_k] += m_q
        scratch[hi_k + 1] -= m_q
        if lo_k > hi_k:
            scratch[0] += m_q
    total = everywhere
    for k in range(n):
        total += scratch[k]
        out[k] = total / MAGNITUDE_QUANTUM


# --- stage 2: binary polar histogram --------------------------------------------------------------


@numba.njit(cache=True, error_model="numpy")
def binary_histogram(
    primary: np.ndarray, previous: np.ndarray, tau_low: float, tau_high: float, out: np.ndarray
) -> None:
    """VFH+ stage 2 (paper section 2.2, second stage): threshold H^P with hysteresis.

    ``primary[k]`` is sector k's obstacle density H^P_k; ``previous`` is the last H^B (uint8,
    1 = blocked). H^P_k > tau_high blocks the sector, H^P_k < tau_low frees it, and anything in
    [tau_low, tau_high] keeps ``previous[k]``. (The paper prints the second rule as
    H^P > tau_low, which would free every dense sector; Ulrich and Borenstein's original reads
    H^P < tau_low.) A session starts with every sector free, as MATLAB's controllerVFH does:
    the first decision blocks only on evidence above tau_high.

    Writes H^B into ``out`` (uint8[n]); ``out`` may be ``previous`` itself.
    """
    for k in range(primary.shape[0]):
        density = primary[k]
        if density > tau_high:
            out[k] = 1
        elif density < tau_low:
            out[k] = 0
        else:
            out[k] = previous[k]


# --- stage 3: masked polar histogram --------------------------------------------------------------


@numba.njit(cache=True, error_model="numpy")
def turning_limits(
    dx: np.ndarray,
    dy: np.ndarray,
    certainty: np.ndarray,
    count: int,
    heading_deg: float,
    r_right_cells: float,
    r_left_cells: float,
    r_rs_cells: float,
    min_certainty: float,
) -> tuple[float, float]:
    """VFH+ stage 3, the limit angles phi_r and phi_l (Ulrich and Borenstein 1998, eqs. 8-9).

    The vehicle at heading theta follows circles of radius ``r_right_cells`` / ``r_left_cells``
    (speed over yaw rate) whose centres are that far to its right / left. An active cell with
    c >= ``min_certainty`` (offset ``dx``, ``dy`` from the vehicle, cells) that lies to the right
    of theta and within r_right + r_rs of the right centre closes every direction further right,
    down to the rear; likewise on the left. phi_r is the nearest such cell's direction on the
    right, phi_l on the left.

    A radius of 0 means the AUH turns on the spot: it sweeps no arc, so that side closes nothing
    (stage 1's enlargement already keeps the vehicle's own disk r_rs clear of every cell).

    Returns (right_deg, left_deg): how far the vehicle may turn to each side, in (0, 180] degrees
    from ``heading_deg``; 180 when nothing closes that side.
    """
    right = 180.0
    left = 180.0
    if r_right_cells <= 0.0 and r_left_cells <= 0.0:
        return right, left
    theta = heading_deg * DEG2RAD
    cos_t = math.cos(theta)
    sin_t = math.sin(theta)
    right_cx = r_right_cells * cos_t
    right_cy = -r_right_cells * sin_t
    left_cx = -r_left_cells * cos_t
    left_cy = r_left_cells * sin_t
    reach_right = (r_right_cells + r_rs_cells) * (r_right_cells + r_rs_cells)
    reach_left = (r_left_cells + r_rs_cells) * (r_left_cells + r_rs_cells)
    for i in range(count):
        if certainty[i] < min_certainty:
            continue
        offset = wrap180(math.atan2(dx[i], dy[i]) * RAD2DEG - heading_deg)
        if r_right_cells > 0.0 and 0.0 < offset < right:
            ex = dx[i] - right_cx
            ey = dy[i] - right_cy
            if ex * ex + ey * ey < reach_right:
                right = offset
        if r_left_cells > 0.0 and 0.0 < -offset < left:
            ex = dx[i] - left_cx
            ey = dy[i] - left_cy
            if ex * ex + ey * ey < reach_left:
                left = -offset
    return right, left


@numba.njit(cache=True, error_model="numpy")
def masked_histogram(
    binary: np.ndarray, heading_deg: float, right_deg: float, left_deg: float, out: np.ndarray
) -> None:
    """VFH+ stage 3, the masked polar histogram H^M (Ulrich and Borenstein 1998, eq. 10).

    Sector k (direction k * alpha) stays free only if it is free in ``binary`` (H^B, uint8,
    1 = blocked) and the vehicle can turn to it: at most ``right_deg`` clockwise or ``left_deg``
    counter-clockwise of ``heading_deg`` (from :func:`turning_limits`); the direction straight
    behind is reachable by whichever side is open to 180. Everything else is blocked. With both
    limits at 180 nothing is masked. Writes H^M into ``out`` (uint8[n]).
    """
    n = binary.shape[0]
    alpha = 360.0 / n
    heading = wrap360(heading_deg)
    rear_closed = right_deg < 180.0 and left_deg < 180.0
    for k in range(n):
        # k * alpha and heading are both in [0, 360): one turn at most, written out (rather
        # than wrap180) so that the loop compiles to straight-line code; same values exactly.
        offset = k * alpha - heading
        if offset > 180.0:
            offset -= 360.0
        elif offset <= -180.0:
            offset += 360.0
        if offset == 180.0:
            closed = rear_closed
        elif offset >= 0.0:
            closed = offset > right_deg
        else:
            closed = -offset > left_deg
        out[k] = 1 if (binary[k] != 0 or closed) else 0


# --- stage 4: openings, candidates, cost ----------------------------------------------------------


@numba.njit(cache=True, error_model="numpy")
def _add_opening(
    first: int,
    last: int,
    alpha: float,
    target_deg: float,
    s_max: int,
    out_deg: np.ndarray,
    out_is_target: np.ndarray,
    count: int,
) -> int:
    """Append the candidates of the opening of free sectors ``first``..``last`` (unwrapped)."""
    width = last - first + 1
    if width < s_max:
        out_deg[count] = wrap360((first + last) * 0.5 * alpha)
        out_is_target[count] = 0
        return count + 1
    inset = s_max * 0.5
    out_deg[count] = wrap360((first + inset) * alpha)
    out_is_target[count] = 0
    out_deg[count + 1] = wrap360((last - inset) * alpha)
    out_is_target[count + 1] = 0
    count += 2
    into = wrap360(target_deg - first * alpha)
    if inset * alpha <= into <= (last - first - inset) * alpha:
        out_deg[count] = wrap360(target_deg)
        out_is_target[count] = 1
        count += 1
    return count


@numba.njit(cache=True, error_model="numpy")
def candidate_directions(
    masked: np.ndarray,
    target_deg: float,
    s_max: int,
    out_deg: np.ndarray,
    out_is_target: np.ndarray,
) -> int:
    """VFH+ stage 4, the candidate directions (Ulrich and Borenstein 1998, section 3.4).

    An opening is a run of free sectors of ``masked`` (H^M, uint8, 1 = blocked); a run that
    crosses 0/360 is one opening. Sector k is the direction k * alpha.

    * A narrow opening (fewer than ``s_max`` sectors) gives its centre.
    * A wide one gives its right and left borders moved s_max/2 sectors inwards, plus
      ``target_deg`` when the target lies between those two (the 1998 rule, which keeps the
      target at least s_max/2 sectors away from an obstacle's edge).
    * With no blocked sector at all the whole circle is open and the target is the only
      candidate.

    Writes the candidates (degrees in [0, 360)) into ``out_deg`` and 1 into ``out_is_target``
    for the target; returns how many. Openings are listed clockwise starting after the first
    blocked sector; each gives at most 3 candidates, so 3 n / 2 + 1 slots always suffice.
    """
    n = masked.shape[0]
    alpha = 360.0 / n
    first_blocked = -1
    for k in range(n):
        if masked[k] != 0:
            first_blocked = k
            break
    if first_blocked < 0:
        out_deg[0] = wrap360(target_deg)
        out_is_target[0] = 1
        return 1
    count = 0
    start = -1
    for step in range(1, n + 1):
        k = first_blocked + step
        if masked[k % n] == 0:
            if start < 0:
                start = k
        elif start >= 0:
            count = _add_opening(
                start, k - 1, alpha, target_deg, s_max, out_deg, out_is_target, count
            )
            start = -1
    return count


@numba.njit(cache=True, error_model="numpy")
def select_direction(
    candidates_deg: np.ndarray,
    count: int,
    target_deg: float,
    heading_deg: float,
    previous_deg: float,
    mu1: float,
    mu2: float,
    mu3: float,
) -> int:
    """VFH+ stage 4, the cost function (paper eq. 5): the index of the best candidate, or -1.

    g(c) = mu1 Delta(c, target) + mu2 Delta(c, heading) + mu3 Delta(c, previous), Delta the
    wrapped angle difference in degrees. ``previous_deg`` NaN (no previous direction: a new
    session, or the last answer was blocked) counts as the current heading. The lowest g wins;
    an exact tie goes to the smallest angle in [0, 360), so the answer never depends on the
    order of the candidates.
    """
    previous = heading_deg if math.isnan(previous_deg) else previous_deg
    best = -1
    best_cost = 0.0
    best_deg = 0.0
    for i in range(count):
        c = candidates_deg[i]
        cost = (
            mu1 * angle_between(c, target_deg)
            + mu2 * angle_between(c, heading_deg)
            + mu3 * angle_between(c, previous)
        )
        if best < 0 or cost < best_cost or (cost == best_cost and c < best_deg):
            best = i
            best_cost = cost
            best_deg = c
    return best


@numba.njit(cache=True, error_model="numpy")
def clear_to_target(
    dx: np.ndarray,
    dy: np.ndarray,
    active: int,
    target_dx_cells: float,
    target_dy_cells: float,
    clearance_cells: float,
) -> bool:
    """Whether the straight segment from the vehicle to the target (offsets in cells, east and
    north) passes at least ``clearance_cells`` from every active cell (stage 1's ``dx``, ``dy``
    for ``active`` cells: every occupied cell of the window, however weak)."""
    length2 = target_dx_cells * target_dx_cells + target_dy_cells * target_dy_cells
    clearance2 = clearance_cells * clearance_cells
    for k in range(active):
        qx, qy = dx[k], dy[k]
        t = 0.0
        if length2 > 0.0:
            t = min(1.0, max(0.0, (qx * target_dx_cells + qy * target_dy_cells) / length2))
        ex, ey = qx - t * target_dx_cells, qy - t * target_dy_cells
        if ex * ex + ey * ey < clearance2:
            return False
    return True


# --- stages 1-4 in one call ----------------------------------------------------------------------


@numba.njit(cache=True, error_model="numpy")
def decide_kernel(
    grid: np.ndarray,
    row0: int,
    col0: int,
    size: int,
    px_cells: float,
    py_cells: float,
    radius_cells: float,
    a: float,
    b: float,
    r_rs_cells: float,
    tau_low: float,
    tau_high: float,
    heading_deg: float,
    target_deg: float,
    previous_deg: float,
    r_right_cells: float,
    r_left_cells: float,
    mask_certainty: float,
    s_max: int,
    mu1: float,
    mu2: float,
    mu3: float,
    dx: np.ndarray,
    dy: np.ndarray,
    certainty: np.ndarray,
    scratch: np.ndarray,
    primary: np.ndarray,
    previous_binary: np.ndarray,
    binary: np.ndarray,
    masked: np.ndarray,
    candidates: np.ndarray,
    is_target: np.ndarray,
) -> tuple[int, int, int, float, float]:
    """VFH+ stages 1-4 on the active window (see each stage's docstring for the arguments).

    Returns (chosen candidate index or -1, candidate count, active cell count, right limit,
    left limit); the histograms are left in ``primary``, ``binary`` and ``masked``.
    """
    active = gather_active(
        grid, row0, col0, size, px_cells, py_cells, radius_cells, dx, dy, certainty
    )
    primary_histogram(dx, dy, certainty, active, a, b, r_rs_cells, scratch, primary)
    binary_histogram(primary, previous_binary, tau_low, tau_high, binary)
    right, left = turning_limits(
        dx,
        dy,
        certainty,
        active,
        heading_deg,
        r_right_cells,
        r_left_cells,
        r_rs_cells,
        mask_certainty,
    )
    masked_histogram(binary, heading_deg, right, left, masked)
    count = candidate_directions(masked, target_deg, s_max, candidates, is_target)
    best = select_direction(candidates, count, target_deg, heading_deg, previous_deg, mu1, mu2, mu3)
    return best, count, active, right, left
