"""Small symbolic tools on symengine expressions: time derivatives, solving, linear coefficients.

Kept deliberately narrow (no general `solve`: 26 ms per equation in sympy and it returns sets):
an equation is solved for a variable only when it is linear in it, by the coefficient
``a = d expr / d v`` and the rest ``b = expr(v = 0)``: ``v = -b / a``.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any, Callable, Iterable

import symengine as se

Expr = Any


def diff(expr: Expr, var: Any) -> Expr:
    """d expr / d var, with abs/min/max as their piecewise forms and the piecewise-constant
    functions (sign, floor, ceil) treated as constants -- symengine leaves those as
    unevaluated `Derivative`s."""
    return _diff(expr, var, _parts(expr)[1])


def _diff(expr: Expr, var: Any, nonsmooth: bool) -> Expr:
    """`diff`, told whether expr may hold a nonsmooth function (False: it holds none)."""
    if not nonsmooth:
        return se.diff(expr, var)
    frozen: dict[Any, Any] = {}
    smooth = _smooth_form(expr, frozen)
    d = se.diff(smooth, var)
    return d.xreplace({s: f for f, s in frozen.items()}) if frozen else d


def time_derivative(expr: Expr, derivative_of: Callable[[Any], Expr]) -> Expr:
    """d expr / dt by the chain rule; `derivative_of(symbol)` gives each symbol's derivative
    (0 for parameters, 1 for time, the der(...) symbol for unknowns)."""
    out: Expr = se.Integer(0)
    for s in sorted(expr.free_symbols, key=lambda s: s.name):
        d = derivative_of(s)
        if d != 0:
            out += diff(expr, s) * d
    return out


_NONSMOOTH_NAMES = {"abs", "max", "min", "sign", "floor", "ceiling"}


def _function_names(e: Expr) -> set[str]:
    return {type(f).__name__.lower() for f in e.atoms(se.Function)} if e.args else set()


@lru_cache(maxsize=256)
def _parts(expr: Expr) -> tuple[tuple[tuple[Expr, set[Any]], ...], bool]:
    """(expr's Piecewise parts with their free symbols, whether a nonsmooth function occurs
    in it): asked once per expression, not once per variable it is differentiated by."""
    if not expr.args:
        return (), False
    pieces = tuple((p, p.free_symbols) for p in expr.atoms(se.Piecewise))
    return pieces, bool(_NONSMOOTH_NAMES.intersection(_function_names(expr)))


def _smooth_form(e: Expr, frozen: dict[Any, Any]) -> Expr:
    if not e.args:
        return e
    name = type(e).__name__.lower()
    if name in ("sign", "floor", "ceiling"):
        if e not in frozen:
            frozen[e] = se.Symbol(f"__const{len(frozen)}")
        return frozen[e]
    args = [_smooth_form(a, frozen) for a in e.args]
    if name == "abs":
        u = args[0]
        return se.Piecewise((u, se.Ge(u, 0)), (-u, se.true))
    if name in ("max", "min") and len(args) == 2:
        a, b = args
        return se.Piecewise((a, se.Ge(a, b) if name == "max" else se.Le(a, b)), (b, se.true))
    return rebuild(e, args)


def rebuild(e: Expr, args: list[Expr]) -> Expr:
    """`e` with new arguments (symengine's Piecewise takes pairs; relations and And/Or have no
    `.func`)."""
    if isinstance(e, se.Piecewise):
        return se.Piecewise(*zip(args[::2], args[1::2]))
    return getattr(e, "func", type(e))(*args)


def depends_on(expr: Expr, symbols: set[Any]) -> bool:
    return not expr.free_symbols.isdisjoint(symbols)


def split(expr: Expr, var: Any) -> tuple[Expr, Expr]:
    """(terms of a sum that contain `var`, the rest), so the rest is never differentiated."""
    if isinstance(expr, se.Add):
        with_var = [t for t in expr.args if var in t.free_symbols]
        rest = [t for t in expr.args if var not in t.free_symbols]
        return se.Add(*with_var), se.Add(*rest)
    return (expr, se.Integer(0)) if var in expr.free_symbols else (se.Integer(0), expr)


def _coefficient(expr: Expr, var: Any) -> Expr:
    """d expr / d var with every Piecewise whose branches agree folded: the derivative of an
    if-expression leaves ``Piecewise((0, c), (0, True))`` behind (MSL's backlash and loss
    equations, `initial()` branches), which made unknowns with the coefficient 1 look
    unsolvable -- the aircraft had 938 linear systems instead of 218, most of them 1 x 1.

    Piecewise parts free of `var` are held as symbols while differentiating, so they leave
    no zero-valued Piecewise behind to fold (the aircraft's friction mode expressions nest
    them five deep: folding their derivatives cost its build 1.6 s)."""
    pieces, nonsmooth = _parts(expr)
    held = {p: se.Symbol(f"__piece{i}") for i, (p, symbols) in enumerate(pieces)
            if var not in symbols}
    if not held:
        return fold_piecewise(_diff(expr, var, nonsmooth))
    d = _diff(expr.xreplace(held), var, nonsmooth)
    return fold_piecewise(d.xreplace({s: p for p, s in held.items()}))


def coefficient(expr: Expr, var: Any) -> tuple[Expr, Expr] | None:
    """(a, b) with ``expr == a*var + b`` and `a` free of var, or None if not linear."""
    dep, rest = split(expr, var)
    if dep == 0:
        return None
    a = _coefficient(dep, var)
    if a == 0 or var in a.free_symbols or _has_piecewise(a):
        return None
    return a, rest + dep.xreplace({var: se.Integer(0)})


def linear_coefficients(expr: Expr, variables: Iterable[Any]) -> dict[Any, Expr]:
    """{var: a} for each of `variables` that `expr` is linear in (``expr == a*var + b``, `a`
    free of var and of piecewise parts): `coefficient`'s `a` for many variables at once, the
    sum's terms and their symbols taken apart once (structural analysis asks this of every
    equation and each of its unknowns)."""
    terms = expr.args if isinstance(expr, se.Add) else (expr,)
    symbols = [t.free_symbols for t in terms]
    out: dict[Any, Expr] = {}
    for var in variables:
        dep = [t for t, fs in zip(terms, symbols) if var in fs]
        if not dep:
            continue
        a = _coefficient(se.Add(*dep), var)
        if a != 0 and var not in a.free_symbols and not _has_piecewise(a):
            out[var] = a
    return out


def solve_linear(expr: Expr, var: Any) -> Expr | None:
    """The solution of ``0 = expr`` for `var` if expr is linear in var with a coefficient that
    does not depend on var, else None.  (A coefficient that may vanish at run time -- e.g.
    J*a = tau with a parameter J -- is accepted: division by zero is then a run-time error.)"""
    ab = coefficient(expr, var)
    if ab is None:
        return None
    a, b = ab
    if a == 1:
        return -b
    if a == -1:
        return b
    return -b / a


def linear_system(residuals: Iterable[Expr], unknowns: list[Any]
                  ) -> tuple[list[Expr], list[Expr]] | None:
    """(A row-major, b) with ``A u = b`` if the residuals are linear in the unknowns with
    coefficients free of them, else None."""
    rows, rhs = [], []
    zero = {u: se.Integer(0) for u in unknowns}
    uset = set(unknowns)
    for r in residuals:
        dep_terms, rest = _split_many(r, uset)
        for u in unknowns:
            a = _coefficient(dep_terms, u) if u in dep_terms.free_symbols else se.Integer(0)
            if depends_on(a, uset):  # (a piecewise coefficient in known quantities is fine)
                return None
            rows.append(a)
        rhs.append(-(rest + dep_terms.xreplace(zero)))
    return rows, rhs


def _split_many(expr: Expr, symbols: set[Any]) -> tuple[Expr, Expr]:
    if isinstance(expr, se.Add):
        dep = [t for t in expr.args if not t.free_symbols.isdisjoint(symbols)]
        rest = [t for t in expr.args if t.free_symbols.isdisjoint(symbols)]
        return se.Add(*dep), se.Add(*rest)
    return (expr, se.Integer(0)) if not expr.free_symbols.isdisjoint(symbols) \
        else (se.Integer(0), expr)


def _has_piecewise(e: Expr) -> bool:
    return bool(e.args) and bool(e.atoms(se.Piecewise))


def fold_piecewise(e: Expr) -> Expr:
    """`e` with every Piecewise whose branches are all the same value replaced by that value
    (derivatives of if-expressions leave ``Piecewise((0, c), (0, True))`` behind).

    In rounds, each one `xreplace` of all the Piecewise parts found foldable: a part whose
    values agree only once the parts inside them are folded goes in a later round (there
    are as many as parts are nested). Folding each part's arguments first asked every part
    for its own Piecewise atoms, which cost the aircraft's build 1-2 s."""
    while e.args:
        folded = {}
        for p in e.atoms(se.Piecewise):
            values = p.args[::2]
            if all(v == values[0] for v in values[1:]):
                folded[p] = values[0]
        if not folded:
            break
        e = e.xreplace(folded)
    return e
