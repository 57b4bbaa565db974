"""Reassembly: apply the structural decisions to the symbolic equations -> `SimPlan`.

Stage 5, the only module that holds both integer decisions and symengine expressions.
1. Build the integer problem from the DAE (incidence; solvable = linear with a coefficient in
   parameters only).
2. Run structural analysis (index reduction, state selection, BLT, tearing).
3. Differentiate the equations Pantelides chose, symbolically.
4. Lay out storage (states, derivatives, reals, parameters) and turn every block into
   assignments, small linear systems or torn nonlinear systems.
5. Derive the sparsity pattern of d xdot / d x by propagating dependencies through the blocks.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Callable, Iterable

import symengine as se

from hlc import __version__
from hlc.diagnostics import Diagnostic, Span, error
from hlc.ir import plan as P
from hlc.ir.dae import INITIAL_ONLY, SAMPLE, STATE_EVENT, TIME_EVENT, Dae, DaeVar
from hlc.ir.structure import (NO_DIFF, AlgebraicLoop, AssignBlock, IndexReduction, Schedule,
                              StructuralResult)
from hlc.passes.structural.consistency import StructuralSingularity
from hlc.passes.structural.graph import ProblemBuilder
from hlc.passes.structural.pipeline import analyze
from hlc.passes.structural.tearing import GreedyTearing
from hlc.passes.symbolic.calculus import (diff, linear_coefficients, linear_system,
                                          solve_linear, time_derivative)
from hlc.passes.symbolic.to_dae import TIME



@dataclass
class _Model:
    """Working state: the DAE's symbols by column, and every equation's expression."""

    dae: Dae
    symbols: list[Any]  # per column of the structural graph
    column: dict[Any, int]  # symbol -> column
    params: set[Any]  # parameter symbols
    modes: set[Any]  # symbols constant between events: discrete, pre(), rel(), initial()
    exprs: list[Any]  # per equation (row) of the augmented graph
    labels: list[str]
    spans: list[Span]
    starts: dict[str, Any]  # unknown name -> start expression


def build_problem(dae: Dae) -> tuple[Any, _Model]:
    """Step 1: the integer problem (and the symbol tables to map its answers back)."""
    b = ProblemBuilder()
    symbols: list[Any] = []
    column: dict[Any, int] = {}
    for v in dae.unknowns:
        column[se.Symbol(v.name)] = b.var(v.name, priority=v.state_priority)
        symbols.append(se.Symbol(v.name))
    residuals = list(dae.equations) + list(dae.initial_equations)
    for r in residuals:  # der(x) columns, in a stable order
        for s in sorted(r.expr.free_symbols, key=lambda s: s.name):
            if s.name.startswith("der(") and s not in column:
                base = se.Symbol(s.name[4:-1])
                if base not in column:
                    raise error("E501", f"`{s.name}` of a known quantity (an input or "
                                "parameter) cannot be simulated yet", r.span)
                column[s] = b.der(column[base], s.name)
                symbols.append(s)
    params = {se.Symbol(p.name) for p in dae.parameters} | {se.Symbol(n) for n in dae.inputs}
    modes = _modes(dae)
    for k, r in enumerate(residuals):
        cols = sorted({column[s] for s in r.expr.free_symbols if s in column})
        coef = linear_coefficients(r.expr, [symbols[c] for c in cols])
        solvable = [c for c in cols if symbols[c] in coef
                    and all(s in params or s == TIME for s in coef[symbols[c]].free_symbols)]
        b.equation(r.label, cols, solvable, initial=k >= len(dae.equations))
    model = _Model(dae, symbols, column, params, modes, [r.expr for r in residuals],
                   [r.label for r in residuals], [r.span for r in residuals],
                   {v.name: v.start for v in dae.unknowns if v.start is not None})
    return b.build(), model


def _modes(dae: Dae) -> set[Any]:
    """The symbols that are constant between events (besides parameters)."""
    out = {se.Symbol("initial()"), se.Symbol("terminal()")}
    for d in dae.discrete:
        out |= {se.Symbol(d.name), se.Symbol(f"pre({d.name})")}
    out |= {se.Symbol(r.name) for r in dae.relations}
    return out


def reassemble(dae: Dae) -> tuple[P.SimPlan, StructuralResult, list[Diagnostic]]:
    """Steps 1-5: the simulation plan of a DAE, the structural result, and warnings."""
    problem, m = build_problem(dae)                        # 1. integer problem
    try:                                                   # 2. structural analysis, with
        result = analyze(problem,                          #    3. Pantelides' equations
                         pivots=lambda r: _pivots(r, m))
    except StructuralSingularity as exc:
        raise _singular(exc, m) from None
    graph = result.graph
    layout = _Layout(result, m)                            # 4. storage
    ode = _blocks(result.simulation, m, layout)
    init, warnings = _init_blocks(result, m, layout)
    ode = _after_initialization(ode)                       #    initial() = false from here on
    hybrid = _hybrid(m, layout, ode)                       #    discrete part
    pattern = _pattern(ode, layout)                        # 5. Jacobian sparsity
    nominals = {v.name: abs(v.nominal) for v in dae.unknowns if v.nominal}
    nominal = tuple(nominals.get(graph.var_names[c], 1.0) for c in layout.state_cols)
    plan = P.SimPlan(
        name=dae.name, description=dae.description, states=layout.states,
        derivatives=layout.derivatives, reals=layout.reals, parameters=layout.parameters,
        discrete=layout.discrete, aliases=layout.aliases, init_blocks=tuple(init),
        ode_blocks=tuple(ode), state_nominal=nominal, experiment=dae.experiment,
        jacobian_pattern=pattern, generator=f"hlc {__version__}", **hybrid)
    return plan, result, warnings


def _pivots(reduction: IndexReduction, m: _Model) -> Callable[[int, int], float]:
    """(equation, column) -> |d expr / d column| at the start point (for state selection)."""
    _differentiate(reduction, m)
    values: dict[Any, Any] = {}
    cache: dict[tuple[int, int], float] = {}

    def entry(e: int, c: int) -> float:
        key = (e, c)
        if key not in cache:
            if not values:
                values.update(_start_point(m))  # only when a level is actually pivoted
            try:
                d = diff(m.exprs[e], m.symbols[c])
                # own symbols only: xreplace converts the whole dict on every call
                w = abs(float(d.xreplace({s: values[s] for s in d.free_symbols if s in values})))
            except (TypeError, RuntimeError, ValueError, ZeroDivisionError):
                w = 0.0
            cache[key] = w if w == w and w != float("inf") else 0.0
        return cache[key]
    return entry


def _start_point(m: _Model) -> dict[Any, Any]:
    """Numbers for every symbol: parameter values, start values (0 without), time 0."""
    values: dict[Any, Any] = {TIME: se.Integer(0)}
    for p in m.dae.parameters:
        if not p.value.free_symbols:
            values[se.Symbol(p.name)] = p.value
    def value(e: Any) -> Any:  # own symbols only: xreplace converts the whole dict per call
        return e.xreplace({s: values[s] for s in e.free_symbols if s in values})
    for block in _parameter_blocks(m.dae):  # dependent parameters, in dependency order
        assert isinstance(block, P.Assign)
        values[se.Symbol(block.target)] = value(block.expr)
    values[se.Symbol("initial()")] = se.Integer(1)
    values[se.Symbol("terminal()")] = se.Integer(0)
    for r in m.dae.relations:
        values[se.Symbol(r.name)] = se.Integer(0)
    for d in m.dae.discrete:
        start = value(d.start)
        values[se.Symbol(d.name)] = values[se.Symbol(f"pre({d.name})")] = start
    for sym in m.symbols:
        start = m.starts.get(sym.name)
        values[sym] = value(start) if start is not None else se.Integer(0)
    return values


def _differentiate(reduction: IndexReduction, m: _Model) -> None:
    """Symbolic time derivatives of the equations Pantelides chose (once)."""
    graph = reduction.graph
    if len(m.exprs) == graph.n_eqs:
        return
    for new_var, _ in reduction.new_vars:
        if new_var >= len(m.symbols):
            sym = se.Symbol(graph.var_names[new_var])
            m.symbols.append(sym)
            m.column[sym] = new_var
    params = m.params

    def derivative_of(s: Any) -> Any:
        if s == TIME:
            return se.Integer(1)
        if s in params or s not in m.column:  # parameters, discrete values, relations
            return se.Integer(0)
        d = graph.var_to_diff[m.column[s]]
        assert d != NO_DIFF, f"no derivative column for {s}"
        return m.symbols[d]

    for new_eq, from_eq in reduction.differentiated:
        assert new_eq == len(m.exprs)
        m.exprs.append(time_derivative(m.exprs[from_eq], derivative_of))
        m.labels.append(f"der({m.labels[from_eq]})")
        m.spans.append(m.spans[from_eq])


class _Layout:
    """Which vector and index every column, parameter and alias lives in."""

    def __init__(self, result: StructuralResult, m: _Model):
        graph = result.graph
        dae = m.dae
        info = {v.name: v for v in dae.unknowns}
        self.state_cols = list(result.selection.states)
        der_cols = [graph.var_to_diff[c] for c in self.state_cols]
        self.slot_of: dict[str, P.Slot] = {}
        self.states = tuple(self._slot(graph.var_names[c], P.STATE, i, info)
                            for i, c in enumerate(self.state_cols))
        self.derivatives = tuple(self._slot(graph.var_names[c], P.DERIVATIVE, i, info)
                                 for i, c in enumerate(der_cols))
        taken = set(self.state_cols) | set(der_cols)
        real_cols = [c for c in range(graph.n_vars) if c not in taken]
        self.reals = tuple(self._slot(graph.var_names[c], P.REAL, i, info)
                           for i, c in enumerate(real_cols))
        self.parameters = tuple(self._parameters(dae))
        self.discrete = tuple(P.Slot(d.name, P.DISCRETE, i, d.type, d.unit, d.description,
                                     d.output) for i, d in enumerate(dae.discrete))
        self.slot_of.update((d.name, d) for d in self.discrete)
        self.aliases = tuple(P.Alias(a.name, a.target, a.negate, a.unit, a.description)
                             for a in dae.aliases)

    def _slot(self, name: str, kind: str, index: int, info: dict[str, DaeVar]) -> P.Slot:
        v = info.get(name)
        slot = P.Slot(name, kind, index, "Real", v.unit if v else "", v.description if v else "")
        self.slot_of[name] = slot
        return slot

    def _parameters(self, dae: Dae) -> list[P.Parameter]:
        out = []
        for i, p in enumerate(dae.parameters):
            slot = P.Slot(p.name, P.PARAM, i, p.type, p.unit, p.description)
            self.slot_of[p.name] = slot
            value = p.value
            constant = not value.free_symbols
            default = _float(value) if constant else 0.0
            # structural parameters shaped the model: they cannot change at run time
            dependent = None if constant and not p.structural else value
            out.append(P.Parameter(slot, default, dependent))
        return out


def _float(x: Any) -> float:
    if x == se.true:
        return 1.0
    if x == se.false:
        return 0.0
    return float(x)


def _blocks(schedule: Schedule, m: _Model, layout: _Layout, *, tear_mixed: bool = True
            ) -> list[P.Block]:
    """The plan blocks of a schedule; `tear_mixed` False (initialization, which runs once)
    keeps mixed loops whole: their torn form would need the whole loop as well."""
    out: list[P.Block] = []
    for block in schedule.blocks:
        if isinstance(block, AssignBlock):
            out.append(_assign(block.eq, block.var, m))
        else:
            out += _loop(block, m, tear_mixed)
    return out


def _assign(eq: int, var: int, m: _Model) -> P.Block:
    sym = m.symbols[var]
    sol = solve_linear(m.exprs[eq], sym)
    if sol is None:  # not explicitly solvable: a one-variable Newton iteration
        return P.NonlinearSystem((sym.name,), (), (m.exprs[eq],),
                                 (diff(m.exprs[eq], sym),), m.labels[eq])
    return P.Assign(sym.name, sol)


def _loop(block: AlgebraicLoop, m: _Model, tear_mixed: bool) -> list[P.Block]:
    """A torn loop: the causal assignments expressed in the tears, then either one small
    linear system in the tears (followed by the assignments) or a Newton iteration."""
    label = "; ".join(m.labels[e] for e in block.eqs[:4]) + (" ..." if len(block.eqs) > 4 else "")
    mixed = _mixed(block, m, label, tear_mixed)
    if mixed is not None:
        return mixed
    inner: list[P.Assign] = []
    for eq, var in block.causal:
        sol = solve_linear(m.exprs[eq], m.symbols[var])
        if sol is None:
            raise error("E504", f"`{m.labels[eq]}` cannot be solved for "
                        f"`{m.symbols[var].name}`", m.spans[eq])
        inner.append(P.Assign(m.symbols[var].name, sol))
    tears = [m.symbols[v] for v in block.tears]
    residuals = [m.exprs[e] for e in block.residuals]
    reduced = _in_tears(inner, residuals)
    jacobian = None
    if reduced is not None:
        lin = linear_system(reduced, tears)
        if lin is not None:
            matrix, rhs = lin
            system = P.LinearSystem(tuple(t.name for t in tears), tuple(matrix), tuple(rhs))
            return [system, *inner]
        # the residuals in the tears alone: their derivatives are the torn block's total
        # Jacobian (through the inner assignments), for an analytic Newton iteration
        jacobian = tuple(diff(r, t) for r in reduced for t in tears)
    return [P.NonlinearSystem(tuple(t.name for t in tears), tuple(inner), tuple(residuals),
                              jacobian, label)]


def _mixed(block: AlgebraicLoop, m: _Model, label: str, tear: bool) -> list[P.Block] | None:
    """A loop whose coefficients depend on discrete values (a stuck or sliding friction
    element, DESIGN.md §4) is solved by LU with partial pivoting, which sees each mode's matrix
    (a tear that is a good pivot in one mode can vanish in another); it is torn only where the
    pivot is a nonzero number (`_torn_mixed`)."""
    exprs = [m.exprs[e] for e in block.eqs]
    if all(e.free_symbols.isdisjoint(m.modes) for e in exprs):
        return None
    unknowns = [m.symbols[v] for v in sorted(block.vars)]
    lin = linear_system(exprs, unknowns)
    if lin is not None:
        matrix, rhs = lin
        n = len(unknowns)
        switches = [[not a.free_symbols.isdisjoint(m.modes) for a in matrix[i * n:(i + 1) * n]]
                    for i in range(n)]
        if not any(map(any, switches)):
            return None  # only the right-hand side switches: tearing is safe
        # Unknowns all of whose coefficients switch (the locked torques `sa` of friction
        # elements: Lagrange multipliers) go last, so that when two stuck elements hold one
        # motion and the system is singular, the last multiplier is the undetermined one (the
        # runtime's basic split sets it to 0; its default, the minimum-norm split, does not
        # depend on the order).
        multiplier = [all(switches[i][j] for i in range(n) if matrix[i * n + j] != 0)
                      for j in range(n)]
        order = sorted(range(n), key=lambda j: multiplier[j])
        unknowns = [unknowns[j] for j in order]
        matrix = [matrix[i * n + j] for i in range(n) for j in order]
        whole = P.LinearSystem(tuple(u.name for u in unknowns), tuple(matrix), tuple(rhs),
                               mixed=True)
        return (_torn_mixed(block, m, whole) if tear else None) or [whole]
    jacobian = tuple(diff(e, u) for e in exprs for u in unknowns)
    return [P.NonlinearSystem(tuple(u.name for u in unknowns), (), tuple(exprs), jacobian,
                              label)]


def _torn_mixed(block: AlgebraicLoop, m: _Model, whole: P.LinearSystem) -> list[P.Block] | None:
    """The mixed loop torn where that is safe in every mode and for every parameter value: only
    through nonzero numeric coefficients (mostly the loop's `a = b` and `a = -b` rows), the
    rest a small mixed system in the tears (the aircraft's joints: 13 unknowns -> 3) with
    `whole` as its fallback for the modes where that is not regular. None if no equation can be
    torn so, or the reduced matrix is not constant between events."""
    incidence = _Incidence({}, {})
    for e in block.eqs:
        syms = m.exprs[e].free_symbols
        found = tuple(v for v in block.vars if m.symbols[v] in syms)
        coef = linear_coefficients(m.exprs[e], [m.symbols[v] for v in found])
        incidence.eq_neighbors[e] = found
        incidence.eq_solvable[e] = tuple(v for v in found if m.symbols[v] in coef
                                         and coef[m.symbols[v]].is_number)
    loop = GreedyTearing()(block.eqs, block.vars, incidence)  # type: ignore[arg-type]
    if not loop.causal or not loop.tears:
        return None
    inner = [P.Assign(m.symbols[v].name, solve_linear(m.exprs[e], m.symbols[v]))
             for e, v in loop.causal]
    tears = [m.symbols[v] for v in loop.tears]
    reduced = _in_tears(inner, [m.exprs[e] for e in loop.residuals])
    lin = None if reduced is None else linear_system(reduced, tears)
    if lin is None:
        return None
    matrix = lin[0]
    constant = m.modes | m.params
    if any(not (a.free_symbols <= constant) for a in matrix):
        return None
    system = P.LinearSystem(tuple(t.name for t in tears), tuple(matrix), tuple(lin[1]),
                            mixed=True, fallback=whole)
    return [system, *inner]


@dataclass
class _Incidence:
    """The part of a `StructuralProblem` that tearing reads, for one block's equations."""

    eq_neighbors: dict[int, tuple[int, ...]]
    eq_solvable: dict[int, tuple[int, ...]]


MAX_SUBSTITUTED_OPS = 400  # beyond this, a loop is iterated rather than solved symbolically


def _in_tears(inner: list[P.Assign], residuals: list[Any]) -> list[Any] | None:
    """The residuals with the causal assignments substituted (so only tears remain), or None
    if the expressions grow too large for that to pay."""
    subs: dict[Any, Any] = {}
    for a in inner:
        e = a.expr.xreplace(subs) if subs else a.expr
        if se.count_ops(e) > MAX_SUBSTITUTED_OPS:
            return None
        subs[se.Symbol(a.target)] = e
    return [r.xreplace(subs) if subs else r for r in residuals]


def _init_blocks(result: StructuralResult, m: _Model, layout: _Layout
                 ) -> tuple[list[P.Block], list[Diagnostic]]:
    """Dependent parameters, start-value guesses, free states fixed to their starts, then the
    initialization system in block order."""
    dae = m.dae
    out: list[P.Block] = _parameter_blocks(dae)
    graph = result.graph
    sched = result.initialization
    warnings: list[Diagnostic] = []
    if sched.singularity is not None and sched.singularity.kind == "over-determined":
        rep = sched.singularity
        eqs = ", ".join(m.labels[e] for e in rep.overdetermined_eqs[:8])
        raise error("E503", "the initialization problem is over-determined: "
                    f"{rep.n_equations} equations for {rep.n_unknowns} unknowns",
                    m.spans[rep.unmatched_eqs[0]] if rep.unmatched_eqs else None,
                    notes=[f"conflicting equations: {eqs}"],
                    help="remove a fixed=true or an initial equation")
    for name, start in sorted(m.starts.items()):
        if name in layout.slot_of:
            out.append(P.Assign(name, start))
    if sched.given:
        names = [graph.var_names[c] for c in sched.given]
        warnings.append(Diagnostic("E503", "initialization is under-determined; the start "
                                   "values of these states are used: " + ", ".join(names[:12])
                                   + (" ..." if len(names) > 12 else ""), None,
                                   severity="warning"))
        for c in sched.given:
            name = graph.var_names[c]
            if name not in m.starts:
                out.append(P.Assign(name, se.Integer(0)))
    out += _blocks(sched, m, layout, tear_mixed=False)
    return out, warnings


_INITIAL = se.Symbol("initial()")


def _after_initialization(blocks: list[P.Block]) -> list[P.Block]:
    """The blocks with initial() = false (the right-hand side never runs while initializing),
    so relations of initialization-only branches (ElastoBacklash's monotone start
    characteristic) drop out of it."""
    def f(e: Any) -> Any:
        return e.xreplace({_INITIAL: se.Integer(0)}) if _INITIAL in e.free_symbols else e
    out: list[P.Block] = []
    for b in blocks:
        if isinstance(b, P.Assign):
            out.append(P.Assign(b.target, f(b.expr)))
        elif isinstance(b, P.LinearSystem):
            out.append(_map_linear(b, f))
        else:
            out.append(P.NonlinearSystem(
                b.tears, tuple(P.Assign(a.target, f(a.expr)) for a in b.inner),
                tuple(map(f, b.residuals)),
                None if b.jacobian is None else tuple(map(f, b.jacobian)), b.label))
    return out


def _map_linear(b: P.LinearSystem, f: Any) -> P.LinearSystem:
    fallback = None if b.fallback is None else _map_linear(b.fallback, f)
    return dataclasses.replace(b, matrix=tuple(map(f, b.matrix)), rhs=tuple(map(f, b.rhs)),
                               fallback=fallback)


def _read(blocks: Iterable[Any]) -> set[Any]:
    out: set[Any] = set()
    for b in blocks:
        if isinstance(b, P.Assign):
            exprs = [b.expr]
        elif isinstance(b, P.LinearSystem):
            exprs = b.exprs()
        else:
            exprs = [*b.residuals, *(a.expr for a in b.inner)]
        for e in exprs:
            out |= e.free_symbols
    return out


def _hybrid(m: _Model, layout: _Layout, ode: list[P.Block]) -> dict[str, Any]:
    """The discrete part of the plan: start values, the discrete equations in dependency
    order, relations (state events first; those only initialization reads last, without a
    zero crossing), reinits and assertions."""
    dae = m.dae
    if not (dae.discrete or dae.relations or dae.assertions):
        return {}
    states = {s.name for s in layout.states}
    for r in dae.reinits:
        if r.target not in states:
            raise error("E316", f"reinit() of `{r.target}`, which is not a state (it does not "
                        "appear differentiated, or another variable was chosen as the state)",
                        r.span)
    discrete = _discrete_order(dae)
    read = _read(ode) | _read(discrete)
    for r in (*dae.reinits, *dae.assertions):
        read |= r.condition.free_symbols | getattr(r, "expr", se.Integer(0)).free_symbols
    relations = [r if r.kind != STATE_EVENT or se.Symbol(r.name) in read else
                 dataclasses.replace(r, kind=INITIAL_ONLY) for r in dae.relations]
    order = {STATE_EVENT: 0, TIME_EVENT: 1, SAMPLE: 1, INITIAL_ONLY: 2}
    relations.sort(key=lambda r: order[r.kind])
    return {
        "discrete_start": tuple(_in_order([(d.name, d.start, d.span) for d in dae.discrete],
                                          "start values")),
        "discrete_blocks": tuple(discrete),
        "relations": tuple(relations),
        "reinits": dae.reinits,
        "assertions": dae.assertions,
    }


def _discrete_order(dae: Dae) -> list[P.Assign]:
    """The discrete equations, each after the discrete values it reads."""
    return _in_order([(eq.target, eq.expr, eq.span) for eq in dae.discrete_equations],
                     "equations")


def _in_order(eqs: list[tuple[str, Any, Span]], what: str) -> list[P.Assign]:
    """``target := expr`` sorted so that each follows the targets it reads (Kahn's algorithm,
    ties in the given order); a cycle not broken by pre() is an error (E505)."""
    import heapq
    index = {target: k for k, (target, _, _) in enumerate(eqs)}
    users: dict[int, list[int]] = {}
    missing = [0] * len(eqs)
    for k, (target, expr, span) in enumerate(eqs):
        names = {s.name for s in expr.free_symbols}
        if target in names:
            raise error("E505", f"`{target}` is defined in terms of itself: use "
                        f"pre({target}) for its value before the event", span)
        deps = {index[n] for n in names if n in index}
        missing[k] = len(deps)
        for d in deps:
            users.setdefault(d, []).append(k)
    ready = [k for k in range(len(eqs)) if missing[k] == 0]
    heapq.heapify(ready)
    out: list[P.Assign] = []
    while ready:
        k = heapq.heappop(ready)
        out.append(P.Assign(eqs[k][0], eqs[k][1]))
        for u in users.get(k, ()):
            missing[u] -= 1
            if missing[u] == 0:
                heapq.heappush(ready, u)
    if len(out) < len(eqs):
        loop = [eqs[k] for k in range(len(eqs)) if missing[k] > 0]
        raise error("E505", f"discrete {what} in a loop: " +
                    ", ".join(t for t, _, _ in loop[:8]), loop[0][2],
                    help="break it with pre() of one of them")
    return out


def _parameter_blocks(dae: Dae) -> list[P.Block]:
    """Assignments of dependent parameters, each after the parameters it uses (a topological
    order by Kahn's algorithm; ties by name, so the order is deterministic)."""
    import heapq
    pending = {p.name: p.value for p in dae.parameters if p.value.free_symbols}
    users: dict[str, list[str]] = {}
    missing: dict[str, int] = {}
    for name, value in pending.items():
        deps = {sym.name for sym in value.free_symbols if sym.name in pending}
        missing[name] = len(deps)
        for d in deps:
            users.setdefault(d, []).append(name)
    ready = [n for n, k in missing.items() if k == 0]
    heapq.heapify(ready)
    out: list[P.Block] = []
    while ready:
        n = heapq.heappop(ready)
        out.append(P.Assign(n, pending[n]))
        for u in users.get(n, ()):
            missing[u] -= 1
            if missing[u] == 0:
                heapq.heappush(ready, u)
    if len(out) < len(pending):
        cycle = ", ".join(sorted(n for n, k in missing.items() if k > 0)[:8])
        raise error("E304", f"parameters are defined in terms of each other: {cycle}", None)
    return out


def _pattern(blocks: Iterable[P.Block], layout: _Layout) -> P.SparsityPattern:
    """d xdot / d x pattern: which states each derivative depends on, through the blocks."""
    state_index = {s.name: s.index for s in layout.states}
    deps: dict[str, frozenset[int]] = {}

    def of(expr: Any) -> set[int]:
        out: set[int] = set()
        for s in expr.free_symbols:
            if s.name in state_index:
                out.add(state_index[s.name])
            else:
                out |= deps.get(s.name, frozenset())
        return out

    for blk in blocks:
        if isinstance(blk, P.Assign):
            deps[blk.target] = frozenset(of(blk.expr))
        else:
            exprs = list(blk.exprs()) if isinstance(blk, P.LinearSystem) else \
                list(blk.residuals) + [a.expr for a in blk.inner]
            targets = blk.targets if isinstance(blk, P.LinearSystem) else \
                blk.tears + tuple(a.target for a in blk.inner)
            inside = set(targets)
            acc: set[int] = set()
            for e in exprs:
                for s in e.free_symbols:
                    if s.name in state_index:
                        acc.add(state_index[s.name])
                    elif s.name not in inside:
                        acc |= deps.get(s.name, frozenset())
            for t in targets:
                deps[t] = frozenset(acc)
    n = len(layout.states)
    cols: list[set[int]] = [{j} for j in range(n)]  # full diagonal, always
    for d in layout.derivatives:
        for j in deps.get(d.name, frozenset()):
            cols[j].add(d.index)
    colptr, rowind = [0], []
    for j in range(n):
        rowind += sorted(cols[j])
        colptr.append(len(rowind))
    return P.SparsityPattern(tuple(colptr), tuple(rowind))


def _singular(exc: StructuralSingularity, m: _Model) -> Exception:
    rep = exc.report
    eqs = [m.labels[e] for e in (rep.overdetermined_eqs or rep.unmatched_eqs)][:12]
    names = exc.problem.var_names
    free = [names[v] for v in (rep.underdetermined_vars or rep.unmatched_vars)][:12]
    notes = []
    if eqs:
        notes.append("equations involved: " + "; ".join(eqs))
    if free:
        notes.append("variables not determined: " + ", ".join(free))
    span = m.spans[rep.unmatched_eqs[0]] if rep.unmatched_eqs else None
    return error("E502", f"the system is structurally {rep.kind} "
                 f"({rep.n_equations} equations, {rep.n_unknowns} unknowns)", span, notes=notes,
                 help="check for redundant constraints (e.g. two rigid paths between the same "
                 "parts) or a missing connection")
