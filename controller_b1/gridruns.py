"""Connected components of a 0/1 cell mask, labelled run by run (issue 13 item 5: the coverage
map's uncovered regions and the planner's reachability). Pure and standard library only.

A mask is a ``bytes``/``bytearray`` of 0 and 1, row after row, ``cols`` cells a row. Its runs
are found with ``bytes.find`` (C speed) and joined by a union-find over runs that overlap in
neighbouring rows, so a whole survey's mask costs a few thousand runs where a cell flood would
visit every cell from Python.
"""

from __future__ import annotations

from array import array

Run = tuple[int, int, int]
"""A run of cells in one row: ``(row, first column, last column + 1)``."""


class Components:
    """4-connected components of the set cells of a 0/1 mask, labelled run by run (a union-find
    over row runs: a few thousand runs for a whole survey, where a cell flood would visit every
    cell from Python)."""

    def __init__(self, mask: bytearray | bytes, rows: int, cols: int) -> None:
        self.rows, self.cols = rows, cols
        # Compact arrays, not lists of ints: a whole survey mid-mission has tens of thousands
        # of runs, and B1 counts its megabytes.
        self.starts: list[array] = []
        self.ends: list[array] = []
        self.labels: list[array] = []
        parent = array("i")
        prev_s: list[int] = []
        prev_e: list[int] = []
        prev_l: list[int] = []
        for row in range(rows):
            starts, ends = row_runs(mask, row * cols, cols)
            labels = []
            k = 0
            for s, e in zip(starts, ends, strict=True):
                label = len(parent)
                parent.append(label)
                while k < len(prev_s) and prev_e[k] <= s:
                    k += 1
                m = k
                while m < len(prev_s) and prev_s[m] < e:
                    _union(parent, label, prev_l[m])
                    m += 1
                labels.append(label)
            self.starts.append(array("i", starts))
            self.ends.append(array("i", ends))
            self.labels.append(array("i", labels))
            prev_s, prev_e, prev_l = starts, ends, labels
        for row_labels in self.labels:
            for n, label in enumerate(row_labels):
                row_labels[n] = _find(parent, label)

    def label_at(self, row: int, col: int) -> int:
        """The component label of cell (row, col), or -1 if it is not set (or off the grid)."""
        if not (0 <= row < self.rows and 0 <= col < self.cols):
            return -1
        starts = self.starts[row]
        lo, hi = 0, len(starts)
        while lo < hi:
            mid = (lo + hi) // 2
            if starts[mid] <= col:
                lo = mid + 1
            else:
                hi = mid
        n = lo - 1
        if n >= 0 and col < self.ends[row][n]:
            return self.labels[row][n]
        return -1

    def groups(self) -> dict[int, list[Run]]:
        """Every component's runs by label, rows ascending."""
        out: dict[int, list[Run]] = {}
        for row in range(self.rows):
            for s, e, label in zip(self.starts[row], self.ends[row], self.labels[row], strict=True):
                out.setdefault(label, []).append((row, s, e))
        return out


def _find(parent: array, a: int) -> int:
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


def _union(parent: array, a: int, b: int) -> None:
    ra, rb = _find(parent, a), _find(parent, b)
    if ra != rb:
        parent[max(ra, rb)] = min(ra, rb)


def row_runs(mask: bytearray | bytes, base: int, cols: int) -> tuple[list[int], list[int]]:
    """The runs of non-zero bytes in ``mask[base:base + cols]`` as column starts and ends,
    found with ``bytes.find`` (C speed); the mask must hold only 0 and 1."""
    starts: list[int] = []
    ends: list[int] = []
    end = base + cols
    pos = mask.find(1, base, end)
    while pos >= 0:
        stop = mask.find(0, pos, end)
        if stop < 0:
            stop = end
        starts.append(pos - base)
        ends.append(stop - base)
        pos = mask.find(1, stop, end) if stop < end else -1
    return starts, ends
