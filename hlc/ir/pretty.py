"""Readable, stable text for every IR (``hlc emit ast|flat``, test failure messages, goldens)."""

from __future__ import annotations

import re
from typing import Any

from hlc.ir import ast
from hlc.ir.expr import (Array, Binary, Bool, Call, Colon, Comprehension, Expr, IfExpr, Matrix,
                         Num, Range, Ref, Str, Time, Unary, Var)
from hlc.ir.flat import FCall, FEquation, FIf, FlatEquation, FlatModel, FlatVar, FWhen

# Binding strength, as in the grammar: or < and < not < relations < + - < * / < ^ < unary.
_PREC = {"or": 1, "and": 2, "<": 4, "<=": 4, ">": 4, ">=": 4, "==": 4, "<>": 4,
         "+": 5, "-": 5, ".+": 5, ".-": 5, "*": 6, "/": 6, ".*": 6, "./": 6, "^": 8, ".^": 8}


def natural_key(name: str) -> tuple[Any, ...]:
    """Sort key that orders ``seg[2]`` before ``seg[10]``."""
    return tuple(int(p) if p.isdigit() else p for p in re.split(r"(\d+)", name))


def number(v: int | float) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    text = repr(float(v))
    return text[:-2] if text.endswith(".0") and "e" not in text else text


def expr(e: Expr, parent: int = 0) -> str:
    """Modelica-syntax text of an expression, with only the parentheses it needs."""
    if isinstance(e, Num):
        text = number(e.value)
        return f"({text})" if e.value < 0 and parent else text
    if isinstance(e, Bool):
        return "true" if e.value else "false"
    if isinstance(e, Str):
        return '"' + e.value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    if isinstance(e, Var):
        return e.name
    if isinstance(e, Time):
        return "time"
    if isinstance(e, Ref):
        return ".".join(p.name + (f"[{', '.join(expr(s) for s in p.subs)}]" if p.subs else "")
                        for p in e.parts)
    if isinstance(e, Colon):
        return ":"
    if isinstance(e, Unary):
        if e.op == "not":
            return _wrap(f"not {expr(e.operand, 3)}", 3, parent)
        return _wrap(f"{e.op}{expr(e.operand, 6)}", 5, parent)
    if isinstance(e, Binary):
        p = _PREC[e.op]
        right = p + 1 if e.op not in ("^", ".^") else p + 1
        left = p if e.op not in ("^", ".^") else p + 1
        return _wrap(f"{expr(e.left, left)} {e.op} {expr(e.right, right)}", p, parent)
    if isinstance(e, Call):
        args = [expr(a) for a in e.args] + [f"{n} = {expr(v)}" for n, v in e.named]
        return f"{e.func}({', '.join(args)})"
    if isinstance(e, IfExpr):
        text = " ".join(("if" if k == 0 else "elseif") + f" {expr(c)} then {expr(v)}"
                        for k, (c, v) in enumerate(e.branches)) + f" else {expr(e.else_)}"
        return f"({text})" if parent else text
    if isinstance(e, Array):
        return "{" + ", ".join(expr(x) for x in e.items) + "}"
    if isinstance(e, Matrix):
        return "[" + "; ".join(", ".join(expr(x) for x in row) for row in e.rows) + "]"
    if isinstance(e, Range):
        mid = f":{expr(e.step)}" if e.step is not None else ""
        return f"{expr(e.start)}{mid}:{expr(e.stop)}"
    if isinstance(e, Comprehension):
        its = ", ".join(n + (f" in {expr(r)}" if r is not None else "") for n, r in e.iterators)
        return f"{expr(e.body)} for {its}"
    raise TypeError(f"no printer for {type(e).__name__}")


def _wrap(text: str, prec: int, parent: int) -> str:
    return f"({text})" if prec < parent else text


# ---- flat model ---------------------------------------------------------------------------------

def equation(eq: FlatEquation, indent: str = "  ") -> str:
    if isinstance(eq, FEquation):
        return f"{indent}{expr(eq.lhs)} = {expr(eq.rhs)};"
    if isinstance(eq, FCall):
        return f"{indent}{expr(eq.call)};"
    lines = []
    if isinstance(eq, FIf):
        for k, (cond, body) in enumerate(eq.branches):
            lines.append(f"{indent}{'if' if k == 0 else 'elseif'} {expr(cond)} then")
            lines += [equation(b, indent + "  ") for b in body]
        if eq.else_:
            lines.append(f"{indent}else")
            lines += [equation(b, indent + "  ") for b in eq.else_]
        lines.append(f"{indent}end if;")
    elif isinstance(eq, FWhen):
        for k, (cond, body) in enumerate(eq.branches):
            lines.append(f"{indent}{'when' if k == 0 else 'elsewhen'} {expr(cond)} then")
            lines += [equation(b, indent + "  ") for b in body]
        lines.append(f"{indent}end when;")
    return "\n".join(lines)


def variable(v: FlatVar) -> str:
    prefix = [] if v.variability == "continuous" else [v.variability]
    if v.causality:
        prefix.append(v.causality)
    if v.flow:
        prefix.append("flow")
    attrs = []
    if v.start is not None:
        attrs.append(f"start = {expr(v.start)}")
    if v.fixed is not None:
        attrs.append(f"fixed = {'true' if v.fixed else 'false'}")
    for key, value in v.attributes:
        text = value if key == "stateSelect" else repr_str(value) if isinstance(value, str) \
            else expr(value)
        attrs.append(f"{key} = {text}")
    text = " ".join(prefix + [v.type, v.name])
    if attrs:
        text += f"({', '.join(attrs)})"
    if v.binding is not None:
        text += f" = {expr(v.binding)}"
    marks = [m for m, on in (("structural", v.structural), ("top-level input", v.top_level_input),
                             ("protected", v.protected)) if on]
    if marks:
        text += f"  /* {', '.join(marks)} */"
    return f"  {text};"


def repr_str(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def flat_model(m: FlatModel) -> str:
    """The whole flat model as Modelica-like text (stable: sorted, no source positions)."""
    out = [f"model {m.name}"]
    out += [variable(v) for v in m.variables]
    out.append("equation")
    last = None
    for eq in m.equations:
        if eq.origin.instance != last:
            last = eq.origin.instance
            out.append(f"  // {last or '(model)'}")
        out.append(equation(eq))
    if m.initial_equations:
        out.append("initial equation")
        out += [equation(eq) for eq in m.initial_equations]
    if m.experiment:
        args = ", ".join(f"{k} = {number(v)}" for k, v in m.experiment)
        out.append(f"  annotation(experiment({args}));")
    out.append(f"end {m.name};")
    return "\n".join(out) + "\n"


# ---- AST ----------------------------------------------------------------------------------------

def module(m: ast.Module) -> str:
    """An indented outline of a parsed file: classes, elements and equations."""
    out: list[str] = []
    if m.within is not None:
        out.append(f"within {'.'.join(m.within)};")
    for c in m.classes:
        _class(c, "", out)
    return "\n".join(out) + "\n"


def _modification(m: ast.Modification | None) -> str:
    if m is None:
        return ""
    text = ""
    if m.args:
        parts = []
        for a in m.args:
            flags = ("each " if a.each else "") + ("final " if a.final else "")
            parts.append(flags + ".".join(a.path) + _modification(a.mod))
        text = "(" + ", ".join(parts) + ")"
    if m.binding is not None:
        text += f" = {expr(m.binding)}"
    return text


def _class(c: ast.ClassDef, ind: str, out: list[str]) -> None:
    head = ("partial " if c.partial else "") + f"{c.kind} {c.name}"
    if c.short is not None:
        dims = f"[{', '.join(expr(d) for d in c.short.dims)}]" if c.short.dims else ""
        cause = f"{c.short.causality} " if c.short.causality else ""
        out.append(f"{ind}{head} = {cause}{c.short.base}{dims}{_modification(c.short.modification)};")
        return
    if c.enum_literals is not None:
        out.append(f"{ind}{head} = enumeration({', '.join(c.enum_literals)});")
        return
    out.append(f"{ind}{head}" + (f" {repr_str(c.comment)}" if c.comment else ""))
    for el in c.elements:
        vis = "protected " if getattr(el, "protected", False) else ""
        if isinstance(el, ast.ClassDef):
            _class(el, ind + "  ", out)
        elif isinstance(el, ast.Extends):
            out.append(f"{ind}  {vis}extends {el.base}{_modification(el.modification)};")
        elif isinstance(el, ast.Import):
            target = f"{el.alias} = {el.target}" if el.alias else str(el.target)
            out.append(f"{ind}  import {target}{'.*' if el.wildcard else ''};")
        else:
            p = el.prefixes
            words = [w for w in (p.variability, p.causality, "flow" if p.flow else None,
                                 "final" if p.final else None) if w]
            dims = f"[{', '.join(expr(d) for d in el.dims)}]" if el.dims else ""
            cond = f" if {expr(el.condition)}" if el.condition is not None else ""
            out.append(f"{ind}  {vis}{' '.join(words + [str(el.type_name)])} {el.name}{dims}"
                       f"{_modification(el.modification)}{cond};")
    for title, eqs in (("equation", c.equations), ("initial equation", c.initial_equations)):
        if eqs:
            out.append(f"{ind}{title}")
            out += [_ast_equation(e, ind + "  ") for e in eqs]
    if c.algorithms:
        out.append(f"{ind}algorithm  // {len(c.algorithms)} statement(s)")
    if c.annotation is not None:
        out.append(f"{ind}  annotation{_modification(c.annotation)};")
    out.append(f"{ind}end {c.name};")


def _ast_equation(e: ast.Equation, ind: str) -> str:
    if isinstance(e, ast.EqSimple):
        return f"{ind}{expr(e.lhs)} = {expr(e.rhs)};"
    if isinstance(e, ast.EqCall):
        return f"{ind}{expr(e.call)};"
    if isinstance(e, ast.EqConnect):
        return f"{ind}connect({expr(e.a)}, {expr(e.b)});"
    if isinstance(e, ast.EqFor):
        its = ", ".join(n + (f" in {expr(r)}" if r is not None else "") for n, r in e.iterators)
        body = "\n".join(_ast_equation(b, ind + "  ") for b in e.body)
        return f"{ind}for {its} loop\n{body}\n{ind}end for;"
    if isinstance(e, ast.EqIf):
        lines = []
        for k, (c, body) in enumerate(e.branches):
            lines.append(f"{ind}{'if' if k == 0 else 'elseif'} {expr(c)} then")
            lines += [_ast_equation(b, ind + "  ") for b in body]
        if e.else_:
            lines.append(f"{ind}else")
            lines += [_ast_equation(b, ind + "  ") for b in e.else_]
        return "\n".join(lines + [f"{ind}end if;"])
    lines = []
    for k, (c, body) in enumerate(e.branches):
        lines.append(f"{ind}{'when' if k == 0 else 'elsewhen'} {expr(c)} then")
        lines += [_ast_equation(b, ind + "  ") for b in body]
    return "\n".join(lines + [f"{ind}end when;"])


# ---- DAE -----------------------------------------------------------------------------------------

def dae(d: "Any") -> str:
    """The DAE: unknowns with start values, parameters, residuals ``0 = expr``, aliases."""
    out = [f"dae {d.name}  // schema {d.schema_version}"]
    out.append(f"unknowns ({len(d.unknowns)}):")
    for v in d.unknowns:
        start = f" start={v.start}" + (" fixed" if v.fixed else "") if v.start is not None else ""
        out.append(f"  {v.name}{start}" + (f" priority={v.state_priority}"
                                          if v.state_priority != 2 else ""))
    out.append(f"parameters ({len(d.parameters)}):")
    for p in d.parameters:
        out.append(f"  {p.name} = {p.value}" + ("  /* structural */" if p.structural else ""))
    if d.inputs:
        out.append("inputs: " + ", ".join(d.inputs))
    out.append(f"equations ({len(d.equations)}):")
    out += [f"  0 = {r.expr}" for r in d.equations]
    if d.initial_equations:
        out.append(f"initial equations ({len(d.initial_equations)}):")
        out += [f"  0 = {r.expr}" for r in d.initial_equations]
    out.append(f"aliases ({len(d.aliases)}):")
    out += [f"  {a.name} = {'-' if a.negate else ''}{a.target}" for a in d.aliases]
    if d.discrete or d.relations or d.assertions:
        start = [_Start(v.name, v.start) for v in d.discrete]
        out += _hybrid_sections(d.discrete, start, d.discrete_equations, d.relations,
                                d.reinits, d.assertions)
    return "\n".join(out) + "\n"


class _Start:
    """(target, expr) as the plan's Assign prints it."""

    def __init__(self, target: str, expr: Any):
        self.target, self.expr = target, expr


# ---- simulation plan -------------------------------------------------------------------------------

def plan(p: "Any") -> str:
    """The simulation plan: storage layout and the blocks of initialization and the RHS."""
    out = [f"plan {p.name}  // {p.generator}"]
    for title, group in (("states x", p.states), ("derivatives xdot", p.derivatives),
                         ("reals v", p.reals)):
        out.append(f"{title} ({len(group)}):")
        out += [f"  [{s.index}] {s.name}" for s in group]
    out.append(f"parameters p ({len(p.parameters)}):")
    for q in p.parameters:
        how = f" := {q.dependent}" if q.dependent is not None else f" = {number(q.default)}"
        out.append(f"  [{q.slot.index}] {q.slot.name}{how}")
    out.append(f"aliases ({len(p.aliases)}):")
    out += [f"  {a.name} = {'-' if a.negate else ''}{a.target}" for a in p.aliases]
    for title, blocks in (("initialization", p.init_blocks), ("right-hand side", p.ode_blocks)):
        out.append(f"{title} ({len(blocks)} blocks):")
        out += [_plan_block(b) for b in blocks]
    if p.discrete or p.relations or p.assertions:
        out += _hybrid_sections(p.discrete, p.discrete_start, p.discrete_blocks, p.relations,
                                p.reinits, p.assertions)
    pattern = p.jacobian_pattern
    out.append(f"jacobian pattern: {len(pattern.rowind)} entries for {len(p.states)} states")
    return "\n".join(out) + "\n"


def _hybrid_sections(discrete: Any, start: Any, blocks: Any, relations: Any, reinits: Any,
                     assertions: Any) -> list[str]:
    """Discrete variables, their start values and equations, the relations (event
    indicators), reinits and assertions -- the hybrid part of a DAE or plan."""
    out = [f"discrete d ({len(discrete)}):"]
    out += [f"  [{getattr(s, 'index', k)}] {s.type} {s.name}"
            + ("" if getattr(s, "output", True) else "  // " + (s.description or "internal"))
            for k, s in enumerate(discrete)]
    if start:
        out.append(f"discrete start values ({len(start)}):")
        out += [f"  {a.target} := {a.expr}" for a in start]
    out.append(f"discrete equations, every event-iteration pass ({len(blocks)}):")
    out += [f"  {a.target} := {a.expr}" for a in blocks]
    out.append(f"relations ({len(relations)}):")
    for r in relations:
        if r.kind == "time":
            what = f"time event at {r.threshold} (rate {r.expr})"
        elif r.kind == "sample":
            what = f"sample({r.threshold}, {r.interval})"
        else:
            what = f"{r.expr} {'>' if r.strict else '>='} 0" + \
                (" (initialization only)" if r.kind == "initial" else "")
        out.append(f"  {r.name}: {what}  // {r.label}")
    if reinits:
        out.append(f"reinits ({len(reinits)}):")
        out += [f"  when {r.condition}: {r.target} := {r.expr}" for r in reinits]
    if assertions:
        out.append(f"assertions ({len(assertions)}):")
        out += [f"  {a.level} when {a.condition}: {a.message!r}" for a in assertions]
    return out


def _plan_block(b: "Any") -> str:
    kind = type(b).__name__
    if kind == "Assign":
        return f"  {b.target} := {b.expr}"
    if kind == "LinearSystem":
        n = len(b.targets)
        rows = [", ".join(str(b.matrix[i * n + j]) for j in range(n)) for i in range(n)]
        text = (f"  solve [{'; '.join(rows)}] * ({', '.join(b.targets)}) = "
                f"({', '.join(str(x) for x in b.rhs)})")
        if b.fallback is not None:  # a torn mixed loop: the whole loop where this is singular
            text += "\n    if not regular:" + _plan_block(b.fallback)[1:].replace("\n", "\n  ")
        return text
    lines = [f"  newton on ({', '.join(b.tears)})  // {b.label}"]
    lines += [f"    {a.target} := {a.expr}" for a in b.inner]
    lines += [f"    0 = {r}" for r in b.residuals]
    return "\n".join(lines)
