"""SimPlan -> template context: every C expression, name and table row pre-printed here.

The templates (``templates/exe/*.j2``) only lay out what this module prepares: the descriptor
tables (names through `literals.c_string`, the single escaping function), the descriptor
fields, the top-level model functions with the list of chunk functions they call, and the
chunk functions themselves (from `lower.Lowerer`), distributed over files of bounded size.

Storage (see runtime/include/hlc_rt.h): states ``x[i]``, derivatives ``xdot[i]``, reals
``v[i]``, parameters ``p[i]``, discrete ``d->d[i]``, time ``t``; scratch (linear systems, Newton
work, temporaries shared between chunks, Jacobian tangents) in ``d->work``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import symengine as se

from hlc import __version__
from hlc.codegen.errors import CodegenError
from hlc.codegen.events import HybridCode, register_storage
from hlc.codegen.jacobian import (ForwardMode, TangentSegment, color_columns, fit_segments,
                                  order_groups, segment_tangent)
from hlc.codegen.literals import c_comment, c_double, c_int, c_string, c_string_or_null
from hlc.codegen.lower import Lowerer, Part, Sequence, Storage
from hlc.codegen.propagate import propagate_copies
from hlc.ir.dae import STATE_EVENT
from hlc.ir.plan import (DERIVATIVE, DISCRETE, PARAM, REAL, STATE, TIME, Assign, Block,
                         LinearSystem, NonlinearSystem, SimPlan, Slot, live_blocks)

_TYPES = {"Real": "HLC_TYPE_REAL", "Integer": "HLC_TYPE_INTEGER", "Boolean": "HLC_TYPE_BOOLEAN"}
_KINDS = {TIME: "HLC_KIND_TIME", STATE: "HLC_KIND_STATE", DERIVATIVE: "HLC_KIND_DER",
          REAL: "HLC_KIND_REAL", DISCRETE: "HLC_KIND_DISCRETE", PARAM: "HLC_KIND_PARAM"}
_ZERO = se.Integer(0)


@dataclass(frozen=True)
class CodegenOptions:
    """Knobs of the C generator (printed into the banner of every file)."""

    max_function_stmts: int = 300  # toolchain.md §3: 100-500 statements per function
    max_file_stmts: int = 2500     # <= 5,000 per file; smaller files compile in parallel
    cse: bool = True
    loops: bool = True             # repeated statements rerolled into loops (reroll.py)
    jacobian: bool = True          # forward-mode analytic Jacobian (else runtime FD)
    sparse_from_states: int = 32   # KLU from this many states up (toolchain.md §2)
    tangent_segment_ops: int = 100  # operations per Jacobian tangent segment (jacobian.py)
    tangent_max_share: float = 0.5  # segments only if a group runs at most this share of them

    def banner(self) -> str:
        return (f"functions <= {self.max_function_stmts} statements, files <= "
                f"{self.max_file_stmts}, cse {'on' if self.cse else 'off'}, loops "
                f"{'on' if self.loops else 'off'}, jacobian "
                f"{'forward-mode' if self.jacobian else 'finite differences'} (tangent "
                f"segments of {self.tangent_segment_ops} operations where a group runs at most "
                f"{self.tangent_max_share:g} of them)")


@dataclass
class Function:
    """A top-level or callback function: signature, prologue lines, the parts it calls."""

    signature: str
    prologue: list[str]
    calls: list[str]
    ret: str = "return 0;"
    rc: bool = True  # declare `int rc;` (needed when there are calls)


@dataclass
class FileContext:
    parts: list[Part] = field(default_factory=list)
    n_stmts: int = 0

    @property
    def cold(self) -> bool:
        """Only run-once parts: the build compiles the file at -O0 (see `COLD_MARKER`)."""
        return bool(self.parts) and all(q.cold for q in self.parts)


# Matrices with at most this many structural nonzeros are assembled inline where they are
# solved (when their LU cache is not current); larger ones by a callback shared by all sites.
INLINE_ASSEMBLY = 16

# Named quantities (descriptor rows, about 100 bytes of C each) from which the main file holds
# only the tables and run-once code: 4.4 MB of tables for a 1,000-segment chain, whose code
# (0.4 MB, rolled into loops) then compiles beside them, at -O1 while they get -O0.
TABLES_ALONE = 10_000

# The first line of a file of run-once code (initialization); hlc.codegen.build compiles such
# files at -O0: 1.5-2x faster to compile, and code that runs once gains nothing from -O1.
COLD_MARKER = "/* hlc: run-once code (initialization), compiled at -O0 */"


def _rows(values: list[str], per_line: int = 12) -> list[str]:
    return [", ".join(values[k:k + per_line]) + "," for k in range(0, len(values), per_line)]


class ContextBuilder:
    """Builds the template context of one plan (use `build_context`)."""

    def __init__(self, plan: SimPlan, options: CodegenOptions):
        self.plan = plan
        self.opt = options
        self.storage = Storage(self._all_names())
        self.lowerer = Lowerer(self.storage, max_stmts=options.max_function_stmts,
                               cse=options.cse, loops=options.loops)
        self.n_nls = 0
        self.lu_caches: dict[tuple[Any, ...], Any] = {}  # (matrix, mixed) -> see _lu_cache
        self.event_constant: set[str] = set()  # names assigned from event-constant values
        self.callbacks: list[Function] = []  # equation-system callbacks and the tangent
        self.parts: list[Part] = []
        self.jacobian_note = "none"
        self.hybrid = bool(plan.discrete or plan.relations or plan.assertions)

    # ---------------------------------------------------------------- layout
    def _all_names(self) -> list[str]:
        p = self.plan
        names = [s.name for g in (p.states, p.derivatives, p.reals, p.discrete) for s in g]
        names += [q.slot.name for q in p.parameters]
        return names + [a.name for a in p.aliases]

    def _ordered(self, slots: tuple[Slot, ...], kind: str, what: str) -> list[Slot]:
        out: list[Slot | None] = [None] * len(slots)
        for s in slots:
            if s.kind != kind:
                raise CodegenError(f"{what} {s.name!r} has kind {s.kind!r}, expected {kind!r}")
            if not 0 <= s.index < len(slots) or out[s.index] is not None:
                raise CodegenError(f"{what} {s.name!r}: index {s.index} is out of range or "
                                   "used twice")
            out[s.index] = s
        return out  # type: ignore[return-value]

    def _storage(self) -> None:
        p = self.plan
        self.states = self._ordered(p.states, STATE, "state")
        self.ders = self._ordered(p.derivatives, DERIVATIVE, "derivative")
        if self.ders and len(self.ders) != len(self.states):
            raise CodegenError("the plan has derivatives for some states only")
        self.reals = self._ordered(p.reals, REAL, "real")
        self.discrete = self._ordered(p.discrete, DISCRETE, "discrete variable")
        params = sorted(p.parameters, key=lambda q: q.slot.index)
        if [q.slot.index for q in params] != list(range(len(params))):
            raise CodegenError("parameter indices are not 0..n-1")
        self.params = params
        st = self.storage
        st.add(TIME, "t", "t")
        for s in self.states:
            st.add(s.name, f"x[{s.index}]", "x")
        for s in self.ders:
            st.add(s.name, f"xdot[{s.index}]", "xdot")
        for s in self.reals:
            st.add(s.name, f"v[{s.index}]", "v")
        for q in self.params:
            st.add(q.slot.name, f"p[{q.slot.index}]", "p")
        for s in self.discrete:
            st.add(s.name, f"dd[{s.index}]", "dd")
        if self.hybrid:
            register_storage(self)

    # ---------------------------------------------------------------- blocks -> sequences
    def _emit(self, seq: Sequence, blocks: tuple[Block, ...] | list[Block]) -> None:
        for b in blocks:
            if isinstance(b, Assign):
                seq.assign(b.target, b.expr)
                if self._is_event_constant((b.expr,)):
                    self.event_constant.add(b.target)
            elif isinstance(b, LinearSystem):
                self._emit_linear(seq, b)
            elif isinstance(b, NonlinearSystem):
                self._emit_nonlinear(seq, b)
            else:
                raise CodegenError(f"unknown block type {type(b).__name__}")

    def _label(self, names: tuple[str, ...]) -> str:
        shown = [n for n in names if not n.startswith(self.storage.prefix)][:3]
        if not shown:
            return "the Jacobian's tangent system"
        return ", ".join(shown) + (", ..." if len(names) > len(shown) else "")

    def _emit_linear(self, seq: Sequence, b: LinearSystem) -> None:
        n = len(b.targets)
        if len(b.matrix) != n * n or len(b.rhs) != n:
            raise CodegenError(f"linear system for {b.targets}: matrix/rhs size mismatch")
        st = self.storage
        zero = [e == _ZERO for e in b.matrix]
        cached = ((n > 1 or b.fallback is not None) and not all(zero)
                  and self._is_event_constant(b.matrix))
        if b.fallback is not None and not cached:
            self._emit_linear(seq, b.fallback)  # the whole loop (its torn rest assigns again)
            return
        b_off = st.alloc(n)
        decl: list[str] = []
        after: list[str] = []
        uses: tuple[str, ...] = ()
        if cached:
            # factored once per event, then substituted: only the structural nonzeros are
            # assembled and compared with the factored ones (hlc_dense_solve_cached)
            nonzeros = [k for k in range(n * n) if not zero[k]]
            cache, vals, fill, uses = self._lu_cache(b, nonzeros)
            # a Jacobian tangent: most column groups leave a system's right-hand side 0
            flags = " | ".join(f for f, on in (("HLC_SOLVE_MIXED", b.mixed),
                                               ("HLC_SPLIT(e->d)", b.mixed),
                                               ("HLC_SOLVE_ZERO_RHS", seq.tangent),
                                               ("HLC_SOLVE_REGULAR", b.fallback is not None))
                             if on)
            pos = f"hlcg_pos{cache}"
            decl += [f"static const int32_t {pos}[] = {{{', '.join(map(str, nonzeros))}}};",
                     f"const int cur = hlc_lu_current(e->d, w + {cache});", *fill]
            call = (f"hlc_dense_solve_cached({n}, {len(nonzeros)}, {pos}, w + {vals}, "
                    f"w + {b_off}, {flags or '0'} | (cur ? HLC_SOLVE_CURRENT : 0), w + {cache})")
            after.append(f"if (!cur) hlc_lu_stamp(e->d, w + {cache});")
        else:
            a_off = st.alloc(n * n)
            if any(zero):
                seq.raw(f"for (int32_t k = 0; k < {n * n}; k++) w[{a_off} + k] = 0.0;",
                        uses=("w",))
            for k, e in enumerate(b.matrix):
                if not zero[k]:
                    seq.assign(st.w(a_off + k), e)
            if b.mixed:
                call = f"hlc_dense_solve_mixed({n}, w + {a_off}, w + {b_off}, HLC_SPLIT(e->d))"
            elif n == 1:
                call = f"hlc_solve1(w[{a_off}], w + {b_off})"
            else:
                call = f"hlc_dense_solve({n}, w + {a_off}, w + {b_off})"
        for i, e in enumerate(b.rhs):
            seq.assign(st.w(b_off + i), e)
        fail = ("return hlc_set_error(e->d, 1, \"singular linear system solving for %s at "
                f"t = %.17g\", {c_string(self._label(b.targets))}, (double)e->t);")
        solve = [f"if ({call} != 0)", f"  {fail}"]
        if b.fallback is not None:  # not regular in this mode: the whole loop, which writes
            whole = self._fallback(b, b_off)  # its tears into b's cells
            solve = [f"rc = {call};", *after,
                     f"if (rc == HLC_SOLVE_IRREGULAR) {{ if ((rc = {whole}(e)) != 0) return rc; }}",
                     f"else if (rc != 0) {fail}"]
            after, uses = [], (*uses, "rc")
        if decl:  # a block of its own: the position table is local to it
            solve = ["{", *decl, *solve, *after, "}"]
        seq.raw(*solve, uses=("w", *uses) if decl else ("w",))
        for i, t in enumerate(b.targets):
            seq.assign(t, se.Symbol(st.w(b_off + i)))

    def _fallback(self, b: LinearSystem, b_off: int) -> str:
        """The function that solves a torn system's whole loop (`b.fallback`) and leaves the
        tears' values in b's solution cells at `b_off` (compiled as run-once code: it runs only
        where the torn system is singular, e.g. while two friction elements on one motion
        are stuck)."""
        seq = Sequence(f"whole{b_off}")
        self._emit_linear(seq, b.fallback)
        for i, t in enumerate(b.targets):
            seq.assign(self.storage.w(b_off + i), se.Symbol(t))
        return self._entry(self._lower(seq, cold=True), f"hlcg_whole{b_off}")

    def _lu_cache(self, b: LinearSystem,
                  nonzeros: list[int]) -> tuple[int, int, list[str], tuple[str, ...]]:
        """The LU cache of an event-constant matrix (shared by every system with that matrix:
        the rhs, its Jacobian tangent, initialization), the cells of its structural nonzeros,
        and the C lines that assemble them when the cache is not current (`cur`) with the
        locals they use: inline for a few nonzeros, else a call of a shared callback."""
        key = (b.matrix, b.mixed)
        if key not in self.lu_caches:
            st, n = self.storage, len(b.targets)
            cache = st.alloc(7 + 5 * n * n + 4 * n + len(nonzeros))  # HLC_LU_CACHE_WORK
            vals = st.alloc(len(nonzeros))
            cells = [(st.w(vals + q), b.matrix[k]) for q, k in enumerate(nonzeros)]
            if len(cells) <= INLINE_ASSEMBLY:
                lines, uses = self._print_assignments(cells)
                fill = ["if (!cur) {", *(f"  {line}" for line in lines), "}"]
            else:
                seq = Sequence(f"luv{cache}")
                for target, expr in cells:
                    seq.assign(target, expr)
                name = self._entry(self._lower(seq), f"hlcg_luv{cache}")
                fill, uses = [f"if (!cur && (rc = {name}(e)) != 0) return rc;"], ("rc",)
            self.lu_caches[key] = (cache, vals, fill, uses)
        return self.lu_caches[key]

    def _print_assignments(self, cells: list[tuple[str, Any]]) -> tuple[list[str], tuple[str, ...]]:
        """`target = expr;` lines printed here (no CSE), and the locals they use."""
        texts, uses = self.print_exprs([e for _, e in cells])
        return [f"{self.storage.access[t][0]} = {x};" for (t, _), x in zip(cells, texts)], uses

    def print_exprs(self, exprs: list[Any]) -> tuple[list[str], tuple[str, ...]]:
        """C expressions of `exprs` over the storage (no CSE), and the locals they use."""
        pr = self.lowerer.printer
        saved = pr.used, pr.overlay
        pr.used, pr.overlay = set(), {}
        try:
            return [pr.doprint(e) for e in exprs], tuple(sorted(pr.used))
        finally:
            pr.used, pr.overlay = saved

    def _is_event_constant(self, exprs: Any) -> bool:
        """True if `exprs` read only parameters, discrete values, relations, pre() and names
        assigned from those: values that change only at events. (Only a hint for caching:
        hlc_dense_solve_cached compares the matrix with the one it factored.)"""
        access = self.storage.access
        for e in exprs:
            for s in e.free_symbols:
                name = s.name
                if name in self.event_constant:
                    continue
                kind = access.get(name, ("", "?"))[1]
                if kind not in ("p", "dd", None):
                    return False
        return True

    def _emit_nonlinear(self, seq: Sequence, b: NonlinearSystem) -> None:
        k = self.n_nls
        self.n_nls += 1
        n = len(b.tears)
        if len(b.residuals) != n or (b.jacobian is not None and len(b.jacobian) != n * n):
            raise CodegenError(f"nonlinear system {b.label!r}: residual/Jacobian size mismatch")
        st = self.storage
        z_off, nw_off = st.alloc(n), st.alloc(n * n + 5 * n)
        # the start guess: the tear's current value, or for a derivative (xdot is the solver's
        # output buffer, not the last solution) the last solution kept in a work cell
        kept: dict[str, int] = {}
        for i, t in enumerate(b.tears):
            if st.access.get(t, ("", None))[1] == "xdot":
                kept[t] = st.alloc(1)
                seq.assign(st.w(z_off + i), se.Symbol(st.w(kept[t])))
            else:
                seq.assign(st.w(z_off + i), se.Symbol(t))
        res, jac = f"hlcg_nls{k}_res", (f"hlcg_nls{k}_jac" if b.jacobian is not None else "NULL")
        seq.raw(f"rc = hlc_newton_solve(e, {c_string(b.label)}, {n}, w + {z_off}, {res}, {jac}, "
                f"w + {nw_off});", "if (rc != 0) return rc;", uses=("w", "rc"))
        for t, cell in kept.items():
            seq.assign(st.w(cell), se.Symbol(t))
        outputs = [(res, list(b.residuals))]
        if b.jacobian is not None:
            outputs.append((jac, list(b.jacobian)))
        for fname, exprs in outputs:
            cb = Sequence(fname.removeprefix("hlcg_"))
            for i, t in enumerate(b.tears):
                cb.assign(t, se.Symbol(st.z(i)))
            self._emit(cb, b.inner)
            for i, e in enumerate(exprs):
                cb.assign(st.r(i), e)
            self._callback(f"HLC_INTERNAL int {fname}(hlc_eval *e0, const hlc_real *z, "
                           "hlc_real *r)", ["hlc_eval e = *e0;", "e.z = z;", "e.r = r;"],
                           self._lower(cb), "&e")

    # ---------------------------------------------------------------- lowering
    def _lower(self, seq: Sequence, cold: bool = False) -> list[Part]:
        parts = self.lowerer.lower(seq)
        for q in parts:
            q.cold = cold
        self.parts.extend(parts)
        return parts

    def _entry(self, parts: list[Part], name: str) -> str:
        """The function to call for lowered `parts`: the only part, or a wrapper `name` that
        calls them in turn."""
        if len(parts) == 1:
            return parts[0].name
        self._callback(f"HLC_INTERNAL int {name}(hlc_eval *e)", [], parts, "e")
        return name

    def _callback(self, signature: str, prologue: list[str], parts: list[Part],
                  arg: str) -> None:
        self.callbacks.append(Function(signature, prologue,
                                       [f"{q.name}({arg})" for q in parts]))

    def _init_sequence(self) -> Sequence:
        seq = Sequence("init")
        assigned = {b.target for b in self.plan.init_blocks if isinstance(b, Assign)}
        for q in self.params:  # dependent parameters the plan does not compute itself
            if q.dependent is not None and q.slot.name not in assigned:
                seq.assign(q.slot.name, q.dependent)
        self._emit(seq, self.plan.init_blocks)
        return seq

    def _start_sequence(self) -> Sequence:
        """Hybrid models: dependent parameters and the discrete start values (the initial
        event iteration then solves the initialization blocks)."""
        seq = Sequence("start")
        params = {q.slot.name: q for q in self.params}
        for b in self.plan.init_blocks:  # the dependent parameters lead the init blocks
            if not (isinstance(b, Assign) and b.target in params):
                break
            seq.assign(b.target, b.expr)
        assigned = {i.target for i in seq.items if isinstance(i, Assign)}
        for q in self.params:
            if q.dependent is not None and q.slot.name not in assigned:
                seq.assign(q.slot.name, q.dependent)
        self._emit(seq, list(self.plan.discrete_start))
        return seq

    def _jacobian(self) -> dict[str, Any] | None:
        n = len(self.states)
        if not self.opt.jacobian or n == 0:
            self.jacobian_note = "finite differences (disabled)" if n else "none (no states)"
            return None
        st = self.storage
        xd, seed, dxd = st.alloc(n), st.alloc(n), st.alloc(n)
        seeds = {s.name: se.Symbol(st.w(seed + s.index)) for s in self.states}
        outputs = {s.name: st.w(dxd + s.index) for s in self.ders}
        groups = color_columns(self.plan.jacobian_pattern, n)
        try:
            blocks = ForwardMode(st, seeds, outputs).run(self.ode_blocks)
            segments = fit_segments(
                segment_tangent(blocks, {st.w(seed + s.index): s.index for s in self.states},
                                self.opt.tangent_segment_ops),
                groups, self.opt.tangent_max_share)
            groups = order_groups(groups, segments)
            segment_parts = []
            for k, sgm in enumerate(segments):
                seq = Sequence(f"tan{k}", tangent=True)
                self._emit(seq, sgm.blocks)
                segment_parts.append(self.lowerer.lower(seq))
        except CodegenError as exc:
            self.jacobian_note = f"finite differences (forward mode unavailable: {exc})"
            return None
        for parts in segment_parts:
            self.parts.extend(parts)
        self.jacobian_note = (f"forward mode, {len(groups)} column groups, "
                              f"{len(segments)} tangent segments")
        return {"xd": xd, "seed": seed, "dxd": dxd, "ran": st.alloc(len(segments)),
                "groups": groups, "segments": segments, "segment_parts": segment_parts}

    # ---------------------------------------------------------------- tables
    def _info(self, name: str, unit: str, desc: str, type_: str, output: bool,
              dependent: bool = False) -> str:
        if type_ not in _TYPES:
            raise CodegenError(f"{name!r} has the unknown type {type_!r}")
        flags = [f for f, on in (("HLC_VAR_NO_OUTPUT", not output),
                                 ("HLC_PARAM_DEPENDENT", dependent)) if on]
        return (f"{{{c_string(name)}, {c_string_or_null(desc)}, {c_string_or_null(unit)}, "
                f"{_TYPES[type_]}, {' | '.join(flags) or '0'}}},")

    def _slot_rows(self, slots: list[Slot]) -> list[str]:
        return [self._info(s.name, s.unit, s.description, s.type, s.output) for s in slots]

    def _alias_rows(self) -> list[str]:
        kinds = {}
        for group in (self.states, self.ders, self.reals, self.discrete):
            for s in group:
                kinds[s.name] = s
        for q in self.params:
            kinds[q.slot.name] = q.slot
        rows = []
        for a in self.plan.aliases:
            if a.target == TIME:
                kind, index, type_ = TIME, 0, "Real"
            elif a.target in kinds:
                s = kinds[a.target]
                kind, index, type_ = s.kind, s.index, s.type
            else:
                raise CodegenError(f"alias {a.name!r} refers to {a.target!r}, which is not in "
                                   "the layout")
            info = self._info(a.name, a.unit, a.description, type_, True)[:-1]
            rows.append(f"{{{info}, {_KINDS[kind]}, {index}, {1 if a.negate else 0}}},")
        return rows

    # ---------------------------------------------------------------- assembly
    def build(self) -> dict[str, Any]:
        self._storage()
        self.ode_blocks = propagate_copies(self.plan.ode_blocks)
        n = len(self.states)
        self.sparse = n >= self.opt.sparse_from_states
        init_parts = self._lower(self._init_sequence(), cold=True)
        solver_blocks, output_blocks = self._split_ode()
        ode_seq, out_seq = Sequence("ode"), Sequence("out")
        self._emit(ode_seq, solver_blocks)
        self._emit(out_seq, output_blocks)
        ode_parts, out_parts = self._lower(ode_seq), self._lower(out_seq)
        jac = self._jacobian()
        self.tables: list[dict[str, Any]] = []
        fields = self._descriptor_fields()
        hybrid = HybridCode(self) if self.hybrid else None
        start_parts = self._lower(self._start_sequence(), cold=True) if hybrid else init_parts
        top = self._model_functions(start_parts, ode_parts, out_parts, jac)
        if hybrid is not None:
            top += hybrid.functions(init_parts, ode_parts, out_parts)
            fields += hybrid.fields()
        else:
            fields += [("n_relations", "0"), ("relations", "NULL"), ("n_reinits", "0"),
                       ("n_assertions", "0")]
        names = ("zero_crossings", "event_update", "next_time_event", "check")
        fields += [
            ("work_bytes", f"{self.storage.work_size} * sizeof(hlc_real)"),
            ("initialize", "model_initialize"),
            ("rhs", "model_rhs"),
            ("jacobian", "model_jacobian" if jac is not None else "NULL"),
            ("outputs", "model_outputs"),
        ] + [(n, f"model_{n}" if hybrid else "NULL") for n in names]
        for f in top + self.callbacks:
            f.rc = bool(f.calls)
            if not f.calls and (f.prologue or "(hlc_eval *e)" in f.signature):
                f.prologue.append("(void)e;")  # nothing to compute: keep -Wextra quiet

        files = self._files()
        prototypes = [f"HLC_INTERNAL int {q.name}(hlc_eval *e);" for q in self.parts]
        prototypes += [f.signature + ";" for f in self.callbacks]
        banner = {  # comments: everything through c_comment
            "generator": f"hlc {__version__}",
            "model": c_comment(self.plan.name, 200),
            "options": c_comment(self.opt.banner(), 200),
            "jacobian": c_comment(self.jacobian_note, 200),
            "statements": sum(q.n_stmts for q in self.parts),
            "files": len(files),
        }
        return {
            "banner": banner,
            "files": [{"index": i, "parts": f.parts, "n_stmts": f.n_stmts,
                       "cold": COLD_MARKER if f.cold else ""} for i, f in enumerate(files)],
            "prototypes": prototypes,
            "static_prototypes": [f.signature + ";" for f in top],
            "tables": self.tables,
            "fields": fields,
            "functions": top,
            "callbacks": self.callbacks,
        }

    def _table(self, cname: str, ctype: str, rows: list[str]) -> str:
        """Add a static table (if it has rows); returns its name or NULL for the descriptor."""
        if not rows:
            return "NULL"
        self.tables.append({"name": cname, "ctype": ctype, "rows": rows})
        return cname

    def _descriptor_fields(self) -> list[tuple[str, str]]:
        """Descriptor fields up to the pattern (the function pointers come last)."""
        plan, table, n = self.plan, self._table, len(self.states)
        exp = dict(plan.experiment)
        start = float(exp.get("StartTime", 0.0))
        stop = float(exp.get("StopTime", 1.0))
        interval = float(exp.get("Interval", (stop - start) / 500 if stop > start else 0.002))
        tol = float(exp.get("Tolerance", 1e-6))
        colptr, rowind = plan.jacobian_pattern.colptr, plan.jacobian_pattern.rowind
        if n and (len(colptr) != n + 1 or colptr[-1] != len(rowind)):
            raise CodegenError("the Jacobian pattern does not match the number of states")
        nominal = [float(v) for v in plan.state_nominal]
        param_rows = [self._info(q.slot.name, q.slot.unit, q.slot.description, q.slot.type,
                                 q.slot.output, q.dependent is not None) for q in self.params]
        defaults = _rows([c_double(float(q.default)) for q in self.params], 6)
        return [
            ("abi", "HLC_RT_ABI"),
            ("name", c_string(plan.name)),
            ("description", c_string_or_null(plan.description)),
            ("generator", c_string(plan.generator or f"hlc {__version__}")),
            ("n_states", c_int(n)),
            ("n_reals", c_int(len(self.reals))),
            ("n_params", c_int(len(self.params))),
            ("n_discrete", c_int(len(self.discrete))),
            ("n_zero_crossings", c_int(sum(1 for r in plan.relations if r.kind == "state"))),
            ("n_aliases", c_int(len(plan.aliases))),
            ("states", table("states", "hlc_var_info", self._slot_rows(self.states))),
            ("derivatives", table("derivatives", "hlc_var_info", self._slot_rows(self.ders))),
            ("reals", table("reals", "hlc_var_info", self._slot_rows(self.reals))),
            ("params", table("params", "hlc_var_info", param_rows)),
            ("param_defaults", table("param_defaults", "hlc_real", defaults)),
            ("discrete", table("discrete", "hlc_var_info", self._slot_rows(self.discrete))),
            ("aliases", table("aliases", "hlc_alias", self._alias_rows())),
            ("state_nominal", table("state_nominal", "hlc_real",
                                    _rows([c_double(v) for v in nominal], 6))
             if any(v != 1.0 for v in nominal) else "NULL"),
            ("experiment", f"{{{c_double(start)}, {c_double(stop)}, {c_double(interval)}, "
                           f"{c_double(tol)}}}"),
            ("linear_solver", "HLC_LS_SPARSE" if self.sparse else "HLC_LS_DENSE"),
            ("jac_nnz", c_int(len(rowind) if n else 0)),
            ("jac_colptr", table("jac_colptr", "int32_t", _rows([str(c) for c in colptr], 16))
             if n else "NULL"),
            ("jac_rowind", table("jac_rowind", "int32_t", _rows([str(r) for r in rowind], 16))
             if n else "NULL"),
            ("state_mirror", self._mirror_table(nominal) if n else "NULL"),
        ]

    def _mirror_table(self, nominal: list[float]) -> str:
        """The states' mirror symmetry (symmetry.py; the runtime's KLU solver uses it), or NULL."""
        from hlc.codegen.symmetry import state_mirror  # numpy: only when generating code

        labels = [(s.unit, v) for s, v in zip(self.states, nominal)]
        mirror = state_mirror(self.plan.jacobian_pattern, labels)
        if mirror is None:
            return "NULL"
        return self._table("state_mirror", "int32_t", _rows([str(k) for k in mirror], 16))

    def _split_ode(self) -> tuple[list[Block], list[Block]]:
        """The right-hand side's blocks that the solver needs -- those the derivatives and the
        state events' crossing functions depend on -- and the others, which compute reals that
        only the results show (loss powers, support angles): `outputs` runs them after the
        first, `rhs` and the Jacobian do not (the aircraft: 11 % of its expressions)."""
        wanted = {s.name for s in self.ders}
        for r in self.plan.relations:
            if r.kind == STATE_EVENT:
                for e in (r.expr, r.scale):
                    wanted.update(s.name for s in e.free_symbols)
        solver = live_blocks(self.ode_blocks, wanted)
        kept = {id(b) for b in solver}
        return solver, [b for b in self.ode_blocks if id(b) not in kept]

    def _model_functions(self, init_parts: list[Part], ode_parts: list[Part],
                         out_parts: list[Part], jac: dict[str, Any] | None) -> list[Function]:
        """The functions the descriptor points to (and the Jacobian's segment callbacks)."""
        top = [
            Function("static int model_initialize(hlc_data *d)",
                     ["hlc_eval e = {d, d->t, d->x, d->xdot, NULL, NULL};"],
                     [f"{q.name}(&e)" for q in init_parts]),
            Function("static int model_rhs(hlc_data *d, hlc_real t, const hlc_real *x, "
                     "hlc_real *xdot)",
                     ["hlc_eval e = {d, t, (hlc_real *)x, xdot, NULL, NULL};"],
                     [f"{q.name}(&e)" for q in ode_parts]),
            Function("static int model_outputs(hlc_data *d, hlc_real t, const hlc_real *x, "
                     "hlc_real *xdot)", ["hlc_eval e = {d, t, (hlc_real *)x, xdot, NULL, NULL};"],
                     [f"{q.name}(&e)" for q in ode_parts + out_parts]),
        ]
        if jac is None:
            return top
        groups = jac["groups"]
        fields = self._segment_tables(groups, jac["segments"], jac["segment_parts"])
        top.append(Function(
            "static int model_jacobian(hlc_data *d, hlc_real t, const hlc_real *x, "
            "const hlc_real *xdot, hlc_real *jac)",
            ["hlc_real *const w = (hlc_real *)d->work;",
             f"hlc_eval e = {{d, t, (hlc_real *)x, w + {jac['xd']}, NULL, NULL}};",
             f"static const hlc_jac_groups groups = {{{', '.join(fields)}}};",
             "(void)xdot; /* recomputed: the tangents need every intermediate value */"],
            [f"{q.name}(&e)" for q in ode_parts],
            f"return hlc_jacobian_forward(&e, &model, &groups, w + {jac['seed']}, "
            f"w + {jac['dxd']}, w + {jac['ran']}, jac, {1 if self.sparse else 0});"))
        return top

    def _segment_tables(self, groups: list[list[int]], segments: list[TangentSegment],
                        segment_parts: list[list[Part]]) -> list[str]:
        """The tables of hlc_jac_groups; returns its initializer fields."""
        start_ix = [0]
        for g in groups:
            start_ix.append(start_ix[-1] + len(g))
        functions = []
        for k, parts in enumerate(segment_parts):
            if len(parts) == 1:
                functions.append(parts[0].name)
                continue
            name = f"hlcg_tseg{k}"
            self.callbacks.append(Function(f"HLC_INTERNAL int {name}(hlc_eval *e)", [],
                                           [f"{q.name}(e)" for q in parts]))
            functions.append(name)
        words = (len(segments) + 63) // 64
        active = []
        for g in groups:
            cols = set(g)
            bits = [0] * words
            for s, sgm in enumerate(segments):
                if not sgm.columns.isdisjoint(cols):
                    bits[s // 64] |= 1 << (s % 64)
            active += [f"UINT64_C(0x{b:016x})" for b in bits]
        cell_start, cells = [0], []
        for sgm in segments:
            cells += [str(self.storage.work_index(c)) for c in sgm.cells]
            cell_start.append(len(cells))
        table = self._table
        return [str(len(groups)),
                table("jac_group_start", "int32_t", _rows([str(v) for v in start_ix], 16)),
                table("jac_group_cols", "int32_t", _rows([str(c) for g in groups for c in g], 16)),
                str(len(segments)), table("jac_segments", "hlc_part_fn", _rows(functions, 4)),
                table("jac_active", "uint64_t", _rows(active, 4)),
                table("jac_cell_start", "int32_t", _rows([str(v) for v in cell_start], 16)),
                table("jac_cells", "int32_t", _rows(cells, 16))]

    def _files(self) -> list[FileContext]:
        """Parts into files of at most `max_file_stmts` statements.  A model that needs more
        than one file, or whose descriptor tables are big (`TABLES_ALONE`), gets its run-once
        (cold) parts first, in files of their own: the main file then holds the tables and
        run-once code (compiled at -O0), the rest compiles beside it."""
        parts = self.parts
        split = (sum(q.n_stmts for q in parts) > self.opt.max_file_stmts
                 or len(self._all_names()) > TABLES_ALONE)
        if split:
            parts = [q for q in parts if q.cold] + [q for q in parts if not q.cold]
        files = [FileContext()]
        for part in parts:
            cur = files[-1]
            if cur.parts and (cur.n_stmts + part.n_stmts > self.opt.max_file_stmts
                              or (split and cur.cold and not part.cold)):
                cur = FileContext()
                files.append(cur)
            cur.parts.append(part)
            cur.n_stmts += part.n_stmts
        return files


def build_context(plan: SimPlan, options: CodegenOptions | None = None) -> dict[str, Any]:
    """The complete template context of `plan` (see module docstring)."""
    return ContextBuilder(plan, options or CodegenOptions()).build()
