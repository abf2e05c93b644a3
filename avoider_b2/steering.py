"""``avoider_b2.steer``: one scan in, one steering direction out, in either profile.

Our convention at the boundary: degrees clockwise, 0 = the vehicle's forward direction, answers
in [0, 360). ``VfhParams.matlab(...)`` reproduces MATLAB's ``controllerVFH`` (its rules are in
:mod:`avoider_b2.matlab`, in its own frame: radians, counter-clockwise; the conversion happens
here). ``VfhParams.paper(...)`` (or ``VfhParams()``) runs our four numba stages on a certainty
grid built from this scan alone, the vehicle at its centre facing 0: a range beyond the window's
radius (or inf) is a beam that saw nothing within it, NaN a beam not measured.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from avoider_b2 import matlab
from avoider_b2.grid import CertaintyGrid
from avoider_b2.params import VfhParams
from avoider_b2.vfh.pipeline import Workspace, run_stages, window_inputs
from protocol.messages import UNKNOWN_RANGE_M


@dataclass
class SteerState:
    """What carries from one :func:`steer` call to the next: the binary histogram (hysteresis)
    and the previous direction (None after a blocked answer, and at first)."""

    binary: np.ndarray | None = None
    previous_deg: float | None = None


@dataclass(frozen=True)
class Steering:
    """A :func:`steer` answer.

    ``heading_deg`` is the direction to steer (degrees clockwise from forward, [0, 360)) or None
    when nothing is free. ``primary``, ``binary`` and ``masked`` are the stage histograms (1 =
    blocked) and ``sector_deg`` the direction of each of their entries in our convention. In the
    MATLAB profile the entries keep MATLAB's sector order (from -pi counter-clockwise), so they
    compare element for element with controllerVFH's.
    """

    heading_deg: float | None
    primary: np.ndarray
    binary: np.ndarray
    masked: np.ndarray
    sector_deg: np.ndarray
    candidates_deg: np.ndarray


def _to_ours(angle_rad: np.ndarray | float) -> np.ndarray:
    degrees = np.mod(-np.degrees(np.asarray(angle_rad, np.float64)), 360.0)
    return np.where(degrees >= 360.0, 0.0, degrees) + 0.0


def _to_matlab(angle_deg: np.ndarray | float) -> np.ndarray:
    return matlab.wrap_pi(-np.radians(np.asarray(angle_deg, np.float64)))


def steer(
    ranges_m: object,
    angles_deg: object,
    target_deg: float,
    params: VfhParams | None = None,
    state: SteerState | None = None,
) -> Steering:
    """The steering direction for one scan (``ranges_m[i]`` metres along ``angles_deg[i]``,
    degrees clockwise from forward) towards ``target_deg``.

    ``params`` defaults to ``VfhParams.matlab()``. ``state`` (updated in place) carries the
    hysteresis and the previous direction between calls; without one every call starts afresh.
    """
    params = VfhParams.matlab() if params is None else params
    state = SteerState() if state is None else state
    ranges = np.asarray(ranges_m, np.float64).ravel()
    angles = np.asarray(angles_deg, np.float64).ravel()
    if ranges.shape != angles.shape:
        raise ValueError(f"{ranges.size} ranges for {angles.size} angles")
    if params.profile == "matlab":
        return _steer_matlab(ranges, angles, float(target_deg), params, state)
    return _steer_paper(ranges, angles, float(target_deg), params, state)


def _steer_matlab(
    ranges: np.ndarray, angles: np.ndarray, target_deg: float, params: VfhParams, state: SteerState
) -> Steering:
    previous = None if state.previous_deg is None else float(_to_matlab(state.previous_deg))
    inner = matlab.MatlabState(binary=state.binary, previous_rad=previous)
    result = matlab.step(ranges, _to_matlab(angles), float(_to_matlab(target_deg)), params, inner)
    state.binary = inner.binary
    heading = None if result.direction_rad is None else float(_to_ours(result.direction_rad))
    state.previous_deg = heading
    return Steering(
        heading_deg=heading,
        primary=result.primary,
        binary=result.binary.astype(np.uint8),
        masked=result.masked.astype(np.uint8),
        sector_deg=_to_ours(matlab.sector_centres(params.sectors)),
        candidates_deg=_to_ours(result.candidates_rad),
    )


def _steer_paper(
    ranges: np.ndarray, angles: np.ndarray, target_deg: float, params: VfhParams, state: SteerState
) -> Steering:
    grid = CertaintyGrid(
        cell_m=params.cell_m,
        cells=params.grid_cells,
        echo_increment=params.echo_increment,
        free_decrement=params.free_decrement,
        certainty_max=params.certainty_max,
    )
    reach_m = params.window_radius_cells * params.cell_m
    # NaN is "not measured"; anything beyond the window (inf included) is "nothing within it".
    wire = np.where(ranges > reach_m, reach_m + 1.0, ranges)
    wire = np.where(np.isnan(ranges), UNKNOWN_RANGE_M, wire)
    grid.fuse(0.0, 0.0, np.mod(angles, 360.0), wire, reach_m)
    i0, j0, px, py = grid.window_origin(0.0, 0.0, params.window_cells)
    work = Workspace(params.window_cells, params.sectors)
    if state.binary is not None:
        work.binary[:] = state.binary
    previous = math.nan if state.previous_deg is None else state.previous_deg
    inputs = window_inputs(
        params, px, py, 0.0, target_deg % 360.0, previous, params.turning_radius_m
    )
    chosen = run_stages(grid.certainty, i0, j0, params.window_cells, inputs, work)
    state.binary = work.binary.copy()
    state.previous_deg = None if math.isnan(chosen) else chosen
    return Steering(
        heading_deg=state.previous_deg,
        primary=work.primary.copy(),
        binary=work.binary.copy(),
        masked=work.masked.copy(),
        sector_deg=np.arange(params.sectors) * params.alpha_deg,
        candidates_deg=work.candidates[: work.candidate_count].copy(),
    )
