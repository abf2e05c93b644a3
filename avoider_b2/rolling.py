"""The certainty grid's housekeeping outside the fusion kernels (:mod:`avoider_b2.grid`): clearing
the strips of the rolling storage that leave the grid as it follows the vehicle, and the float32
views of wire arrays the kernels take.

(A kernel of its own here: numba's cache only notices changes to the file a kernel is in, and
no kernel of :mod:`avoider_b2.grid` calls this one.)
"""

from __future__ import annotations

import array

import numba
import numpy as np

__all__ = ["as_float32", "clear_moved"]


@numba.njit(cache=True, error_model="numpy")
def clear_moved(grid: np.ndarray, ox_old: int, oy_old: int, ox_new: int, oy_new: int) -> None:
    """Clear the storage of the world cells that leave the grid when its lower-left world cell
    moves from (``ox_old``, ``oy_old``) to (``ox_new``, ``oy_new``); the cells entering on the
    other side share that storage, so they start at 0."""
    n = grid.shape[0]
    sx = ox_new - ox_old
    sy = oy_new - oy_old
    if abs(sx) >= n or abs(sy) >= n:
        grid[:, :] = 0
        return
    first_x = ox_old if sx > 0 else ox_new
    for k in range(abs(sx)):
        grid[(first_x + k) % n, :] = 0
    first_y = oy_old if sy > 0 else oy_new
    for k in range(abs(sy)):
        grid[:, (first_y + k) % n] = 0


def as_float32(values: object) -> np.ndarray:
    """A writable, contiguous float32 view (or copy) of a wire array, as the kernels expect."""
    if isinstance(values, array.array) and values.typecode == "f":
        out = np.frombuffer(values, np.float32) if len(values) else np.zeros(0, np.float32)
    else:
        out = np.ascontiguousarray(values, dtype=np.float32)
    if out.ndim != 1:
        raise ValueError(f"expected a 1-D array, got shape {out.shape}")
    if not out.flags.writeable:
        out = out.copy()
    return out
