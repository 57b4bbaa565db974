"""Flattening: the instance tree -> flat variables and equations with hierarchical names.

Stage 2c.  Expressions are rewritten from `Ref`s to scalar `Var`s (whole arrays become `Array`s
and array equations become one equation per element), for-equations are unrolled, if-equations
with parameter conditions are resolved, constants are inlined, and every `connect` is recorded
for `connect.py`.  Each equation keeps the instance that wrote it and its span.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterator

from hlc.diagnostics import Span, error
from hlc.ir import ast
from hlc.ir.expr import (Array, Binary, Bool, Call, Colon, Comprehension, Expr, IfExpr, Matrix,
                         Num, Range, Ref, Str, Time, Unary, Var)
from hlc.ir.flat import FCall, FEquation, FIf, FlatEquation, FWhen, Origin
from hlc.passes.frontend.classes import ClassNode
from hlc.passes.frontend.evaluate import check_array_size
from hlc.passes.frontend.instantiate import Builder
from hlc.passes.frontend.resolve import (ConstRef, EnumValue, IterRef, NodeRef, TimeRef, absent,
                                         resolve)
from hlc.passes.frontend.scope import (Disabled, Instance, InstanceArray, Node, Scope, Variable,
                                       scalar_names)

# Built-in functions: name -> (min args, max args); element-wise ones map over arrays.
ELEMENTWISE = {n: (1, 1) for n in (
    "abs", "sign", "sqrt", "exp", "log", "log10", "sin", "cos", "tan", "asin", "acos", "atan",
    "sinh", "cosh", "tanh", "floor", "ceil", "integer")}
ELEMENTWISE.update({"atan2": (2, 2), "mod": (2, 2), "rem": (2, 2), "div": (2, 2)})
OPERATORS = {"der": (1, 1), "pre": (1, 1), "edge": (1, 1), "change": (1, 1), "noEvent": (1, 1),
             "smooth": (2, 2), "initial": (0, 0), "terminal": (0, 0), "sample": (2, 2),
             "homotopy": (2, 2), "min": (1, 2), "max": (1, 2), "sum": (1, 1),
             "product": (1, 1), "size": (1, 2), "fill": (2, 9), "zeros": (1, 8), "ones": (1, 8),
             "ndims": (1, 1), "interpolate": (2, 3)}
EQUATION_CALLS = {"assert": (2, 3), "terminate": (1, 1), "reinit": (2, 2)}


@dataclass(frozen=True, slots=True)
class Connection:
    """One connect() with both sides resolved; `outside` marks the model's own connectors."""

    a: NodeRef
    a_outside: bool
    b: NodeRef
    b_outside: bool
    instance: str
    span: Span


class Flattener:
    """Flattens the equations of every instance of one tree."""

    def __init__(self, builder: Builder):
        self.builder = builder
        self.evaluate = builder.evaluate
        self.connections: list[Connection] = []
        self.functions: set[str] = set()
        self.kinds: dict[str, Variable] = {}  # flat scalar name -> its declaration

    # ---- equations --------------------------------------------------------------------------
    def instance_equations(self, inst: Instance, initial: bool) -> list[FlatEquation]:
        out: list[FlatEquation] = []
        for eq, owner in class_equations(inst.cls, initial):
            self.equation(eq, Scope(inst, owner), Origin(inst.path, "equation"), out, initial)
        return out

    def equation(self, eq: ast.Equation, scope: Scope, origin: Origin, out: list[FlatEquation],
                 initial: bool = False, in_when: bool = False) -> None:
        if isinstance(eq, ast.EqSimple):
            lhs, rhs = self.expr(eq.lhs, scope), self.expr(eq.rhs, scope)
            for left, right in _pairs(lhs, rhs, eq.span):
                out.append(FEquation(left, right, origin, eq.span))
        elif isinstance(eq, ast.EqConnect):
            if in_when or initial:
                raise error("E316", "connect() is not allowed inside when or initial equations",
                            eq.span)
            self.connect(eq, scope)
        elif isinstance(eq, ast.EqFor):
            for inner in self._unroll(eq.iterators, scope, eq.span):
                for body_eq in eq.body:
                    self.equation(body_eq, inner, origin, out, initial, in_when)
        elif isinstance(eq, ast.EqIf):
            self._if(eq, scope, origin, out, initial, in_when)
        elif isinstance(eq, ast.EqWhen):
            if in_when:
                raise error("E316", "when-equations cannot be nested", eq.span)
            branches = []
            for cond, body in eq.branches:
                inner: list[FlatEquation] = []
                for body_eq in body:
                    self.equation(body_eq, scope, origin, inner, initial, True)
                branches.append((self.expr(cond, scope), tuple(inner)))
            out.append(FWhen(tuple(branches), origin, eq.span))
        elif isinstance(eq, ast.EqCall):
            out.append(FCall(self._equation_call(eq.call, scope, in_when), origin, eq.span))

    def _if(self, eq: ast.EqIf, scope: Scope, origin: Origin, out: list[FlatEquation],
            initial: bool, in_when: bool) -> None:
        if all(self.is_parameter_expr(c, scope) for c, _ in eq.branches):
            chosen = eq.else_
            for cond, body in eq.branches:
                if self.builder.condition(cond, scope):
                    chosen = body
                    break
            for body_eq in chosen:
                self.equation(body_eq, scope, origin, out, initial, in_when)
            return
        branches = []
        for cond, body in eq.branches:
            inner: list[FlatEquation] = []
            for body_eq in body:
                if isinstance(body_eq, ast.EqConnect):
                    raise error("E304", "connect() inside an if-equation needs a parameter "
                                "condition", body_eq.span)
                self.equation(body_eq, scope, origin, inner, initial, in_when)
            branches.append((self.expr(cond, scope), tuple(inner)))
        else_: list[FlatEquation] = []
        for body_eq in eq.else_:
            self.equation(body_eq, scope, origin, else_, initial, in_when)
        out.append(FIf(tuple(branches), tuple(else_), origin, eq.span))

    def _unroll(self, iterators: tuple[tuple[str, Expr | None], ...], scope: Scope,
                span: Span) -> Iterator[Scope]:
        if not iterators:
            yield scope
            return
        (name, rng), rest = iterators[0], iterators[1:]
        if rng is None:
            raise error("E309", f"`for {name}` needs an explicit range (`for {name} in 1:n`)",
                        span)
        values = self.evaluate(rng, scope)
        if not isinstance(values, tuple):
            raise error("E309", "a for-range must be a range or an array", getattr(rng, "span",
                                                                                    span))
        for v in values:
            if isinstance(v, float) and v.is_integer():
                v = int(v)
            yield from self._unroll(rest, scope.with_iterator(name, v), span)

    def _equation_call(self, call: Call, scope: Scope, in_when: bool) -> Call:
        arity = EQUATION_CALLS.get(call.func)
        if arity is None:
            raise error("E316", f"`{call.func}(...)` cannot stand alone as an equation", call.span,
                        help="only assert(), terminate() and reinit() can")
        _check_arity(call, arity)
        if call.func == "reinit" and not in_when:
            raise error("E316", "reinit() is only allowed inside a when-equation", call.span)
        args = tuple(self.expr(a, scope) for a in call.args)
        if call.func == "reinit" and (not isinstance(args[0], Var) or self.kinds.get(
                args[0].name) is None or self.kinds[args[0].name].variability != "continuous"):
            raise error("E316", "the first argument of reinit() must be a continuous state "
                        "variable", getattr(call.args[0], "span", call.span))
        named = tuple((n, self.expr(v, scope)) for n, v in call.named)
        return Call(call.func, args, named, call.span)

    def is_parameter_expr(self, e: Expr, scope: Scope) -> bool:
        """Whether `e` depends only on parameters, constants and iterators."""
        for ref in _refs(e):
            r = resolve(ref, scope, self.evaluate)
            if isinstance(r, TimeRef):
                return False
            if isinstance(r, NodeRef):
                if not isinstance(r.node, Variable) or r.node.variability not in (
                        "parameter", "constant"):
                    return False
        return not any(isinstance(c, Call) and c.func in ("initial", "terminal", "sample", "pre",
                                                         "edge", "change") for c in _calls(e))

    # ---- connections ------------------------------------------------------------------------
    def connect(self, eq: ast.EqConnect, scope: Scope) -> None:
        sides = []
        for ref in (eq.a, eq.b):
            r = resolve(ref, scope, self.evaluate)
            if not isinstance(r, NodeRef) or not _is_connector(r.node):
                if isinstance(r, NodeRef) and isinstance(r.node, Disabled):
                    return  # a connection to an absent conditional component is removed
                raise error("E302", f"`{ref.dotted}` is not a connector", ref.span,
                            help="connect() joins connectors (or arrays of connectors)")
            first = scope.instance.member(ref.parts[0].name) if scope.instance else None
            sides.append((r, bool(first is not None and _is_connector(first))))
        assert scope.instance is not None
        (a, a_out), (b, b_out) = sides
        self.connections.append(Connection(a, a_out, b, b_out, scope.instance.path, eq.span))

    # ---- expressions ------------------------------------------------------------------------
    def expr(self, e: Expr, scope: Scope) -> Expr:
        """Rewrite an expression in `scope` to flat form (scalar `Var`s, arrays as `Array`)."""
        if isinstance(e, (Num, Str, Bool)):
            return e
        if isinstance(e, Ref):
            return self._ref(e, scope)
        if isinstance(e, Unary):
            return _map1(lambda x: Unary(e.op, x, e.span), self.expr(e.operand, scope))
        if isinstance(e, Binary):
            return self._binary(e, self.expr(e.left, scope), self.expr(e.right, scope))
        if isinstance(e, IfExpr):
            branches = tuple((self.expr(c, scope), self.expr(v, scope)) for c, v in e.branches)
            return _if_map(branches, self.expr(e.else_, scope), e.span)
        if isinstance(e, Array):
            return _rectangular(Array(tuple(self.expr(x, scope) for x in e.items), e.span))
        if isinstance(e, Matrix):
            return _concatenate([[self.expr(x, scope) for x in row] for row in e.rows], e.span)
        if isinstance(e, (Range, Comprehension)):
            if isinstance(e, Range):
                return literal(self.evaluate(e, scope), e.span)
            return Array(tuple(self.expr(e.body, s) for s in self._unroll(e.iterators, scope,
                                                                          e.span)), e.span)
        if isinstance(e, Call):
            return self._call(e, scope)
        if isinstance(e, Colon):
            raise error("E306", "`:` is only allowed as a subscript", e.span)
        raise error("E310", "unsupported expression", getattr(e, "span", None))

    def _ref(self, e: Ref, scope: Scope) -> Expr:
        r = resolve(e, scope, self.evaluate)
        if isinstance(r, IterRef):
            return Num(r.value, e.span)
        if isinstance(r, TimeRef):
            return Time(e.span)
        if isinstance(r, ConstRef):
            return literal(r.value, e.span)
        node = r.node
        if isinstance(node, Variable):
            if node.variability == "constant":
                value = self.builder.value_of(node, e.span)
                from hlc.passes.frontend.evaluate import _select
                return literal(_select(value, r.select), e.span)
            return _var_array(node.path, r.select, e.span)
        if isinstance(node, Disabled):
            raise absent(node, e)
        raise error("E310", f"`{e.dotted}` is a component, not a value", e.span,
                    help="refer to one of its variables, e.g. `" + e.dotted + ".phi`"
                    if getattr(node, "is_connector", False) else None)

    def _binary(self, e: Binary, a: Expr, b: Expr) -> Expr:
        if not isinstance(a, Array) and not isinstance(b, Array):
            return Binary(e.op, a, b, e.span)
        if e.op == "*" and isinstance(a, Array) and isinstance(b, Array):
            return _product(a, b, e.span)
        if isinstance(a, Array) and isinstance(b, Array):
            if len(a.items) != len(b.items):
                raise error("E306", f"arrays of sizes {len(a.items)} and {len(b.items)} in "
                            f"`{e.op}`", e.span)
            return Array(tuple(self._binary(e, x, y) for x, y in zip(a.items, b.items)), e.span)
        if e.op in ("+", "-"):
            raise error("E306", f"`{e.op}` between an array and a scalar; use `.{e.op}`", e.span)
        if isinstance(a, Array):
            return Array(tuple(self._binary(e, x, b) for x in a.items), e.span)
        assert isinstance(b, Array)
        if e.op == "/":
            raise error("E306", "a scalar cannot be divided by an array", e.span)
        return Array(tuple(self._binary(e, a, y) for y in b.items), e.span)

    def _call(self, e: Call, scope: Scope) -> Expr:
        f = e.func
        if f in EQUATION_CALLS:
            raise error("E316", f"`{f}()` is an equation, not a value", e.span)
        if f in ELEMENTWISE:
            _check_arity(e, ELEMENTWISE[f])
            args = [self.expr(a, scope) for a in e.args]
            return _zip_map(lambda *xs: Call(f, tuple(xs), (), e.span), args, e.span)
        if f in OPERATORS:
            _check_arity(e, OPERATORS[f])
            return self._operator(e, scope)
        return self._user_call(e, scope)

    def _operator(self, e: Call, scope: Scope) -> Expr:
        f, span = e.func, e.span
        if f in ("size", "ndims"):
            return literal(self.evaluate(e, scope), span)
        if f in ("fill", "zeros", "ones"):
            dims = [self.evaluate(a, scope) for a in (e.args[1:] if f == "fill" else e.args)]
            check_array_size(dims, e)
            value = self.expr(e.args[0], scope) if f == "fill" else Num(0 if f == "zeros" else 1,
                                                                        span)
            for d in reversed(dims):
                value = Array(tuple(value for _ in range(int(d))), span)
            return value
        if f == "smooth":
            return Call(f, (literal(self.evaluate(e.args[0], scope), span),
                            self.expr(e.args[1], scope)), (), span)
        args = [self.expr(a, scope) for a in e.args]
        if f in ("sum", "product") or (f in ("min", "max") and len(args) == 1):
            items = _leaves(args[0])
            if not items:
                return Num(0 if f == "sum" else 1, span)
            acc = items[0]
            for x in items[1:]:
                acc = Binary("+" if f == "sum" else "*", acc, x, span) if f in ("sum", "product") \
                    else Call(f, (acc, x), (), span)
            return acc
        if f == "homotopy":
            return args[0]
        if f == "der":
            if isinstance(args[0], Time):
                return Num(1, span)
            self._check_der(args[0], span)
        if f in ("pre", "edge", "change"):
            leaves = _leaves(args[0])
            if not all(isinstance(x, Var) for x in leaves):
                raise error("E316", f"the argument of {f}() must be a variable", span)
            if f == "edge" and any(self.kinds[x.name].type != "Boolean" for x in leaves
                                   if x.name in self.kinds):
                raise error("E316", "edge() needs a Boolean variable", span)
        if f == "interpolate":
            return Call(f, tuple(args), (), span)
        return _zip_map(lambda *xs: Call(f, tuple(xs), (), span), args, span)

    def _check_der(self, arg: Expr, span: Span) -> None:
        names = [v.name for v in _vars(arg)]
        kinds = [self.kinds[n] for n in names if n in self.kinds]
        if not any(k.variability in ("continuous", "discrete") for k in kinds):
            what = f"parameter `{names[0]}`" if names else "a constant expression"
            raise error("E305", f"der() of {what}: its derivative is zero by definition", span,
                        help="der() applies to time-varying Real variables")
        bad = [k for k in kinds if k.type != "Real" and k.variability != "parameter"]
        if bad:
            raise error("E305", f"der() of {bad[0].type} `{bad[0].path}`", span)

    def _user_call(self, e: Call, scope: Scope) -> Expr:
        name = ast.Name(tuple(e.func.split(".")), e.span)
        found = scope.lexical.lookup_first(name.parts[0])
        if found is None or not isinstance(found, ClassNode):
            raise error("E311", f"unknown function `{e.func}`", e.span)
        cls = scope.lexical.lookup_class(name)
        if cls.kind != "function":
            raise error("E311", f"`{cls.qualname}` is a {cls.kind}, not a function", e.span)
        inputs = [c.name for c in (el.element for el in cls.table().values())
                  if isinstance(c, ast.Component) and c.prefixes.causality == "input"]
        unknown = [n for n, _ in e.named if n not in inputs]
        if len(e.args) > len(inputs) or unknown:
            what = f"no input `{unknown[0]}`" if unknown else \
                f"{len(inputs)} input(s), {len(e.args)} given"
            raise error("E312", f"function `{cls.qualname}` takes {what}", e.span,
                        help="inputs: " + (", ".join(inputs) or "none"))
        self.functions.add(cls.qualname)
        args = tuple(self.expr(a, scope) for a in e.args)
        named = tuple((n, self.expr(v, scope)) for n, v in e.named)
        return Call(cls.qualname, args, named, e.span)


# ---- helpers --------------------------------------------------------------------------------

def class_equations(cls: ClassNode, initial: bool) -> list[tuple[ast.Equation, ClassNode]]:
    """The equations of a class, inherited ones first, each with the class that wrote it."""
    cached = cls.equations_cache.get(initial)
    if cached is None:
        cached = []
        for base, _ in cls.bases():
            cached += class_equations(base, initial)
        if cls.defn is not None:
            own = cls.defn.initial_equations if initial else cls.defn.equations
            cached += [(eq, cls) for eq in own]
        cls.equations_cache[initial] = cached
    return cached


def literal(value: Any, span: Span) -> Expr:
    """A compile-time value as a flat expression."""
    if isinstance(value, bool):
        return Bool(value, span)
    if isinstance(value, (int, float)):
        return Num(value, span)
    if isinstance(value, str):
        return Str(value, span)
    if isinstance(value, EnumValue):
        return Num(value.index, span)
    if isinstance(value, tuple):
        return Array(tuple(literal(v, span) for v in value), span)
    raise error("E310", f"unsupported value `{value}`", span)


def _var_array(path: str, select: tuple[int | tuple[int, ...], ...], span: Span) -> Expr:
    if not select:
        return Var(path, span)
    def build(prefix: tuple[int, ...], rest: tuple[int | tuple[int, ...], ...]) -> Expr:
        if not rest:
            return Var(f"{path}[{','.join(map(str, prefix))}]", span)
        first = rest[0]
        if isinstance(first, int):
            return build(prefix + (first,), rest[1:])
        return Array(tuple(build(prefix + (i,), rest[1:]) for i in first), span)
    return build((), select)


def _pairs(lhs: Expr, rhs: Expr, span: Span) -> Iterator[tuple[Expr, Expr]]:
    if isinstance(lhs, Array) or isinstance(rhs, Array):
        if not (isinstance(lhs, Array) and isinstance(rhs, Array)):
            raise error("E306", "an equation between an array and a scalar", span)
        if len(lhs.items) != len(rhs.items):
            raise error("E306", f"an equation between arrays of sizes {len(lhs.items)} and "
                        f"{len(rhs.items)}", span)
        for a, b in zip(lhs.items, rhs.items):
            yield from _pairs(a, b, span)
    else:
        yield lhs, rhs


def _map1(fn: Any, x: Expr) -> Expr:
    if isinstance(x, Array):
        return Array(tuple(_map1(fn, i) for i in x.items), x.span)
    return fn(x)


def _zip_map(fn: Any, args: list[Expr], span: Span) -> Expr:
    arrays = [a for a in args if isinstance(a, Array)]
    if not arrays:
        return fn(*args)
    n = len(arrays[0].items)
    if any(len(a.items) != n for a in arrays):
        raise error("E306", "array arguments of different sizes", span)
    return Array(tuple(_zip_map(fn, [a.items[k] if isinstance(a, Array) else a for a in args],
                                span) for k in range(n)), span)


def _if_map(branches: tuple[tuple[Expr, Expr], ...], else_: Expr, span: Span) -> Expr:
    values = [v for _, v in branches] + [else_]
    if not any(isinstance(v, Array) for v in values):
        return IfExpr(branches, else_, span)
    if not all(isinstance(v, Array) and len(v.items) == len(values[0].items) for v in values):
        raise error("E306", "the branches of an if-expression have different sizes", span)
    n = len(values[0].items)  # type: ignore[union-attr]
    return Array(tuple(_if_map(tuple((c, v.items[k]) for c, v in branches),  # type: ignore
                               else_.items[k], span) for k in range(n)), span)  # type: ignore


def _product(a: Array, b: Array, span: Span) -> Expr:
    """Modelica `*` on arrays: vector.vector, matrix.vector, vector.matrix, matrix.matrix."""
    a_mat = bool(a.items) and isinstance(a.items[0], Array)
    b_mat = bool(b.items) and isinstance(b.items[0], Array)
    def dot(x: tuple[Expr, ...], y: tuple[Expr, ...]) -> Expr:
        if len(x) != len(y):
            raise error("E306", f"sizes {len(x)} and {len(y)} do not match in a product", span)
        if not x:
            return Num(0, span)
        acc: Expr = Binary("*", x[0], y[0], span)
        for p, q in zip(x[1:], y[1:]):
            acc = Binary("+", acc, Binary("*", p, q, span), span)
        return acc
    def cols(m: Array) -> list[tuple[Expr, ...]]:
        rows = [r.items for r in m.items]  # type: ignore[union-attr]
        return [tuple(r[j] for r in rows) for j in range(len(rows[0]))]
    if not a_mat and not b_mat:
        return dot(a.items, b.items)
    if a_mat and not b_mat:
        return Array(tuple(dot(r.items, b.items) for r in a.items), span)  # type: ignore
    if not a_mat and b_mat:
        return Array(tuple(dot(a.items, c) for c in cols(b)), span)
    return Array(tuple(Array(tuple(dot(r.items, c) for c in cols(b)), span)  # type: ignore
                       for r in a.items), span)


def _concatenate(rows: list[list[Expr]], span) -> Array:
    """``[a, b; c, d]`` by Modelica's rules: a scalar is a 1 x 1 block, a vector an n x 1
    column, a matrix itself; the blocks of a row are joined side by side, the rows stacked."""
    out: list[Array] = []
    for row in rows:
        blocks = []
        for x in row:
            shape = _shape(x)
            if len(shape) > 2:
                raise error("E306", "matrix concatenation of arrays with more than 2 "
                            "dimensions", span)
            if not shape:
                blocks.append([[x]])
            elif len(shape) == 1:
                blocks.append([[v] for v in x.items])
            else:
                blocks.append([list(r.items) for r in x.items])
        heights = {len(b) for b in blocks}
        if len(heights) > 1:
            raise error("E306", "matrix row: the blocks have different numbers of rows "
                        f"({', '.join(str(len(b)) for b in blocks)})", span)
        for i in range(heights.pop()):
            out.append(Array(tuple(v for b in blocks for v in b[i]), span))
    return _rectangular(Array(tuple(out), span))


def _rectangular(a: Array) -> Array:
    """Array constructors must be rectangular: {1, {2, 3}} and [1, 2; 3] are errors (E306)."""
    shapes = {_shape(x) for x in a.items}
    if len(shapes) > 1:
        raise error("E306", "the elements of this array have different sizes", a.span)
    return a


def _shape(e: Expr) -> tuple[int, ...]:
    dims = []
    while isinstance(e, Array):
        dims.append(len(e.items))
        if not e.items:
            break
        e = e.items[0]
    return tuple(dims)


def _leaves(e: Expr) -> list[Expr]:
    if isinstance(e, Array):
        return [x for i in e.items for x in _leaves(i)]
    return [e]


def _children(x: Any) -> tuple[Any, ...]:
    t = type(x)
    if t is Binary:
        return (x.left, x.right)
    if t is Unary:
        return (x.operand,)
    if t is Call:
        return x.args + tuple(v for _, v in x.named) if x.named else x.args
    if t is Array:
        return x.items
    if t is IfExpr:
        return tuple(v for b in x.branches for v in b) + (x.else_,)
    if t is Matrix:
        return tuple(v for row in x.rows for v in row)
    if t is Range:
        return (x.start, x.stop) + ((x.step,) if x.step is not None else ())
    if t is Ref:
        return tuple(s for p in x.parts for s in p.subs)
    if t is Comprehension:
        return (x.body,) + tuple(r for _, r in x.iterators if r is not None)
    return ()


def _walk(e: Any) -> Iterator[Any]:
    """Every node of an expression, without recursion."""
    stack = [e]
    while stack:
        x = stack.pop()
        yield x
        stack.extend(_children(x))


def _refs(e: Expr) -> list[Ref]:
    return [x for x in _walk(e) if isinstance(x, Ref)]


def _calls(e: Expr) -> list[Call]:
    return [x for x in _walk(e) if isinstance(x, Call)]


def _vars(e: Expr) -> list[Var]:
    """The `Var`s of a flat expression, left to right."""
    out: list[Var] = []
    stack = [e]
    while stack:
        x = stack.pop()
        t = type(x)
        if t is Var:
            out.append(x)
        elif t is Binary:
            stack.append(x.right)
            stack.append(x.left)
        elif t not in (Num, Bool, Str, Time):
            stack.extend(reversed(_children(x)))
    return out


def _check_arity(call: Call, arity: tuple[int, int]) -> None:
    lo, hi = arity
    n = len(call.args)
    if call.named and call.func not in ("assert",):
        raise error("E312", f"`{call.func}()` takes no named arguments", call.span)
    if not lo <= n <= hi:
        want = str(lo) if lo == hi else f"{lo} to {hi}"
        raise error("E312", f"`{call.func}()` takes {want} argument(s), {n} given", call.span)


def _is_connector(node: Node) -> bool:
    return isinstance(node, (Instance, InstanceArray, Variable)) and node.is_connector


vars_in = _vars
walk = _walk
