"""State selection by the dummy-derivative method: which derivatives become algebraic.

Stage 4d.  S. E. Mattsson and G. Soederlind, "Index reduction in differential-algebraic
equations using dummy derivatives", SIAM J. Sci. Comput. 14(3), 1993, in structural form
(matchings instead of numerical ranks, as ModelingToolkit's `dummy_derivative_graph!`):

1. G := the highest-order equations that are derivatives of others; z := the highest-order
   unknowns occurring in them that are derivatives of others.
2. Choose |G| variables of z such that G can be matched onto them (a structurally nonsingular
   square block of dG/dz); they become *dummy derivatives*: algebraic unknowns, so their
   antiderivatives stop being states.
3. G := the equations G was differentiated from, keeping those that are derivatives
   themselves; z := the antiderivatives of the variables chosen in step 2, keeping those that
   are derivatives themselves.  Repeat from step 2 while G is not empty.

A variable is then a state when its derivative occurs in the graph and is not a dummy.

The choice in step 2 is greedy over rank classes, which makes it the best choice for that
order (the column sets a matching can cover form a matroid, and a greedy basis of a matroid is
optimal).  Candidates go first when their antiderivative is the worse state: lower stateSelect
priority (never < avoid < default < prefer < always), where an avoid/never further down the
chain lowers a non-always priority (making the column a dummy keeps those lower variables free
to be dummies too); then the higher-order antiderivative (der(x) is a worse state than a
variable the model names).  Within a class the matching decides, deterministically (smaller
indices first where it has a choice).  So `always` variables become states and `never` ones
do not wherever the level-by-level choice allows; where not, they are reported
(`unmet_always`, `unmet_never`), not raised: the caller decides between error and warning.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from hlc.ir.structure import (ALWAYS, DEFAULT, NEVER, NO_DIFF, UNASSIGNED, IndexReduction,
                              Matching, StateSelection, StructuralProblem)
from hlc.passes.structural.graph import diff_orders, invert_diff
from hlc.passes.structural.matching import maximum_matching
from hlc.passes.structural.pivoting import choose_by_pivoting


Pivot = Callable[[int, int], float]  # (equation, column) -> |dG_e/dz_c| at the start point
MAX_NUMERIC_LEVEL = 1500  # components of a level with more equations are chosen structurally


def select_states(r: IndexReduction, pivot: Pivot | None = None) -> StateSelection:
    """Choose dummy derivatives level by level, then read off the states.

    `pivot` (optional) gives numerical Jacobian entries of a level's equations at the start
    point.  Within each rank class the columns are then chosen by complete pivoting
    (Mattsson and Soederlind's numerical selection, done once at the start): for the Cartesian
    pendulum, the coordinate with the larger constraint gradient is computed from the
    constraint and the other stays a state.  Without it, or where the start point is
    numerically singular, the choice is structural.
    """
    g = r.graph
    var_antider = invert_diff(g.var_to_diff)
    eq_antider = invert_diff(r.eq_to_diff)
    order = diff_orders(g.var_to_diff)
    # Step 1: the top level.
    eqs = [e for e in range(g.n_eqs) if not g.eq_initial[e] and r.eq_to_diff[e] == NO_DIFF
           and eq_antider[e] != NO_DIFF]
    candidates = sorted({v for e in eqs for v in g.eq_neighbors[e]
                         if not g.known[v] and g.var_to_diff[v] == NO_DIFF
                         and var_antider[v] != NO_DIFF})
    dummies: list[int] = []
    while eqs:
        # Step 2: the best columns that make the level's equations matchable.
        ranked = sorted(candidates, key=lambda c: (_rank(c, g, var_antider, order), c))
        ranks = [_rank(c, g, var_antider, order) for c in ranked]
        chosen = _choose_level(eqs, ranked, ranks, g, pivot)
        dummies.extend(chosen)
        # Step 3: one order down.
        eqs = [eq_antider[e] for e in eqs if eq_antider[eq_antider[e]] != NO_DIFF]
        candidates = [var_antider[c] for c in chosen if var_antider[var_antider[c]] != NO_DIFF]
    dummy = [False] * g.n_vars
    for d in dummies:
        dummy[d] = True
    states = tuple(v for v in range(g.n_vars) if not g.known[v]
                   and g.var_to_diff[v] != NO_DIFF and not dummy[g.var_to_diff[v]])
    is_state = [False] * g.n_vars
    for v in states:
        is_state[v] = True
    return StateSelection(
        states=states, dummy_derivatives=tuple(sorted(dummies)),
        unmet_always=tuple(v for v in range(g.n_vars) if g.state_priority[v] == ALWAYS
                           and not g.known[v] and not is_state[v]),
        unmet_never=tuple(v for v in states if g.state_priority[v] == NEVER))


def _choose_level(eqs: Sequence[int], ranked: Sequence[int], ranks: Sequence[tuple[int, int]],
                  g: StructuralProblem, pivot: Pivot | None) -> list[int]:
    """The dummy derivatives of one level, chosen per connected component of its equations.

    Components (equations sharing candidate columns) are independent, so choosing them one by
    one gives the choice of the whole level at a fraction of the cost; numerical pivoting only
    evaluates structurally nonzero entries, against the largest entry of the whole level."""
    candidates = set(ranked)
    parent = list(range(len(eqs)))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i
    owner: dict[int, int] = {}
    for j, e in enumerate(eqs):
        for v in g.eq_neighbors[e]:
            if v in candidates:
                if v in owner:
                    parent[find(j)] = find(owner[v])
                else:
                    owner[v] = j
    groups: dict[int, list[int]] = {}
    for j in range(len(eqs)):
        groups.setdefault(find(j), []).append(j)
    position = {c: k for k, c in enumerate(ranked)}
    parts = []
    for members in groups.values():
        part_eqs = [eqs[j] for j in members]
        cols = sorted({v for e in part_eqs for v in g.eq_neighbors[e] if v in candidates},
                      key=position.__getitem__)
        parts.append((part_eqs, cols, [ranks[position[c]] for c in cols]))
    entry = None
    scale = 0.0
    if pivot is not None:
        nbrs = {e: frozenset(g.eq_neighbors[e]) for e in eqs}

        def entry(e: int, c: int) -> float:
            return pivot(e, c) if c in nbrs[e] else 0.0
        for part_eqs, cols, _ in parts:
            if len(part_eqs) <= MAX_NUMERIC_LEVEL:
                scale = max([scale] + [entry(e, c) for e in part_eqs for c in nbrs[e]
                                       if c in candidates])
    chosen: list[int] = []
    for part_eqs, cols, part_ranks in parts:
        picked = None
        if entry is not None and scale > 0.0 and len(part_eqs) <= MAX_NUMERIC_LEVEL:
            picked = choose_by_pivoting(part_eqs, cols, part_ranks, entry, scale,
                                        nonzeros=nbrs.__getitem__)
        if picked is None:
            picked = _choose(part_eqs, cols, g, part_ranks)
        chosen.extend(picked)
    return sorted(chosen)


def _rank(c: int, g: StructuralProblem, var_antider: Sequence[int],
          order: Sequence[int]) -> tuple[int, int]:
    """Rank class of a candidate column: smaller means a better dummy derivative."""
    s = var_antider[c]  # the variable that stops being a state if c is a dummy
    prio = g.state_priority[s]
    if prio != ALWAYS:
        u = var_antider[s]
        while u != NO_DIFF:
            if g.state_priority[u] < DEFAULT:
                prio = min(prio, g.state_priority[u])
            u = var_antider[u]
    return (prio, -order[s])


def _choose(eqs: Sequence[int], ranked: Sequence[int], g: StructuralProblem,
            ranks: Sequence[tuple[int, int]]) -> list[int]:
    """Columns of `ranked` that match every equation of `eqs`, best first; returned ascending.

    Greedy by rank class: a maximum matching of the candidates of the best class, extended
    (Hopcroft-Karp from the previous matching, which keeps every chosen column) with the next
    class, and so on until every equation is covered.  After each class the chosen columns are
    as many as any choice from the classes so far allows, which is what makes a greedy basis
    of a matroid optimal.
    """
    local = {c: k for k, c in enumerate(ranked)}  # candidate -> local index
    col_eqs: list[list[int]] = [[] for _ in ranked]  # per candidate: local equation indices
    for j, e in enumerate(eqs):
        for v in g.eq_neighbors[e]:
            k = local.get(v)
            if k is not None:
                col_eqs[k].append(j)
    allowed = [False] * len(ranked)
    matching = Matching((UNASSIGNED,) * len(ranked), (UNASSIGNED,) * len(eqs))
    k = 0
    while k < len(ranked) and matching.size < len(eqs):
        rank = ranks[k]
        while k < len(ranked) and ranks[k] == rank:
            allowed[k] = True
            k += 1
        matching = maximum_matching(col_eqs, len(eqs), eq_allowed=allowed, start=matching)
    return sorted(c for c, j in zip(ranked, matching.eq_to_var) if j != UNASSIGNED)
