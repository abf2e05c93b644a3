"""VFH+ (Ulrich and Borenstein 1998; the paper's section 2.2) as small numba kernels over arrays.

Stage 1 :func:`gather_active`, :func:`primary_histogram`; stage 2 :func:`binary_histogram`;
stage 3 :func:`turning_limits`, :func:`masked_histogram`; stage 4 :func:`candidate_directions`,
:func:`select_direction`. :func:`decide_kernel` runs them all in one compiled call and
:func:`run_stages` drives it with a :class:`Workspace`. Every kernel is ``njit(cache=True)``;
``$NUMBA_CACHE_DIR`` moves the cache where the install is read-only. All of them live in
:mod:`avoider_b2.vfh.kernels` (see there why one file).
"""

from avoider_b2.vfh.kernels import (
    MAGNITUDE_QUANTUM,
    angle_between,
    binary_histogram,
    candidate_directions,
    decide_kernel,
    gather_active,
    masked_histogram,
    primary_histogram,
    select_direction,
    turning_limits,
    wrap180,
    wrap360,
)
from avoider_b2.vfh.pipeline import WindowInputs, Workspace, run_stages

__all__ = [
    "MAGNITUDE_QUANTUM",
    "WindowInputs",
    "Workspace",
    "angle_between",
    "binary_histogram",
    "candidate_directions",
    "decide_kernel",
    "gather_active",
    "masked_histogram",
    "primary_histogram",
    "run_stages",
    "select_direction",
    "turning_limits",
    "wrap180",
    "wrap360",
]
