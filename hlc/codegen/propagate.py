"""Copy and constant propagation over the right-hand side's plan blocks.

``a := b`` and ``a := 0`` (connector equations, the derivatives of fixed support angles, the
aliases index reduction leaves behind) are a quarter of the aircraft's right-hand-side
statements.  Their readers get the value itself instead, until the name is assigned again; the
assignments stay, because result files show them, and `live_blocks` then finds that the solver
does not need most of them (they move to `outputs`).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import symengine as se

from hlc.ir.plan import Assign, Block, LinearSystem, NonlinearSystem, block_targets

Expr = Any


def propagate_copies(blocks: list[Block] | tuple[Block, ...]) -> list[Block]:
    """`blocks` with every read of a copy or a constant replaced by its value."""
    value: dict[Any, Expr] = {}  # Symbol(copy) -> its value
    copies_of: dict[Any, list[Any]] = {}  # Symbol(source) -> the copies whose value it is
    out: list[Block] = []
    for b in blocks:
        if value:
            b = _replaced(b, value)
        for t in _written(b):  # assigned again: neither a copy nor a source any more
            sym = se.Symbol(t)
            value.pop(sym, None)
            for c in copies_of.pop(sym, []):
                value.pop(c, None)
        if isinstance(b, Assign) and (b.expr.is_Symbol or b.expr.is_Number):
            value[se.Symbol(b.target)] = b.expr
            if b.expr.is_Symbol:
                copies_of.setdefault(b.expr, []).append(se.Symbol(b.target))
        out.append(b)
    return out


def _written(b: Block) -> tuple[str, ...]:
    """The names a block may write (a torn system's fallback writes its whole loop)."""
    if isinstance(b, LinearSystem) and b.fallback is not None:
        return (*b.targets, *b.fallback.targets)
    return block_targets(b)


def _replaced(b: Block, value: dict[Any, Expr]) -> Block:
    def sub(e: Expr) -> Expr:  # (xreplace converts its whole dict: only the symbols e has)
        hits = {s: value[s] for s in e.free_symbols if s in value}
        return e.xreplace(hits) if hits else e

    if isinstance(b, Assign):
        e = sub(b.expr)
        return b if e is b.expr else Assign(b.target, e)
    if isinstance(b, LinearSystem):
        fallback = _replaced(b.fallback, value) if b.fallback is not None else None
        return replace(b, matrix=tuple(map(sub, b.matrix)), rhs=tuple(map(sub, b.rhs)),
                       fallback=fallback)
    own = {se.Symbol(t) for t in block_targets(b)}  # its tears and inner names read as they are
    if any(o in value for o in own):
        value = {k: v for k, v in value.items() if k not in own}
    inner = tuple(Assign(a.target, sub(a.expr)) for a in b.inner)
    jacobian = tuple(map(sub, b.jacobian)) if b.jacobian is not None else None
    return replace(b, inner=inner, residuals=tuple(map(sub, b.residuals)), jacobian=jacobian)
