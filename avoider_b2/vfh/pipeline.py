"""Driving the compiled stages: preallocated workspaces (no allocation per decision) and the
plain-window wrappers that benchmarks and tests call."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from avoider_b2.params import VfhParams
from avoider_b2.vfh.kernels import decide_kernel

__all__ = ["Decision", "WindowInputs", "Workspace", "decide_kernel", "decide_window", "run_stages"]


class Workspace:
    """Every array one decision writes, allocated once per (window, sector count).

    ``binary`` is both this decision's H^B and the stage 2 memory of the next one (all free at
    first); stage 2 updates it in place.
    """

    def __init__(self, window_cells: int, sectors: int) -> None:
        cells = window_cells * window_cells
        self.window_cells = window_cells
        self.sectors = sectors
        self.dx = np.zeros(cells, np.float64)
        self.dy = np.zeros(cells, np.float64)
        self.certainty = np.zeros(cells, np.float64)
        self.scratch = np.zeros(sectors + 1, np.int64)
        self.primary = np.zeros(sectors, np.float64)
        self.binary = np.zeros(sectors, np.uint8)
        self.masked = np.zeros(sectors, np.uint8)
        self.candidates = np.zeros(3 * sectors // 2 + 2, np.float64)
        self.is_target = np.zeros(3 * sectors // 2 + 2, np.uint8)
        self.active = 0
        self.candidate_count = 0
        self.right_deg = 180.0
        self.left_deg = 180.0


@dataclass(frozen=True)
class WindowInputs:
    """One decision's inputs besides the grid (units: cells and degrees, as the kernels use)."""

    px_cells: float
    py_cells: float
    radius_cells: float
    a: float
    b: float
    r_rs_cells: float
    tau_low: float
    tau_high: float
    heading_deg: float
    target_deg: float
    previous_deg: float
    r_right_cells: float
    r_left_cells: float
    mask_certainty: float
    s_max: int
    mu1: float
    mu2: float
    mu3: float


def run_stages(
    grid: np.ndarray, row0: int, col0: int, size: int, inputs: WindowInputs, work: Workspace
) -> float:
    """Run :func:`decide_kernel` into ``work``; ``work.binary`` is the hysteresis memory.

    Returns the chosen direction in degrees [0, 360), or NaN when no candidate exists
    (blocked). ``work.primary``, ``work.binary`` and ``work.masked`` hold this decision's
    histograms and ``work.candidates[:work.candidate_count]`` its candidates until the next call.
    """
    best, count, active, right, left = decide_kernel(
        grid,
        int(row0),
        int(col0),
        int(size),
        float(inputs.px_cells),
        float(inputs.py_cells),
        float(inputs.radius_cells),
        float(inputs.a),
        float(inputs.b),
        float(inputs.r_rs_cells),
        float(inputs.tau_low),
        float(inputs.tau_high),
        float(inputs.heading_deg),
        float(inputs.target_deg),
        float(inputs.previous_deg),
        float(inputs.r_right_cells),
        float(inputs.r_left_cells),
        float(inputs.mask_certainty),
        int(inputs.s_max),
        float(inputs.mu1),
        float(inputs.mu2),
        float(inputs.mu3),
        work.dx,
        work.dy,
        work.certainty,
        work.scratch,
        work.primary,
        work.binary,
        work.binary,
        work.masked,
        work.candidates,
        work.is_target,
    )
    work.active = active
    work.candidate_count = count
    work.right_deg = right
    work.left_deg = left
    return math.nan if best < 0 else float(work.candidates[best])


@dataclass(frozen=True)
class Decision:
    """One decision of :func:`decide_window` (copies, safe to keep)."""

    heading_deg: float | None
    primary: np.ndarray
    binary: np.ndarray
    masked: np.ndarray
    candidates_deg: np.ndarray
    right_deg: float
    left_deg: float


def window_inputs(
    params: VfhParams,
    px: float,
    py: float,
    heading_deg: float,
    target_deg: float,
    previous_deg: float = math.nan,
    turning_radius_m: float = 0.0,
) -> WindowInputs:
    """The kernel inputs of one decision with ``params`` (a paper profile)."""
    turn = turning_radius_m / params.cell_m
    return WindowInputs(
        px_cells=px,
        py_cells=py,
        radius_cells=params.window_radius_cells,
        a=params.magnitude_a,
        b=params.magnitude_b,
        r_rs_cells=params.r_rs_m / params.cell_m,
        tau_low=params.tau_low,
        tau_high=params.tau_high,
        heading_deg=heading_deg,
        target_deg=target_deg,
        previous_deg=previous_deg,
        r_right_cells=turn,
        r_left_cells=turn,
        mask_certainty=float(params.mask_certainty),
        s_max=params.s_max,
        mu1=params.mu1,
        mu2=params.mu2,
        mu3=params.mu3,
    )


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
    work: Workspace | None = None,
) -> Decision:
    """Stages 1-4 on a plain ``window`` (``window[u, v]``: u cells east, v north; the vehicle at
    (``px``, ``py``) window cells), the compiled twin of
    :func:`avoider_b2.reference.decide_window`. Pass ``work`` to reuse its arrays."""
    size = window.shape[0]
    if window.shape != (size, size):
        raise ValueError(f"window: expected a square array, got shape {window.shape}")
    if work is None or work.window_cells != size or work.sectors != params.sectors:
        work = Workspace(size, params.sectors)
    if previous_binary is not None:
        work.binary[:] = previous_binary
    grid = np.ascontiguousarray(window, np.uint8)
    inputs = window_inputs(params, px, py, heading_deg, target_deg, previous_deg, turning_radius_m)
    chosen = run_stages(grid, 0, 0, size, inputs, work)
    return Decision(
        heading_deg=None if math.isnan(chosen) else chosen,
        primary=work.primary.copy(),
        binary=work.binary.copy(),
        masked=work.masked.copy(),
        candidates_deg=work.candidates[: work.candidate_count].copy(),
        right_deg=work.right_deg,
        left_deg=work.left_deg,
    )
