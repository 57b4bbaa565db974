"""The hybrid part of a model's C code: event iteration, zero crossings, time events, checks.

Generated functions (descriptor fields, see runtime/include/hlc_rt.h for the contract):

- ``model_event_update``: one pass of the event iteration -- the reals (initialization blocks
  while ``d->initial``, else the right-hand side), then the discrete equations in order, the
  pending reinits and terminate() requests, then every relation re-evaluated (with hysteresis,
  by the runtime's ``hlc_rel_*`` helpers, which count the indicators that changed);
- ``model_zero_crossings``: the right-hand side (not with ``d->zc_reuse``: the runtime's last
  right-hand side stands), then one crossing function per state event;
- ``model_next_time_event``: the earliest scheduled time event after ``t``;
- ``model_check``: assert() conditions (warnings are logged once, errors stop the run).

Relations live in ``d->rel`` with the state events first, so zero crossing k is relation k.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import symengine as se

from hlc.codegen.literals import c_int, c_string
from hlc.codegen.lower import Raw, Sequence
from hlc.ir import plan as P
from hlc.ir.dae import INITIAL_ONLY, SAMPLE, STATE_EVENT, TIME_EVENT

if TYPE_CHECKING:
    from hlc.codegen.context import ContextBuilder, Function

_KIND = {STATE_EVENT: "HLC_REL_STATE", TIME_EVENT: "HLC_REL_TIME", SAMPLE: "HLC_REL_SAMPLE",
         INITIAL_ONLY: "HLC_REL_INITIAL"}


def register_storage(cb: "ContextBuilder") -> None:
    """Names the hybrid code reads: pre(d), relation indicators, initial()/terminal()."""
    st = cb.storage
    for s in cb.discrete:
        st.add(f"pre({s.name})", f"e->d->pre_d[{s.index}]", None)
    for s in cb.states:  # pre() of a continuous variable: its left limit at the event
        st.add(f"pre({s.name})", f"e->d->left_x[{s.index}]", None)
    for s in cb.reals:
        st.add(f"pre({s.name})", f"e->d->left_v[{s.index}]", None)
    for i, r in enumerate(cb.plan.relations):
        st.add(r.name, f"e->d->rel[{i}]", None)
    st.add("initial()", "(hlc_real)e->d->initial", None)
    st.add("terminal()", "(hlc_real)e->d->terminal", None)


def _value(c: Any) -> Any:
    """A condition as 0/1 (for a work cell)."""
    return se.Piecewise((se.Integer(1), c), (se.Integer(0), se.true))


def _where(span: Any) -> str:
    return f"{span.file}:{span.line}:{span.col}" if span is not None else ""


class HybridCode:
    """Builds the hybrid functions of one model on a `ContextBuilder`."""

    def __init__(self, cb: "ContextBuilder"):
        self.cb = cb
        self.plan = cb.plan
        self.n_state_events = sum(1 for r in self.plan.relations if r.kind == STATE_EVENT)

    # ---------------------------------------------------------------- sequences
    def _cells(self, seq: Sequence, *exprs: Any) -> str:
        """Evaluate `exprs` into fresh work cells; their C names, comma-separated."""
        st = self.cb.storage
        names = []
        for e in exprs:
            k = st.alloc(1)
            seq.assign(st.w(k), e)
            names.append(f"w[{k}]")
        return ", ".join(names)

    def _relations(self, seq: Sequence) -> None:
        for i, r in enumerate(self.plan.relations):
            if r.kind in (STATE_EVENT, INITIAL_ONLY):
                args = self._cells(seq, r.expr, r.scale)
                seq.raw(f"hlc_rel_state(e->d, {i}, {args}, {int(r.strict)});", uses=("w",))
            elif r.kind == TIME_EVENT:
                args = self._cells(seq, r.threshold, r.expr)
                seq.raw(f"hlc_rel_time(e->d, {i}, e->t, {args});", uses=("w",))
            else:
                args = self._cells(seq, r.threshold, r.interval)
                seq.raw(f"hlc_rel_sample(e->d, {i}, e->t, {args});", uses=("w",))

    def _discrete(self, seq: Sequence, *, guessing: bool) -> None:
        """The discrete equations; `guessing` (the first pass of an iteration step) only those
        that read no relation: the others keep their values as the guess that the reals are
        solved with -- how a mixed Boolean/real system is iterated (msl-rotational.md §3.1: the
        start flags are guessed, the locked torque solved, then the flags re-evaluated)."""
        rel_names = {r.name for r in self.plan.relations}
        blocks = [b for b in self.plan.discrete_blocks if not guessing or
                  all(s.name not in rel_names for s in b.expr.free_symbols)]
        self.cb._emit(seq, blocks)
        if guessing:
            return
        state_index = {s.name: s.index for s in self.cb.states}
        for k, r in enumerate(self.plan.reinits):
            cond, value = self._cells(seq, _value(r.condition), r.expr).split(", ")
            seq.raw(f"if ({cond} != 0) hlc_reinit(e->d, {k}, {state_index[r.target]}, {value});",
                    uses=("w",))
        for a_ in self.plan.assertions:
            if a_.level != "terminate":
                continue
            cond = self._cells(seq, _value(a_.condition))
            seq.raw(f"if ({cond} != 0) hlc_request_terminate(e->d, {c_string(a_.message)}, "
                    f"{c_string(_where(a_.span))});", uses=("w",))

    def _guards(self) -> dict[str, Any]:
        """Relation -> the condition under which its value can matter, where that condition
        changes only at events (parameters, discrete values, pre(), relation indicators).

        A relation that occurs only inside `g and (...)` (or in the branch of an if-expression
        whose condition is g) cannot change anything while g is false: MSL's friction
        `startForward = pre(mode) == Stuck and sa > tau0_max or ...` makes `sa > tau0_max`
        irrelevant while the element slides.  Its zero crossing is masked then (a constant),
        which spares the silent events of every crossing of inactive limits.  The guard can
        only change at an event that changes a discrete value, and such an event restarts
        the solver, which re-reads the masks.  Relations with an unguarded occurrence are
        never masked."""
        rel_names = {r.name for r in self.plan.relations}
        occurrences: dict[str, list[tuple[Any, ...]]] = {}
        constant = self.cb._is_event_constant

        def visit(e: Any, guard: tuple[Any, ...]) -> None:
            if isinstance(e, se.Symbol):
                if e.name in rel_names:
                    occurrences.setdefault(e.name, []).append(guard)
                return
            if not e.free_symbols & wanted:
                return
            if isinstance(e, se.And):
                args = e.args
                for i, a in enumerate(args):
                    visit(a, guard + tuple(b for j, b in enumerate(args)
                                           if j != i and constant((b,))))
                return
            if isinstance(e, se.Piecewise):
                args = e.args
                earlier: list[Any] = []
                for value, cond in zip(args[0::2], args[1::2]):
                    before = tuple(se.Not(c) for c in earlier if constant((c,)))
                    visit(cond, guard + before)
                    here = (cond,) if cond is not se.true and constant((cond,)) else ()
                    visit(value, guard + before + here)
                    earlier.append(cond)
                return
            for a in e.args:
                visit(a, guard)
        wanted = {se.Symbol(n) for n in rel_names}
        for block in self.plan.ode_blocks + self.plan.discrete_blocks:
            for e in P.block_exprs(block):
                visit(e, ())
        for r in self.plan.reinits:
            visit(_value(r.condition), ())
            visit(r.expr, ())
        for a_ in self.plan.assertions:
            visit(_value(a_.condition), ())
        masks: dict[str, Any] = {}
        for name, guards in occurrences.items():
            if all(guards):
                masks[name] = se.Or(*(se.And(*g) for g in guards))
        return masks

    def functions(self, init_parts: list[Any], ode_parts: list[Any],
                  out_parts: list[Any]) -> list["Function"]:
        """The hybrid functions; `ode_parts` compute what the solver needs, `out_parts` the
        other reals (the event iteration computes both)."""
        from hlc.codegen.context import Function
        cb = self.cb
        guess, disc, rels = Sequence("guess"), Sequence("disc"), Sequence("rel")
        self._discrete(guess, guessing=True)
        self._discrete(disc, guessing=False)
        self._relations(rels)
        guess_parts, disc_parts = cb._lower(guess), cb._lower(disc)
        rel_parts = cb._lower(rels)
        body = ["hlc_eval e = {d, t, x, d->xdot, NULL, NULL};", "int rc;"]

        def branch(cond: str, yes: list[Any], no: list[Any]) -> None:
            body.append(f"if ({cond}) {{")
            body.extend(f"  if ((rc = {q.name}(&e)) != 0) return rc;" for q in yes)
            body.append("} else {")
            body.extend(f"  if ((rc = {q.name}(&e)) != 0) return rc;" for q in no)
            body.append("}")
        branch("d->guessing", guess_parts, disc_parts)
        branch("d->initial", init_parts, ode_parts + out_parts)
        body += [f"if ((rc = {q.name}(&e)) != 0) return rc;" for q in rel_parts]
        out = [Function("static int model_event_update(hlc_data *d, hlc_real t, hlc_real *x)",
                        body, [], "return 0;", False)]

        zc, masks = Sequence("zc"), Sequence("zcmask")
        guards = self._guards()
        mask_cell: dict[Any, str] = {}
        for i, r in enumerate(self.plan.relations[:self.n_state_events]):
            (x, scale), uses = cb.print_exprs([r.expr, r.scale])  # one statement, no cells
            crossing = f"hlc_rel_crossing(e->d, {i}, {x}, {scale})"
            guard = guards.get(r.name)
            if guard is not None:  # masked while its guard is false
                if guard not in mask_cell:
                    mask_cell[guard] = self._cells(masks, guard)
                crossing = f"({mask_cell[guard]} != 0 ? {crossing} : 1.0)"
            zc.raw(f"e->r[{i}] = {crossing};", uses=("w", *uses))
        if mask_cell:  # the masks change only at events: once per frozen stretch
            stamp = f"w + {cb.storage.alloc(1)}"
            call = cb._entry(cb._lower(masks), "hlcg_zcmask")
            zc.items.insert(0, Raw((f"if (!hlc_stamp_current(e->d, {stamp})) {{",
                                    f"  if ((rc = {call}(e)) != 0) return rc;",
                                    f"  hlc_stamp_set(e->d, {stamp});", "}"), ("w", "rc")))
        zc_parts = cb._lower(zc)
        reals = cb._entry(ode_parts, "hlcg_zc_reals") if ode_parts else None
        out.append(Function(
            "static int model_zero_crossings(hlc_data *d, hlc_real t, const hlc_real *x, "
            "hlc_real *g)", ["hlc_eval e = {d, t, (hlc_real *)x, d->xdot, NULL, g};"],
            ([f"(d->zc_reuse ? 0 : {reals}(&e))"] if reals else [])
            + [f"{q.name}(&e)" for q in zc_parts]))

        te = Sequence("tev")
        for i, r in enumerate(self.plan.relations):
            if r.kind == TIME_EVENT:
                args = self._cells(te, r.threshold)
                te.raw(f"hlc_time_event_at(e->d, e->t, {args});", uses=("w",))
            elif r.kind == SAMPLE:
                args = self._cells(te, r.threshold, r.interval)
                te.raw(f"hlc_time_event_sample(e->d, e->t, {args});", uses=("w",))
        te_parts = cb._lower(te)
        out.append(Function(
            "static int model_next_time_event(hlc_data *d, hlc_real t)",
            ["hlc_eval e = {d, t, d->x, d->xdot, NULL, NULL};", "d->next_time_event = HUGE_VAL;"],
            [f"{q.name}(&e)" for q in te_parts]))

        ck = Sequence("chk")
        for k, a_ in enumerate(self.plan.assertions):
            if a_.level == "terminate":
                continue
            cond = self._cells(ck, _value(a_.condition))
            level = "HLC_LOG_WARNING" if a_.level == "warning" else "HLC_LOG_ERROR"
            ck.raw(f"if ({cond} != 0 && (rc = hlc_assert_failed(e->d, {k}, {level}, "
                   f"{c_string(a_.message)}, {c_string(_where(a_.span))})) != 0) return rc;",
                   uses=("w", "rc"))
        ck_parts = cb._lower(ck)
        out.append(Function("static int model_check(hlc_data *d, hlc_real t)",
                            ["hlc_eval e = {d, t, d->x, d->xdot, NULL, NULL};"],
                            [f"{q.name}(&e)" for q in ck_parts]))
        return out

    # ---------------------------------------------------------------- tables
    def fields(self) -> list[tuple[str, str]]:
        cb, plan = self.cb, self.plan
        rows = [f"{{{c_string(r.label)}, {c_string(_where(r.span))}, {_KIND[r.kind]}}},"
                for r in plan.relations]
        return [
            ("n_relations", c_int(len(plan.relations))),
            ("relations", cb._table("relations", "hlc_relation_info", rows)),
            ("n_reinits", c_int(len(plan.reinits))),
            ("n_assertions", c_int(len(plan.assertions))),
        ]
