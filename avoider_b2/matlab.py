"""The rules of MATLAB's ``controllerVFH`` (Navigation Toolbox), for the MATLAB profile.

Everything here is in MATLAB's own frame: radians, 0 = the vehicle's forward direction,
counter-clockwise positive, sectors over [-pi, pi). :func:`avoider_b2.steer` converts from and to
our convention (degrees clockwise) at its boundary. One scan in, one direction out; no certainty
grid. The rules, stage by stage:

1. N sectors over [-pi, pi), centres -pi + (k + 0.5) 2 pi / N.
2. Only returns with DistanceLimits(1) <= r <= DistanceLimits(2) count, each with weight
   DistanceLimits(2) - r. Each is enlarged by gamma = asin(min((RobotRadius + SafetyDistance) /
   r, 1 - eps)); a sector counts a return only if its centre lies strictly within gamma of the
   return's angle. The primary histogram sums the weights.
3. Binary histogram: above HistogramThresholds(2) blocked, below (1) free, else unchanged
   (starting all free).
4. Mask: turning centres MinTurningRadius to the right and to the left. A return on the right
   (angle <= 0) closer than MinTurningRadius + RobotRadius + SafetyDistance to the right centre
   blocks; likewise on the left (angle >= 0). phi_right is the largest angle of a blocking right
   return (else the first sector centre), phi_left the smallest of a blocking left return (else
   the last sector centre); sectors centred below phi_right or above phi_left are masked.
5. Openings are runs of free sectors in linear order from -pi to pi (no merge across +-pi),
   width = spacing x (last - first). Narrower than 0.8 rad: its centre; otherwise
   first + 0.4 rad and last - 0.4 rad.
6. The target, 0 (the current heading) and the previous direction (0 if the last answer was
   none) are always candidates too. A candidate counts only if its nearest sector is free.
7. Cost 5 |D(c, target)| + 2 |D(c, 0)| + 2 |D(c, previous)| (the three weights); the lowest
   wins and a tie goes to the smallest angle. No candidate: the answer is none, and so is the
   previous direction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from avoider_b2.params import VfhParams

EPS = float(np.finfo(np.float64).eps)
"""MATLAB's ``eps``: gamma never quite reaches pi/2."""
NARROW_OPENING_RAD = 0.8
"""Openings narrower than this give their centre (controllerVFH's fixed rule)."""
BORDER_INSET_RAD = 0.4
"""A wide opening's candidates lie this far inside its first and last sectors."""


def wrap_pi(angle_rad: np.ndarray | float) -> np.ndarray:
    """Angles in [-pi, pi)."""
    return np.mod(np.asarray(angle_rad, np.float64) + math.pi, 2.0 * math.pi) - math.pi


def angdiff(a_rad: np.ndarray | float, b_rad: np.ndarray | float) -> np.ndarray:
    """a - b wrapped to [-pi, pi)."""
    return wrap_pi(np.asarray(a_rad, np.float64) - np.asarray(b_rad, np.float64))


def sector_centres(n: int) -> np.ndarray:
    """Centres of the N sectors: -pi + (k + 0.5) 2 pi / N."""
    return -math.pi + (np.arange(n) + 0.5) * (2.0 * math.pi / n)


@dataclass
class MatlabState:
    """What controllerVFH carries from one call to the next."""

    binary: np.ndarray | None = None
    previous_rad: float | None = None


@dataclass(frozen=True)
class MatlabResult:
    """One step's answer (radians, MATLAB frame) and its histograms in MATLAB's sector order."""

    direction_rad: float | None
    primary: np.ndarray
    binary: np.ndarray
    masked: np.ndarray
    candidates_rad: np.ndarray = field(default_factory=lambda: np.zeros(0))


def primary_histogram(
    ranges: np.ndarray, angles: np.ndarray, params: VfhParams, centres: np.ndarray
) -> np.ndarray:
    """Rule 2: the weighted, enlarged returns summed per sector."""
    high = params.distance_limits_m[1]
    radius = params.robot_radius_m + params.safety_distance_m
    with np.errstate(divide="ignore", invalid="ignore"):
        gamma = np.arcsin(np.minimum(radius / ranges, 1.0 - EPS))
    weight = high - ranges
    inside = np.abs(angdiff(centres[None, :], angles[:, None])) < gamma[:, None]
    return (inside * weight[:, None]).sum(axis=0)


def binary_histogram(primary: np.ndarray, previous: np.ndarray, params: VfhParams) -> np.ndarray:
    """Rule 3: thresholds with hysteresis."""
    return np.where(
        primary > params.tau_high, True, np.where(primary < params.tau_low, False, previous)
    )


def masked_histogram(
    binary: np.ndarray,
    ranges: np.ndarray,
    angles: np.ndarray,
    params: VfhParams,
    centres: np.ndarray,
) -> np.ndarray:
    """Rule 4: sectors the turning circles cannot reach are blocked too."""
    turn = params.turning_radius_m
    reach = turn + params.robot_radius_m + params.safety_distance_m
    x, y = ranges * np.cos(angles), ranges * np.sin(angles)
    right = (angles <= 0.0) & (np.hypot(x, y + turn) < reach)
    left = (angles >= 0.0) & (np.hypot(x, y - turn) < reach)
    phi_right = float(np.max(angles[right])) if right.any() else float(centres[0])
    phi_left = float(np.min(angles[left])) if left.any() else float(centres[-1])
    return binary | (centres < phi_right) | (centres > phi_left)


def opening_candidates(masked: np.ndarray, centres: np.ndarray) -> list[float]:
    """Rule 5: candidates from the runs of free sectors, in linear order."""
    spacing = 2.0 * math.pi / len(centres)
    free = np.concatenate(([False], ~masked, [False])).astype(np.int8)
    edges = np.diff(free)
    out: list[float] = []
    for first, end in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True):
        last = end - 1
        if spacing * (last - first) < NARROW_OPENING_RAD:
            out.append(float((centres[first] + centres[last]) / 2.0))
        else:
            out += [
                float(centres[first] + BORDER_INSET_RAD),
                float(centres[last] - BORDER_INSET_RAD),
            ]
    return out


def nearest_sector(angle_rad: float, centres: np.ndarray) -> int:
    """The sector whose centre is nearest ``angle_rad`` (the lower one on a tie)."""
    return int(np.argmin(np.abs(centres - float(wrap_pi(angle_rad)))))


def step(
    ranges_m: np.ndarray,
    angles_rad: np.ndarray,
    target_rad: float,
    params: VfhParams,
    state: MatlabState,
) -> MatlabResult:
    """One controllerVFH step (rules 1-7 of the module docstring); updates ``state``."""
    n = params.sectors
    centres = sector_centres(n)
    ranges = np.asarray(ranges_m, np.float64)
    angles = wrap_pi(np.asarray(angles_rad, np.float64))
    low, high = params.distance_limits_m
    valid = np.isfinite(ranges) & (ranges >= low) & (ranges <= high)
    ranges, angles = ranges[valid], angles[valid]
    primary = primary_histogram(ranges, angles, params, centres)
    previous = np.zeros(n, bool) if state.binary is None else state.binary
    binary = binary_histogram(primary, previous, params)
    masked = masked_histogram(binary, ranges, angles, params, centres)
    before = 0.0 if state.previous_rad is None else state.previous_rad
    target = float(wrap_pi(target_rad))
    extras = [target, 0.0, before]
    candidates = [
        c
        for c in opening_candidates(masked, centres) + extras
        if not masked[nearest_sector(c, centres)]
    ]
    state.binary = binary
    if not candidates:
        state.previous_rad = None
        return MatlabResult(None, primary, binary, masked, np.zeros(0))
    c = np.asarray(candidates, np.float64)
    cost = (
        params.mu1 * np.abs(angdiff(c, target))
        + params.mu2 * np.abs(angdiff(c, 0.0))
        + params.mu3 * np.abs(angdiff(c, before))
    )
    best = float(c[np.lexsort((c, cost))[0]])
    state.previous_rad = best
    return MatlabResult(best, primary, binary, masked, c)
