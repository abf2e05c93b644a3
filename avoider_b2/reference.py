"""The same VFH+ as :mod:`avoider_b2.vfh` and :mod:`avoider_b2.grid`, in plain numpy.

This is the baseline the compiled kernels are checked against (sector for sector, candidate for
candidate) and timed against. It is written the straightforward way on purpose: a dense
cells x sectors membership matrix instead of stage 1's difference array, array expressions
instead of loops, the window as a plain array instead of the rolling storage. Where the paper
leaves a choice (units, rounding, tie-breaks), it makes the same one as the kernels, in the same
arithmetic, so the two agree exactly and not just approximately.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from avoider_b2.params import VfhParams
from avoider_b2.vfh.kernels import DEG2RAD, MAGNITUDE_QUANTUM, RAD2DEG
from protocol.messages import UNKNOWN_RANGE_M

# --- angles -------------------------------------------------------------------------------------


def wrap360(angle_deg: np.ndarray | float) -> np.ndarray:
    """Angles in [0, 360) (same arithmetic as :func:`avoider_b2.vfh.wrap360`)."""
    x = np.asarray(angle_deg, np.float64)
    inside = (x >= 0.0) & (x < 360.0)
    wrapped = np.mod(x, 360.0)
    wrapped = np.where(wrapped >= 360.0, 0.0, wrapped)
    return np.where(inside, x, wrapped) + 0.0


def wrap180(angle_deg: np.ndarray | float) -> np.ndarray:
    """Angles in (-180, 180] (same arithmetic as :func:`avoider_b2.vfh.wrap180`)."""
    x = np.asarray(angle_deg, np.float64)
    inside = (x > -180.0) & (x <= 180.0)
    wrapped = wrap360(x)
    wrapped = np.where(wrapped > 180.0, wrapped - 360.0, wrapped)
    return np.where(inside, x, wrapped) + 0.0


def angle_between(a_deg: np.ndarray | float, b_deg: np.ndarray | float) -> np.ndarray:
    """Delta(a, b) in [0, 180]."""
    return np.abs(wrap180(np.asarray(a_deg, np.float64) - np.asarray(b_deg, np.float64)))


# --- the certainty grid ---------------------------------------------------------------------------


def beam_cells(
    n: int, ux: float, uy: float, sx: float, sy: float, length: float
) -> tuple[list[tuple[int, int]], tuple[int, int] | None]:
    """The cells of an ``n`` x ``n`` grid a beam from (``ux``, ``uy``) along (``sx``, ``sy``)
    leaves before ``length``, in order, and the cell holding its end point (None when the beam
    leaves the grid first). Cell units throughout.

    Every boundary crossing t = (boundary - start) * (1 / direction) with t <= length is listed
    per axis and the two lists are merged by t; equal t (a corner) is one diagonal step.
    """
    i, j = math.floor(ux), math.floor(uy)
    crossings: list[tuple[float, int]] = []
    for start, direction, axis in ((ux, sx, 0), (uy, sy, 1)):
        if direction == 0.0:
            continue
        inv = 1.0 / direction
        first = math.floor(start) + 1 if direction > 0.0 else math.floor(start)
        step = 1 if direction > 0.0 else -1
        count = int(abs(length * direction)) + 2
        bounds = first + step * np.arange(count, dtype=np.int64)
        ts = (bounds - start) * inv
        crossings.extend((float(t), axis) for t in ts[ts <= length])
    crossings.sort()
    step_i = 1 if sx > 0.0 else -1
    step_j = 1 if sy > 0.0 else -1
    passed: list[tuple[int, int]] = []
    k = 0
    while k < len(crossings):
        if not (0 <= i < n and 0 <= j < n):
            return passed, None
        passed.append((i, j))
        t = crossings[k][0]
        axes = set()
        while k < len(crossings) and crossings[k][0] == t:
            axes.add(crossings[k][1])
            k += 1
        if 0 in axes:
            i += step_i
        if 1 in axes:
            j += step_j
    if not (0 <= i < n and 0 <= j < n):
        return passed, None
    return passed, (i, j)


def fuse_pings(
    region: np.ndarray,
    ux: float,
    uy: float,
    cell_m: float,
    bearings_deg: np.ndarray,
    ranges_m: np.ndarray,
    max_range_m: float,
    increment: int,
    decrement: int,
    cap: int,
) -> np.ndarray:
    """One message's pings fused into a copy of ``region`` (``region[u, v]``: u cells east,
    v north of the grid's corner; the vehicle at (``ux``, ``uy``) cells from it). HIMM rule,
    all decrements before all increments (see :mod:`avoider_b2.grid`)."""
    n = region.shape[0]
    misses = np.zeros(region.shape, np.int64)
    hits = np.zeros(region.shape, np.int64)
    for bearing, rng in zip(
        np.asarray(bearings_deg, np.float32).tolist(),
        np.asarray(ranges_m, np.float32).tolist(),
        strict=True,
    ):
        if rng == UNKNOWN_RANGE_M:
            continue
        theta = bearing * DEG2RAD
        sx, sy = math.sin(theta), math.cos(theta)
        if rng > max_range_m:
            passed, end = beam_cells(n, ux, uy, sx, sy, max_range_m / cell_m)
            if end is not None:
                passed.append(end)
        else:
            passed, end = beam_cells(n, ux, uy, sx, sy, rng / cell_m)
            if end is not None:
                hits[end] += 1
        for cell in passed:
            misses[cell] += 1
    out = np.maximum(region.astype(np.int64) - decrement * misses, 0)
    out = np.minimum(out + increment * hits, cap)
    return out.astype(region.dtype)


# --- stage 1 ------------------------------------------------------------------------------------


def active_cells(
    window: np.ndarray, px: float, py: float, radius: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Offsets (dx, dy, cells) and certainties of the occupied cells within ``radius`` of the
    vehicle at (``px``, ``py``) in ``window`` (``window[u, v]``: u east, v north)."""
    size_u, size_v = window.shape
    dx = np.arange(size_u)[:, None] + 0.5 - px
    dy = np.arange(size_v)[None, :] + 0.5 - py
    dx2 = dx * dx
    inside = (window != 0) & (dx2 <= radius * radius) & (dx2 + dy * dy <= radius * radius)
    us, vs = np.nonzero(inside)
    return dx[us, 0], dy[0, vs], window[us, vs].astype(np.float64)


def primary_histogram(
    window: np.ndarray, px: float, py: float, radius: float, a: float, b: float, r_rs: float, n: int
) -> np.ndarray:
    """H^P (paper eqs. 1-4) by a direct sum over a cells x sectors membership matrix."""
    dx, dy, c = active_cells(window, px, py, radius)
    alpha = 360.0 / n
    d2 = dx * dx + dy * dy
    m_q = np.floor(c * c * (a - b * d2) * MAGNITUDE_QUANTUM + 0.5).astype(np.int64)
    d = np.sqrt(d2)
    beta = np.arctan2(dx, dy) * RAD2DEG
    with np.errstate(divide="ignore", invalid="ignore"):
        gamma = np.where(d <= r_rs, 90.0, np.arcsin(np.minimum(r_rs / d, 1.0)) * RAD2DEG)
    lo = np.ceil((beta - gamma) / alpha).astype(np.int64)
    hi = np.floor((beta + gamma) / alpha).astype(np.int64)
    k = np.arange(n, dtype=np.int64)
    span = hi - lo
    member = ((k[None, :] - lo[:, None]) % n <= span[:, None]) & (span[:, None] >= 0)
    member |= (span + 1 >= n)[:, None]
    return (member * m_q[:, None]).sum(axis=0) / MAGNITUDE_QUANTUM


# --- stage 2 ------------------------------------------------------------------------------------


def binary_histogram(
    primary: np.ndarray, previous: np.ndarray, tau_low: float, tau_high: float
) -> np.ndarray:
    """H^B with hysteresis (see :func:`avoider_b2.vfh.binary_histogram`)."""
    return np.where(
        primary > tau_high, 1, np.where(primary < tau_low, 0, np.asarray(previous))
    ).astype(np.uint8)


# --- stage 3 ------------------------------------------------------------------------------------


def turning_limits(
    window: np.ndarray,
    px: float,
    py: float,
    radius: float,
    heading_deg: float,
    r_right: float,
    r_left: float,
    r_rs: float,
    min_certainty: float,
) -> tuple[float, float]:
    """(right_deg, left_deg) reachable turns (see :func:`avoider_b2.vfh.turning_limits`)."""
    dx, dy, c = active_cells(window, px, py, radius)
    keep = c >= min_certainty
    dx, dy = dx[keep], dy[keep]
    offset = wrap180(np.arctan2(dx, dy) * RAD2DEG - heading_deg)
    theta = heading_deg * DEG2RAD
    cos_t, sin_t = math.cos(theta), math.sin(theta)
    limits = []
    for side, r in ((1.0, r_right), (-1.0, r_left)):
        if r <= 0.0:
            limits.append(180.0)
            continue
        cx, cy = side * r * cos_t, -side * r * sin_t
        ex, ey = dx - cx, dy - cy
        closing = (side * offset > 0.0) & (ex * ex + ey * ey < (r + r_rs) * (r + r_rs))
        limits.append(float(min(180.0, np.min(side * offset[closing], initial=180.0))))
    return limits[0], limits[1]


def masked_histogram(
    binary: np.ndarray, heading_deg: float, right_deg: float, left_deg: float
) -> np.ndarray:
    """H^M (see :func:`avoider_b2.vfh.masked_histogram`)."""
    n = binary.shape[0]
    offset = wrap180(np.arange(n) * (360.0 / n) - heading_deg)
    reachable = np.where(offset >= 0.0, offset <= right_deg, -offset <= left_deg)
    reachable |= (offset == 180.0) & (max(right_deg, left_deg) >= 180.0)
    return np.where(reachable, binary, 1).astype(np.uint8)


# --- stage 4 ------------------------------------------------------------------------------------


def candidate_directions(
    masked: np.ndarray, target_deg: float, s_max: int
) -> tuple[np.ndarray, np.ndarray]:
    """(candidates in degrees, is-target flags), listed as
    :func:`avoider_b2.vfh.candidate_directions` lists them."""
    n = masked.shape[0]
    alpha = 360.0 / n
    blocked = np.flatnonzero(masked)
    if blocked.size == 0:
        return np.array([wrap360(target_deg)], np.float64), np.array([1], np.uint8)
    b0 = int(blocked[0])
    order = b0 + 1 + np.arange(n)  # unwrapped sector indices, ending on b0 + n (blocked)
    free = masked[order % n] == 0
    edges = np.diff(np.concatenate(([0], free.astype(np.int8), [0])))
    firsts = order[np.flatnonzero(edges == 1)]
    lasts = order[np.flatnonzero(edges == -1) - 1]
    degs: list[float] = []
    flags: list[int] = []
    inset = s_max * 0.5
    for first, last in zip(firsts.tolist(), lasts.tolist(), strict=True):
        if last - first + 1 < s_max:
            degs.append(float(wrap360((first + last) * 0.5 * alpha)))
            flags.append(0)
            continue
        degs += [float(wrap360((first + inset) * alpha)), float(wrap360((last - inset) * alpha))]
        flags += [0, 0]
        into = float(wrap360(target_deg - first * alpha))
        if inset * alpha <= into <= (last - first - inset) * alpha:
            degs.append(float(wrap360(target_deg)))
            flags.append(1)
    return np.array(degs, np.float64), np.array(flags, np.uint8)


def select_direction(
    candidates_deg: np.ndarray,
    target_deg: float,
    heading_deg: float,
    previous_deg: float,
    mu1: float,
    mu2: float,
    mu3: float,
) -> int:
    """Index of the lowest-cost candidate (ties: smallest angle), or -1 when there is none."""
    if len(candidates_deg) == 0:
        return -1
    previous = heading_deg if math.isnan(previous_deg) else previous_deg
    c = np.asarray(candidates_deg, np.float64)
    cost = (
        mu1 * angle_between(c, target_deg)
        + mu2 * angle_between(c, heading_deg)
        + mu3 * angle_between(c, previous)
    )
    return int(np.lexsort((c, cost))[0])


# --- all four -------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ReferenceDecision:
    """Everything one reference decision produces."""

    heading_deg: float | None
    primary: np.ndarray
    binary: np.ndarray
    masked: np.ndarray
    candidates_deg: np.ndarray
    right_deg: float
    left_deg: float


def decide_window(
    window: np.ndarray,
    px: float,
    py: float,
    params: VfhParams,
    heading_deg: float,
    target_deg: float,
    previous_deg: float = math.nan,
    turning_radius_m: float = 0.0,
    previous_binary: np.ndarray | None = None,
) -> ReferenceDecision:
    """Stages 1-4 on a plain window (``window[u, v]``, vehicle at (``px``, ``py``) cells)."""
    n = params.sectors
    radius = params.window_radius_cells
    r_rs = params.r_rs_m / params.cell_m
    turn = turning_radius_m / params.cell_m
    previous = np.zeros(n, np.uint8) if previous_binary is None else previous_binary
    primary = primary_histogram(
        window, px, py, radius, params.magnitude_a, params.magnitude_b, r_rs, n
    )
    binary = binary_histogram(primary, previous, params.tau_low, params.tau_high)
    right, left = turning_limits(
        window, px, py, radius, heading_deg, turn, turn, r_rs, float(params.mask_certainty)
    )
    masked = masked_histogram(binary, heading_deg, right, left)
    candidates, _ = candidate_directions(masked, target_deg, params.s_max)
    best = select_direction(
        candidates, target_deg, heading_deg, previous_deg, params.mu1, params.mu2, params.mu3
    )
    return ReferenceDecision(
        heading_deg=None if best < 0 else float(candidates[best]),
        primary=primary,
        binary=binary,
        masked=masked,
        candidates_deg=candidates,
        right_deg=right,
        left_deg=left,
    )
