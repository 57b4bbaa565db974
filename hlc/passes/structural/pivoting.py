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
        free = np.zeros(len(ranked), dtype=bool)
        free[first:k] = True
        while live.any():
            block = np.where(live[:, None] & free[None, :], np.abs(rows), 0.0)
            flat = int(np.argmax(block))  # first maximum: ties go to the earlier row, column
            br, bc = divmod(flat, len(ranked))
            if block[br, bc] <= tol:
                break
            chosen.append(bc)
            free[bc] = False
            live[br] = False
            prow = rows[br]
            factors = np.where(live, rows[:, bc] / prow[bc], 0.0)
            rows -= factors[:, None] * prow[None, :]  # eliminate the pivot column
    if live.any():
        return None
    return sorted(ranked[c] for c in chosen)
