"""Forward-mode (tangent) blocks for an analytic d xdot / d x, and the column coloring.

Given the ODE blocks and a seed direction `s` over the states, the tangent blocks compute
``dxdot = J s`` exactly: each assignment ``a := f(u1, u2, ...)`` gets ``da := sum_k df/duk * duk``
over the active inputs (those that depend on a state), with the partial derivatives taken by
symengine's `diff` at compile time (toolchain.md §4: about 100x faster than sympy).  Equation
systems are differentiated implicitly:

* ``A z = b``  ->  ``A dz = db - dA z``  (another LinearSystem, same matrix);
* ``F(tears; inner) = 0``  ->  ``J dtears = -dF|dtears=0``, J the given total Jacobian of the
  block or, when there is none, built column by column by tangent passes with unit seeds.

Non-smooth functions are differentiated piecewise (abs' = sign, max' = the derivative of the
active argument, sign/floor/ceil' = 0), as the integrator sees them between events.  The output
is ordinary plan blocks (`Assign`, `LinearSystem`) over synthetic work-array names, lowered by
the same code as the model itself.  With the columns grouped so that no two columns of a group
share a row (greedy coloring, Curtis-Powell-Reid), one tangent evaluation per group fills the
whole Jacobian (runtime: `hlc_jacobian_forward`).

A group seeds only a few columns, and in a transmission most of the model does not depend on
them: `segment_tangent` cuts the tangent blocks into short runs that know which columns they
read (transitively), so that each group runs only the segments it reaches (the LRX-350
aircraft: a Jacobian costs ~25 tangent passes instead of 134; bench/README.md).
"""

from __future__ import annotations

from collections import ChainMap
from dataclasses import dataclass
from typing import Any, Mapping, MutableMapping, Sequence

import symengine as se

from hlc.codegen.lower import Storage
from hlc.ir.plan import (Assign, Block, LinearSystem, NonlinearSystem, SparsityPattern,
                         live_blocks)
from hlc.passes.symbolic.calculus import fold_piecewise

Expr = Any
_NONSMOOTH = (se.Abs, se.Max, se.Min, se.sign, se.floor, se.ceiling)
ZERO = se.Integer(0)


def color_columns(pattern: SparsityPattern, n: int) -> list[list[int]]:
    """Greedy coloring: groups of columns of which no two share a row."""
    colptr, rowind = pattern.colptr, pattern.rowind
    rows_of = [rowind[colptr[j]:colptr[j + 1]] for j in range(n)]
    cols_of_row: list[list[int]] = [[] for _ in range(n)]
    for j in range(n):
        for i in rows_of[j]:
            cols_of_row[i].append(j)
    color = [-1] * n
    groups: list[list[int]] = []
    for j in range(n):
        taken = {color[k] for i in rows_of[j] for k in cols_of_row[i] if k < j}
        c = 0
        while c in taken:
            c += 1
        color[j] = c
        if c == len(groups):
            groups.append([])
        groups[c].append(j)
    return groups


class ForwardMode:
    """Builds the tangent blocks of a block list (see module docstring)."""

    def __init__(self, storage: Storage, seeds: Mapping[str, Expr], outputs: Mapping[str, str]):
        self.storage = storage
        self.tan: dict[str, Expr] = dict(seeds)  # active name -> its tangent (an expression)
        self.outputs = outputs  # names whose tangent has a fixed cell (the derivatives)
        self.blocks: list[Block] = []

    # ---------------------------------------------------------------- helpers
    def _cell(self) -> str:
        return self.storage.w(self.storage.alloc(1))

    def _slot(self, name: str) -> str:
        return self.outputs.get(name) or self._cell()

    def tangent(self, expr: Expr, tan: Mapping[str, Expr]) -> Expr | None:
        """The directional derivative of expr given the tangents `tan`; None when it is
        structurally zero (no active input, or only if-expressions whose branches' derivatives
        are all 0: friction and loss modes, whose tangents were chains of `c ? 0.0 : 0.0`)."""
        active = [s for s in expr.free_symbols if s.name in tan]
        if not active:
            return None
        frozen = expr.atoms(*_NONSMOOTH)
        # if-expressions no tangent flows into are held as symbols too: constant here, they
        # leave no zero-valued branches to fold (friction modes nest them five deep)
        held = [p for p in expr.atoms(se.Piecewise) if p.free_symbols.isdisjoint(active)]
        body, back = expr, {}
        if frozen or held:
            rep = {a: se.Dummy() for a in [*frozen, *held]}
            body = expr.xreplace(rep)
            back = {d: a for a, d in rep.items()}
        terms = [body.diff(s) * tan[s.name] for s in active]
        if frozen:
            inside = body.free_symbols
            for d, a in back.items():
                if d in inside and a in frozen:
                    da = self._nonsmooth(a, tan)
                    if da is not None:
                        terms.append(body.diff(d) * da)
        total = fold_piecewise(se.Add(*terms).xreplace(back) if back else se.Add(*terms))
        return None if total == ZERO else total

    def _nonsmooth(self, f: Expr, tan: Mapping[str, Expr]) -> Expr | None:
        kind = type(f).__name__
        if kind in ("sign", "floor", "ceiling"):
            return None
        if kind == "Abs":
            (u,) = f.args
            du = self.tangent(u, tan)
            return None if du is None else se.sign(u) * du
        # Max / Min: the derivative of the argument that is selected (first one on ties)
        args = list(f.args)
        pick = (lambda a, b: a >= b) if kind == "Max" else (lambda a, b: a <= b)
        best, dbest = args[0], self.tangent(args[0], tan)
        dbest = ZERO if dbest is None else dbest
        for a in args[1:]:
            da = self.tangent(a, tan)
            da = ZERO if da is None else da
            dbest = se.Piecewise((dbest, pick(best, a)), (da, True))
            best = se.Max(best, a) if kind == "Max" else se.Min(best, a)
        return dbest

    # ---------------------------------------------------------------- blocks
    def run(self, blocks: Sequence[Block]) -> list[Block]:
        """Tangent blocks of `blocks`, pruned to what the derivatives' tangents need."""
        for b in blocks:
            if isinstance(b, Assign):
                self._assign(b, self.tan, self._slot, self.tan)
            elif isinstance(b, LinearSystem):
                self._linear(b)
            else:
                self._nonlinear(b)
        return live_blocks(self.blocks, set(self.outputs.values()))

    def _assign(self, a: Assign, tan: Mapping[str, Expr], slot, into: MutableMapping) -> None:
        te = self.tangent(a.expr, tan)
        if te is None:
            into.pop(a.target, None)
            return
        if isinstance(te, se.Symbol) and a.target not in self.outputs:
            into[a.target] = te  # a copy (`w := x`, connector aliases): its readers read te
            return
        name = slot(a.target)
        self.blocks.append(Assign(name, te))
        into[a.target] = se.Symbol(name)

    def _linear(self, ls: LinearSystem) -> None:
        n = len(ls.targets)
        dA = [self.tangent(e, self.tan) for e in ls.matrix]
        db = [self.tangent(e, self.tan) for e in ls.rhs]
        if all(d is None for d in dA) and all(d is None for d in db):
            for t in ls.targets:
                self.tan.pop(t, None)
            return
        zs = [se.Symbol(t) for t in ls.targets]
        rhs = []
        for i in range(n):
            terms = [] if db[i] is None else [db[i]]
            terms += [-dA[i * n + j] * zs[j] for j in range(n) if dA[i * n + j] is not None]
            rhs.append(se.Add(*terms) if terms else ZERO)
        slots = tuple(self._slot(t) for t in ls.targets)
        # a torn mixed system's tangent has no fallback: in a singular locked mode it takes the
        # torn system's minimum-norm split, which approximates the whole loop's (exact where the
        # states' derivatives do not depend on the split); only Newton's convergence sees it
        self.blocks.append(LinearSystem(slots, ls.matrix, tuple(rhs), mixed=ls.mixed))
        for t, s in zip(ls.targets, slots):
            self.tan[t] = se.Symbol(s)

    def _nonlinear(self, nls: NonlinearSystem) -> None:
        n = len(nls.tears)
        # phase 1: the tangent of the residuals with the tears held fixed
        local: dict[str, Expr] = {}
        chain = ChainMap(local, self.tan)
        for a in nls.inner:
            self._assign(a, chain, lambda _t: self._cell(), local)
        r0 = [self.tangent(r, chain) for r in nls.residuals]
        if not local and all(r is None for r in r0):
            for name in list(nls.tears) + [a.target for a in nls.inner]:
                self.tan.pop(name, None)
            return
        # the block's total Jacobian d residual / d tears
        if nls.jacobian is not None:
            matrix = tuple(nls.jacobian)
        else:
            entries: list[Expr] = [ZERO] * (n * n)
            for k, tear in enumerate(nls.tears):
                unit: dict[str, Expr] = {tear: se.Integer(1)}
                for a in nls.inner:
                    self._assign(a, unit, lambda _t: self._cell(), unit)
                for i, r in enumerate(nls.residuals):
                    d = self.tangent(r, unit)
                    if d is not None:
                        cell = self._cell()
                        self.blocks.append(Assign(cell, d))
                        entries[i * n + k] = se.Symbol(cell)
            matrix = tuple(entries)
        slots = tuple(self._slot(t) for t in nls.tears)
        rhs = tuple(ZERO if r is None else -r for r in r0)
        self.blocks.append(LinearSystem(slots, matrix, rhs))
        # phase 2: the inner variables' tangents with the tears' tangents known
        for t, s in zip(nls.tears, slots):
            self.tan[t] = se.Symbol(s)
        for a in nls.inner:
            self._assign(a, self.tan, self._slot, self.tan)


@dataclass(frozen=True)
class TangentSegment:
    """Consecutive tangent blocks that run (or are skipped) together.

    `columns`: the states whose seeds the blocks read, through any chain of tangent cells; for a
    group that seeds none of them every value the blocks compute is 0, so the runtime skips them
    and only has to make sure that the `cells` they write read as 0 (hlc_jacobian_forward).
    A block that reads no seed at all (an entry of a nonlinear block's own Jacobian, built with
    unit seeds on its tears) computes what its readers need for every group: all columns."""

    blocks: tuple[Block, ...]
    columns: frozenset[int]
    cells: tuple[str, ...]
    ops: int  # symengine operations of the blocks' expressions (their cost)


def _reads_writes(b: Block) -> tuple[list[Expr], tuple[str, ...]]:
    if isinstance(b, Assign):
        return [b.expr], (b.target,)
    if isinstance(b, LinearSystem):
        return list(b.exprs()), b.targets
    raise TypeError(f"a tangent block is an Assign or a LinearSystem, not {type(b).__name__}")


def segment_tangent(blocks: Sequence[Block], seed_column: Mapping[str, int],
                    max_ops: int) -> list[TangentSegment]:
    """Cut `blocks` (ForwardMode output, in order) into segments of about `max_ops`
    operations; `seed_column` maps each seed cell to its state index."""
    columns_of: dict[str, frozenset[int]] = {k: frozenset((j,)) for k, j in seed_column.items()}
    every = frozenset(seed_column.values())
    segments: list[TangentSegment] = []
    run: list[Block] = []
    run_columns: set[int] = set()
    run_cells: list[str] = []
    run_ops = 0

    def close() -> None:
        if run:
            segments.append(TangentSegment(tuple(run), frozenset(run_columns), tuple(run_cells),
                                           run_ops))

    for b in blocks:
        exprs, targets = _reads_writes(b)
        cols: set[int] = set()
        for e in exprs:
            for sym in e.free_symbols:
                cols.update(columns_of.get(sym.name, ()))
        frozen = frozenset(cols)
        for t in targets:
            columns_of[t] = frozen
        ops = sum(se.count_ops(e) for e in exprs) + len(targets)
        if run and run_ops + ops > max_ops:
            close()
            run, run_columns, run_cells, run_ops = [], set(), [], 0
        run.append(b)
        run_columns |= cols or every
        run_cells.extend(targets)
        run_ops += ops
    close()
    return segments


def _joined(segments: list[TangentSegment]) -> TangentSegment:
    return TangentSegment(tuple(b for sg in segments for b in sg.blocks),
                          frozenset().union(*(sg.columns for sg in segments)),
                          tuple(c for sg in segments for c in sg.cells),
                          sum(sg.ops for sg in segments))


def fit_segments(segments: list[TangentSegment], groups: list[list[int]],
                 max_share: float) -> list[TangentSegment]:
    """Segments for these column groups: consecutive ones that the same groups reach are
    joined (they run together anyway), and if an average group would still run more than
    `max_share` of the tangent's operations, all of them are (segments would cost more C
    functions than they save: a chain, whose few groups each reach much of it)."""
    if not segments:
        return segments
    group_of = {j: g for g, cols in enumerate(groups) for j in cols}
    masks = [frozenset(group_of[j] for j in sg.columns) for sg in segments]
    total = sum(sg.ops for sg in segments) or 1
    share = sum(sg.ops * len(m) for sg, m in zip(segments, masks)) / (total * len(groups))
    if share > max_share:
        return [_joined(segments)]
    runs: list[list[TangentSegment]] = [[segments[0]]]
    for sg, mask, last in zip(segments[1:], masks[1:], masks):
        if mask == last:
            runs[-1].append(sg)
        else:
            runs.append([sg])
    return [run[0] if len(run) == 1 else _joined(run) for run in runs]


def order_groups(groups: list[list[int]], segments: list[TangentSegment]) -> list[list[int]]:
    """The column groups in the order that zeroes the fewest work cells between them.

    A group runs the segments that read its columns; before it, the runtime zeroes the cells of
    the segments the previous group ran and this one does not (runtime/src/jacobian.c). The
    values do not depend on the order, so it is chosen greedily: from the first group, always
    the group whose transition zeroes the fewest cells next (ties: the lower index). The
    aircraft: 81k cells zeroed per Jacobian in colouring order, 14k in this one."""
    if len(groups) < 3 or len(segments) < 2:
        return groups
    runs = [frozenset(s for s, sg in enumerate(segments) if not sg.columns.isdisjoint(g))
            for g in groups]
    size = [len(sg.cells) for sg in segments]
    left = set(range(1, len(groups)))
    order = [0]
    while left:
        last = runs[order[-1]]
        nxt = min(left, key=lambda g: (sum(size[s] for s in last - runs[g]), g))
        order.append(nxt)
        left.remove(nxt)
    return [groups[g] for g in order]
