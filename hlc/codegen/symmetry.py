"""A mirror symmetry of the states, found on the Jacobian's sparsity pattern.

An aircraft's two wings are the same equipment connected the same way to the drive unit: the
map that swaps every left state with its right twin is an automorphism of the equations. When
the parameters are mirror-symmetric too (a nominal extension), the exact trajectory is; but the
sparse LU is not, so the wings drift apart in the last bits, and every switching element then
crosses zero twice, first on one wing and a few ulp later on the other: twice the events.
`state_mirror` proposes the involution; the runtime (runtime/src/mirror.c) uses it only where it
verifies the numbers (the Jacobian's values equivariant, the right-hand side symmetric), so a
wrong proposal costs nothing but the check.

The proposal: colour refinement (1-dimensional Weisfeiler-Leman) of the pattern's directed
graph, from the states' labels (unit, nominal), gives the states that no structural property
tells apart; classes of two are the candidate twins. Twins whose swap only makes sense together
(an edge between two pairs that swapping one pair alone would move off the pattern) form one
independent symmetry; the largest one whose swap maps the pattern onto itself is the mirror.
Other independent swaps (the drive unit's two hydraulic motors) stay fixed, so a case that
breaks them (one hydraulic system off) keeps the wings' symmetry.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence

import numpy as np

from hlc.ir.plan import SparsityPattern

_MAX_ROUNDS = 64  # refinement rounds; what is not stable by then gets no mirror (the aircraft: 3)


def state_mirror(pattern: SparsityPattern, labels: Sequence[Hashable]) -> tuple[int, ...] | None:
    """mirror[i] = the twin of state i (i itself if fixed), or None (no symmetry proposed)."""
    n = len(labels)
    rows, cols = _edges(pattern, n)
    colour = _refine(n, rows, cols, labels)
    if colour is None:
        return None
    pairs = _pairs(colour)
    if not pairs:
        return None
    blocks = _independent(pairs, rows, cols, n)
    edges = set(zip(rows.tolist(), cols.tolist()))
    for block in sorted(blocks, key=len, reverse=True):
        mirror = list(range(n))
        for a, b in block:
            mirror[a], mirror[b] = b, a
        if all((mirror[i], mirror[j]) in edges for i, j in edges):
            return tuple(mirror)
    return None


def _edges(pattern: SparsityPattern, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The off-diagonal entries (row i, column j: x_j enters xdot_i)."""
    colptr = np.asarray(pattern.colptr, dtype=np.int64)
    rows = np.asarray(pattern.rowind, dtype=np.int64)
    cols = np.repeat(np.arange(n, dtype=np.int64), np.diff(colptr))
    off = rows != cols
    return rows[off], cols[off]


def _refine(n: int, rows: np.ndarray, cols: np.ndarray,
            labels: Sequence[Hashable]) -> np.ndarray | None:
    """Stable colouring: a state's colour, with the multisets of its successors' and
    predecessors' colours (random 64-bit codes per colour, summed with wrap-around: a collision
    only costs the proposal), until the number of classes stops growing; None if that takes
    more than _MAX_ROUNDS rounds (a long line whose ends differ)."""
    index: dict[Hashable, int] = {}
    colour = np.array([index.setdefault(lab, len(index)) for lab in labels], dtype=np.int64)
    rng = np.random.default_rng(20261215)
    classes = len(index)
    for _ in range(_MAX_ROUNDS):
        code = rng.integers(1, 2**63, size=(classes, 3), dtype=np.uint64)
        sig = code[colour, 0].copy()
        np.add.at(sig, cols, code[colour[rows], 1])  # x_j -> xdot_i: j hears of its successor i
        np.add.at(sig, rows, code[colour[cols], 2])  # and i of its predecessor j
        _, colour = np.unique(sig, return_inverse=True)
        colour = colour.reshape(-1).astype(np.int64)
        grown = int(colour.max()) + 1 if n else 0
        if grown == classes:
            return colour
        classes = grown
    return None


def _pairs(colour: np.ndarray) -> list[tuple[int, int]]:
    """The classes of exactly two states, as (smaller, larger) index pairs."""
    order = np.argsort(colour, kind="stable")
    counts = np.bincount(colour)
    starts = np.concatenate([[0], np.cumsum(counts)])
    return [(int(order[starts[c]]), int(order[starts[c] + 1]))
            for c in np.flatnonzero(counts == 2)]


def _independent(pairs: list[tuple[int, int]], rows: np.ndarray, cols: np.ndarray,
                 n: int) -> list[list[tuple[int, int]]]:
    """The pairs grouped into independent swaps: two pairs joined by an edge belong together
    unless swapping either alone keeps that edge on the pattern."""
    twin = list(range(n))
    pair_of = [-1] * n
    for k, (a, b) in enumerate(pairs):
        twin[a], twin[b] = b, a
        pair_of[a] = pair_of[b] = k
    edges = set(zip(rows.tolist(), cols.tolist()))
    parent = list(range(len(pairs)))

    def root(k: int) -> int:
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    for i, j in edges:
        p, q = pair_of[i], pair_of[j]
        if p < 0 or q < 0 or p == q:
            continue
        if (twin[i], j) not in edges or (i, twin[j]) not in edges:
            parent[root(p)] = root(q)
    blocks: dict[int, list[tuple[int, int]]] = {}
    for k, pair in enumerate(pairs):
        blocks.setdefault(root(k), []).append(pair)
    return list(blocks.values())
