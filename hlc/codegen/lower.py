"""Statement sequences -> C functions of bounded size (the part of codegen that scales).

A `Sequence` is an ordered list of `Assign`s (``target := expr``, target a name in the `Storage`
table) and `Raw` C statements (solver calls).  `lower` turns it into `Part`s: C functions
``int NAME(hlc_eval *e)`` of at most `max_stmts` statements each, because gcc's register
allocation is superlinear in the size of a function (toolchain.md §3: 500-statement chunks
compile 3x faster than one 20k-statement function at -O1).

Common subexpressions are eliminated with symengine's `cse` per window of consecutive units,
sized so that one window fills about one part.  Temporaries are emitted lazily, right before the
first statement that needs them: a temporary may depend on a target assigned earlier in the
same window, so hoisting all of them to the top would read values before they are computed.
A temporary that ends up used in another part than the one defining it (only when a single
window is too big for one part) is stored in the work array instead of a local (``w[k]``):
values cross function boundaries through d->v / d->work, never through globals.

The windows that fit one part are printed at once (temporaries in the order of their first
use, so that every instance of a component prints alike) and rerolled together: runs of
statements that repeat with shifted indices become loops (reroll.py).  Parts are then cut
where no local temporary lives across, and a loop counts as its body's statements: gcc's
cost is the code it compiles, not the iterations.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Iterable

import symengine as se

from hlc.codegen.cprinter import CPrinter
from hlc.codegen.errors import CodegenError
from hlc.codegen.literals import c_comment
from hlc.codegen.reroll import Line, Loop, reroll
from hlc.ir.plan import Assign

Expr = Any

# Local variables a part may declare, in declaration order: name -> C declaration.
LOCALS = {
    "t": "const hlc_real t = e->t;",
    "x": "hlc_real *const x = e->x;",
    "xdot": "hlc_real *const xdot = e->xdot;",
    "v": "hlc_real *const v = e->d->v;",
    "p": "hlc_real *const p = e->d->p;",
    "dd": "hlc_real *const dd = e->d->d;",
    "w": "hlc_real *const w = (hlc_real *)e->d->work;",
    "z": "const hlc_real *const z = e->z;",
    "r": "hlc_real *const r = e->r;",
    "rc": "int rc;",
}


@dataclass(frozen=True, slots=True)
class Raw:
    """Verbatim C statement lines (already safe), using the listed locals."""

    lines: tuple[str, ...]
    uses: tuple[str, ...] = ()


@dataclass
class Sequence:
    """What one generated function computes, in order."""

    name: str  # C identifier stem, e.g. "ode"
    items: list[Assign | Raw] = field(default_factory=list)
    tangent: bool = False  # a Jacobian tangent segment (its linear systems mostly get b = 0)

    def assign(self, target: str, expr: Expr) -> None:
        self.items.append(Assign(target, expr))

    def raw(self, *lines: str, uses: Iterable[str] = ()) -> None:
        self.items.append(Raw(tuple(lines), tuple(uses)))


@dataclass
class Part:
    """One generated C function ``HLC_INTERNAL int name(hlc_eval *e)``."""

    name: str
    decls: list[str]
    lines: list[str]
    n_stmts: int
    cold: bool = False  # runs once per simulation (initialization): compiled at -O0


class Storage:
    """Every name generated code can read or write -> its C accessor, plus the work array.

    Plan names map to ``x[i]``, ``xdot[i]``, ``v[i]``, ``p[i]``, ``dd[i]`` (discrete) and ``t``.
    Synthetic names (work-array cells, the iterate/output of equation-system callbacks) use a
    prefix that no plan name starts with, so they can never be confused with user names.
    """

    def __init__(self, names: Iterable[str]):
        self.access: dict[str, tuple[str, str | None]] = {}
        self.lvalue: dict[str, str] = {}  # write accessor where it differs from the read one
        self.comment: dict[str, str] = {}
        self.int_targets: set[str] = set()
        self.work_size = 0
        names = list(names)
        prefix = "$hlc:"
        while any(n.startswith(prefix) for n in names):
            prefix = "$" + prefix
        self.prefix = prefix

    def add(self, name: str, text: str, kind: str | None, *, lvalue: str | None = None,
            integer: bool = False) -> None:
        """Register a plan name read as `text` (and written as `lvalue`, if different)."""
        if name in self.access:
            raise CodegenError(f"the name {name!r} has two storage locations")
        self.access[name] = (text, kind)
        if lvalue is not None:
            self.lvalue[name] = lvalue
        self.comment[name] = c_comment(name)
        if integer:
            self.int_targets.add(name)

    def alloc(self, n: int) -> int:
        """Reserve n doubles of d->work; returns the offset."""
        off = self.work_size
        self.work_size += n
        return off

    def _synthetic(self, key: str, text: str, kind: str) -> str:
        name = self.prefix + key
        if name not in self.access:
            self.access[name] = (text, kind)
        return name

    def w(self, k: int) -> str:
        """Synthetic name of work cell k."""
        return self._synthetic(f"w{k}", f"w[{k}]", "w")

    def work_index(self, name: str) -> int:
        """k of the work cell `name` (a name made by `w`)."""
        text, kind = self.access[name]
        if kind != "w":
            raise CodegenError(f"{name!r} is not a work cell")
        return int(text[2:-1])

    def z(self, i: int) -> str:
        """Synthetic name of component i of an equation-system iterate."""
        return self._synthetic(f"z{i}", f"z[{i}]", "z")

    def r(self, i: int) -> str:
        """Synthetic name of component i of an equation-system callback's output."""
        return self._synthetic(f"r{i}", f"r[{i}]", "r")


# ------------------------------------------------------------------------------------------
# lowering
# ------------------------------------------------------------------------------------------

@dataclass(slots=True)
class _Element:
    """What a part is cut from: a printed statement or loop (`printed`, with the locals it
    uses), a raw statement, a statement of a window too big for one part (`stmt`, printed
    with the part), or such a window whole (`big`, before it is cut).  `weight`: emitted
    statements; `safe_after`: no local temporary lives across its end."""

    weight: int
    safe_after: bool
    printed: Line | Loop | None = None
    uses: set[str] = field(default_factory=set)
    raw: Raw | None = None
    stmt: _Stmt | None = None
    big: list[_Stmt] | None = None


@dataclass(slots=True)
class _Stmt:
    kind: str  # "tmp" | "set" | "raw"
    target: Any  # temp id (tmp), name (set), Raw (raw)
    expr: Expr
    temps: list[int]  # global temp ids the expression reads
    group: dict[str, int] | None  # cse name -> global temp id


def _inline_negations(repl: list[tuple[Any, Expr]],
                      reduced: list[Expr]) -> tuple[list[tuple[Any, Expr]], list[Expr]]:
    """cse's output without temporaries that only negate a symbol (``q = -v[10]``): their
    readers negate in place (exact, and free).  Such a temporary, shared by the equations of
    two neighbouring instances, would keep `reroll` from making a loop of them."""
    trivial: dict[Any, Expr] = {}
    kept: list[tuple[Any, Expr]] = []
    for sym, ex in repl:
        if trivial:
            ex = ex.xreplace(trivial)
        if isinstance(ex, se.Mul) and len(ex.args) == 2 and ex.args[0] == -1 \
                and isinstance(ex.args[1], se.Symbol):
            trivial[sym] = ex
        else:
            kept.append((sym, ex))
    if not trivial:
        return repl, reduced
    return kept, [r if r.free_symbols.isdisjoint(trivial) else r.xreplace(trivial)
                  for r in reduced]


def _temps_by_first_use(printed: list[tuple[Line, set[str]]]) -> list[tuple[Line, set[str]]]:
    """The temporaries emitted before a statement, reordered by their first use in its
    printed text (depth first: a temporary after those it reads).  cse's order follows the
    hashes of the names; this one is the same for every instance of a component."""
    out: list[tuple[Line, set[str]]] = []
    i = 0
    while i < len(printed):
        j = i
        while j < len(printed) and printed[j][0].defines is not None:
            j += 1
        if j - i > 1 and j < len(printed):
            pending = {item[0].defines: item for item in printed[i:j]}
            order: list[tuple[Line, set[str]]] = []

            def visit(line: Line) -> None:
                for t in line.temps:
                    item = pending.pop(t, None) if t != line.defines else None
                    if item is not None:
                        visit(item[0])
                        order.append(item)

            visit(printed[j][0])
            out += order + [item for item in printed[i:j] if item[0].defines in pending]
        else:
            out += printed[i:j]
        out += printed[j:j + 1]
        i = j + 1
    return out


class Lowerer:
    """Turns sequences into parts; one per generated model (temp ids are model-wide)."""

    def __init__(self, storage: Storage, *, max_stmts: int = 300, cse: bool = True,
                 loops: bool = True):
        self.storage = storage
        self.max_stmts = max_stmts
        self.cse = cse
        self.loops = loops  # reroll repeated statements into loops (reroll.py)
        self.printer = CPrinter(storage.access)
        self._next_temp = 0
        self._window = max(1, max_stmts * 2 // 3)

    # ---------------------------------------------------------------- windows and cse
    def _cse_window(self, units: list[Assign]) -> list[_Stmt]:
        exprs = [u.expr for u in units]
        if not self.cse:
            return [_Stmt("set", u.target, u.expr, [], None) for u in units]
        repl, reduced = se.cse(exprs)
        repl, reduced = _inline_negations(repl, reduced)
        if not repl:
            return [_Stmt("set", u.target, r, [], None) for u, r in zip(units, reduced)]
        base = self._next_temp
        self._next_temp += len(repl)
        group = {sym.name: base + i for i, (sym, _) in enumerate(repl)}

        def temps_of(expr: Expr) -> list[int]:
            return sorted(group[s.name] for s in expr.free_symbols if s.name in group)

        repl_deps = [temps_of(ex) for _, ex in repl]
        emitted = [False] * len(repl)
        out: list[_Stmt] = []
        for unit, red in zip(units, reduced):
            deps = temps_of(red)
            # transitive closure of unemitted temporaries, emitted in cse (topological) order
            todo, need = [d - base for d in deps if not emitted[d - base]], set()
            while todo:
                i = todo.pop()
                if i in need or emitted[i]:
                    continue
                need.add(i)
                todo.extend(d - base for d in repl_deps[i] if not emitted[d - base])
            for i in sorted(need):
                out.append(_Stmt("tmp", base + i, repl[i][1], repl_deps[i], group))
                emitted[i] = True
            out.append(_Stmt("set", unit.target, red, deps, group))
        return out

    def _windows(self, units: list[Assign]) -> list[list[_Stmt]]:
        """cse over windows of units, each window's output fitting one part if possible."""
        blocks: list[list[_Stmt]] = []
        pos = 0
        while pos < len(units):
            size = min(self._window, len(units) - pos)
            stmts = self._cse_window(units[pos:pos + size])
            while len(stmts) > self.max_stmts and size > 1:
                size = max(1, size // 2)
                stmts = self._cse_window(units[pos:pos + size])
            blocks.append(stmts)
            pos += size
            # adapt the window to the statement yield of the last one
            ratio = len(stmts) / size
            self._window = max(1, min(self.max_stmts, int(0.9 * self.max_stmts / ratio)))
        return blocks

    # ---------------------------------------------------------------- parts
    def lower(self, seq: Sequence) -> list[Part]:
        """The parts of `seq`: windows of cse'd statements, printed and rerolled where they
        fit a part, cut into parts of at most `max_stmts` emitted statements."""
        elements: list[_Element] = []
        run: list[Assign] = []
        for item in seq.items:
            if isinstance(item, Assign):
                run.append(item)
                continue
            if run:
                elements.extend(self._window_elements(run))
                run = []
            elements.append(_Element(1, True, raw=item))
        if run:
            elements.extend(self._window_elements(run))

        # cut into parts at safe places (no local temporary lives across), windows too big
        # for one part into pieces (their temporaries read in another piece are spilled)
        chunks: list[list[_Element]] = []
        cur: list[_Element] = []
        weight = 0
        safe = 0  # elements of cur up to the last safe cut
        for el in elements:
            if el.big is not None:
                if cur:
                    chunks.append(cur)
                blk = el.big
                pieces = [blk[k:k + self.max_stmts] for k in range(0, len(blk), self.max_stmts)]
                chunks.extend([_Element(1, False, stmt=st) for st in piece] for piece in pieces[:-1])
                cur = [_Element(1, False, stmt=st) for st in pieces[-1]]
                weight, safe = len(cur), len(cur)
                continue
            if cur and weight + el.weight > self.max_stmts and safe:
                chunks.append(cur[:safe])
                cur = cur[safe:]
                weight, safe = sum(e.weight for e in cur), 0
            cur.append(el)
            weight += el.weight
            if el.safe_after:
                safe = len(cur)
        if cur:
            chunks.append(cur)

        # temporaries of big windows read outside the part that defines them: work array
        defined_in: dict[int, int] = {}
        for ci, chunk in enumerate(chunks):
            for el in chunk:
                if el.stmt is not None and el.stmt.kind == "tmp":
                    defined_in[el.stmt.target] = ci
        spill: dict[int, int] = {}
        for ci, chunk in enumerate(chunks):
            for el in chunk:
                for tid in el.stmt.temps if el.stmt is not None else ():
                    if defined_in[tid] != ci and tid not in spill:
                        spill[tid] = self.storage.alloc(1)

        return [self._print_part(f"hlcg_{seq.name}_{ci}", chunk, spill)
                for ci, chunk in enumerate(chunks)]

    def _window_elements(self, units: list[Assign]) -> list[_Element]:
        """The windows of a run of assignments as elements: windows that fit one part printed
        (temporaries as locals) and rerolled together, bigger ones as they are."""
        out: list[_Element] = []
        small: list[list[_Stmt]] = []
        for blk in self._windows(units):
            if len(blk) <= self.max_stmts:
                small.append(blk)
                continue
            out.extend(self._rerolled(small))
            small = []
            out.append(_Element(len(blk), True, big=blk))
        out.extend(self._rerolled(small))
        return out

    def _rerolled(self, blocks: list[list[_Stmt]]) -> list[_Element]:
        """Consecutive windows, each small enough for one part, printed (temporaries as
        locals, by first use) and rerolled into loops where they repeat, as elements that
        say where a part may end."""
        printed: list[tuple[Line, set[str]]] = []
        overlays: dict[int, dict[str, tuple[str, str | None]]] = {}
        for blk in blocks:
            for st in blk:
                text, comment, used = self._print_stmt(st, {}, overlays)
                printed.append((Line(text, comment, st.target if st.kind == "tmp" else None),
                                used))
        printed = _temps_by_first_use(printed)
        lines = [line for line, _ in printed]
        uses = [used for _, used in printed]
        items = reroll(lines) if self.loops else list(lines)
        # a cut after an item is safe when no local temporary defined before is read after
        last_read: dict[int, int] = {}
        for pos, line in enumerate(lines):
            for t in line.temps:
                last_read[t] = pos
        out: list[_Element] = []
        pos, live_until = 0, -1
        for item in items:
            n = item.n_stmts * item.count if isinstance(item, Loop) else 1
            used = set().union(*uses[pos:pos + n])
            for line in lines[pos:pos + n]:
                if line.defines is not None:
                    live_until = max(live_until, last_read.get(line.defines, -1))
            pos += n
            weight = item.n_stmts + 1 if isinstance(item, Loop) else 1
            out.append(_Element(weight, live_until < pos, printed=item, uses=used))
        return out

    def _print_stmt(self, st: _Stmt, spill: dict[int, int],
                    overlays: dict[int, dict[str, tuple[str, str | None]]]
                    ) -> tuple[str, str | None, set[str]]:
        """(C statement, comment or None, locals used) of an assignment or temporary;
        `overlays` caches the temporaries' accessors per cse group (one per caller)."""
        pr = self.printer
        pr.used = set()
        if st.group is not None:
            ov = overlays.get(id(st.group))
            if ov is None:
                ov = {n: self._temp_access(t, spill) for n, t in st.group.items()}
                overlays[id(st.group)] = ov
            pr.overlay = ov
        else:
            pr.overlay = {}
        rhs = pr.doprint(st.expr)
        pr.overlay = {}
        if st.kind == "tmp":
            text, kind = self._temp_access(st.target, spill)
            if kind:
                pr.used.add(kind)
                return f"{text} = {rhs};", None, pr.used
            return f"const hlc_real {text} = {rhs};", None, pr.used
        acc = self.storage.access.get(st.target)
        if acc is None:
            raise CodegenError(f"no storage for the target {st.target!r}")
        text, kind = acc
        text = self.storage.lvalue.get(st.target, text)
        if kind:
            pr.used.add(kind)
        if st.target in self.storage.int_targets:
            rhs = f"(hlc_int)({rhs})"
        return f"{text} = {rhs};", self.storage.comment.get(st.target), pr.used

    def _temp_access(self, tid: int, spill: dict[int, int]) -> tuple[str, str | None]:
        k = spill.get(tid)
        return (f"w[{k}]", "w") if k is not None else (f"q{tid}", None)

    def _print_part(self, name: str, chunk: list[_Element], spill: dict[int, int]) -> Part:
        lines: list[str] = []
        used: set[str] = set()
        overlays: dict[int, dict[str, tuple[str, str | None]]] = {}
        for el in chunk:
            if el.raw is not None:
                lines.extend(el.raw.lines)
                used.update(el.raw.uses)
            elif el.stmt is not None:
                text, comment, u = self._print_stmt(el.stmt, spill, overlays)
                lines.append(text + (f" /* {comment} */" if comment else ""))
                used |= u
            elif isinstance(el.printed, Loop):
                lines.extend(el.printed.lines)
                used |= el.uses
            else:
                line = el.printed
                lines.append(line.text + (f" /* {line.comment} */" if line.comment else ""))
                used |= el.uses
        decls = [decl for key, decl in LOCALS.items() if key in used] or ["(void)e;"]
        return Part(name, decls, lines, sum(el.weight for el in chunk))
