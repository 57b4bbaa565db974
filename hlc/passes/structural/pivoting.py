"""Numerical column choice for dummy derivatives: complete pivoting within rank classes.

Mattsson and Soederlind (1993) choose a level's dummy derivatives as the columns of a
numerically nonsingular square block of dG/dz.  Given the Jacobian entries at the start point
(floats from the caller; this module sees no expressions), Gaussian elimination with complete
pivoting picks them: the best rank class first, the largest remaining entry each time, the
rows of earlier pivots eliminated from the others.  Deterministic: ties go to the earlier
equation and column.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence

import numpy as np

EPS = 1e-10  # relative: an entry below EPS * (largest entry) counts as zero


def choose_by_pivoting(eqs: Sequence[int], ranked: Sequence[int],
                       ranks: Sequence[tuple[int, int]],
                       entry: Callable[[int, int], float],
                       scale: float | None = None,
                       nonzeros: Callable[[int], Iterable[int]] | None = None
                       ) -> list[int] | None:
    """Columns of `ranked` (best class first) covering every equation of `eqs`, ascending; None
    when the start point is numerically singular for every choice (the caller falls back to
    the structural choice).  `scale` is the largest entry of the whole level when `eqs` is one
    of its connected components (the zero threshold is relative to it); `nonzeros(e)`, when
    given, lists the only columns of equation e whose entries can be nonzero."""
    if nonzeros is None:
        rows = np.array([[entry(e, c) for c in ranked] for e in eqs], dtype=float).reshape(
            len(eqs), len(ranked))
    else:
        rows = np.zeros((len(eqs), len(ranked)))
        position = {c: k for k, c in enumerate(ranked)}
        for j, e in enumerate(eqs):
            for c in nonzeros(e):
                if c in position:
                    rows[j, position[c]] = entry(e, c)
    if scale is None:
        scale = float(np.abs(rows).max()) if rows.size else 0.0
    if scale == 0.0:
        return None
    tol = EPS * scale
    live = np.ones(len(eqs), dtype=bool)
    chosen: list[int] = []
    k = 0
    while live.any() and k < len(ranked):
        first = k
        while k < len(ranked) and ranks[k] == ranks[first]:
            k += 1
        cols = np.arange(first, k)  # this class's columns still free
        # per live row: its largest entry in the free columns (value, column); only the rows
        # an elimination touches are looked at again, so a sparse level stays cheap
        best = np.full(len(eqs), -1.0)
        where = np.zeros(len(eqs), dtype=int)

        def refresh(r_idx: np.ndarray) -> None:
            if len(cols) == 0:
                best[r_idx] = -1.0
                return
            block = np.abs(rows[np.ix_(r_idx, cols)])
            j = np.argmax(block, axis=1)  # first maximum: ties go to the earlier column
            best[r_idx] = np.where(live[r_idx], block[np.arange(len(r_idx)), j], -1.0)
            where[r_idx] = cols[j]
        refresh(np.flatnonzero(live))
        while live.any():
            br = int(np.argmax(best))  # first maximum: ties go to the earlier row
            if best[br] <= tol:
                break
            bc = int(where[br])
            chosen.append(bc)
            cols = cols[cols != bc]
            live[br] = False
            best[br] = -1.0
            prow = rows[br]
            touched = np.flatnonzero(live & (rows[:, bc] != 0))
            if len(touched):  # eliminate the pivot column from the rows that have it
                rows[touched] -= np.outer(rows[touched, bc] / prow[bc], prow)
            stale = np.flatnonzero(live & (where == bc))
            refresh(np.union1d(touched, stale))
    if live.any():
        return None
    return sorted(ranked[c] for c in chosen)
