"""Compile-time evaluation of parameter expressions (array sizes, if/for conditions, attributes).

Values are Python scalars (int, float, bool, str), tuples for arrays, and `EnumValue`s.  Every
parameter read here is reported to the builder as *structural*: its value has shaped the model,
so it cannot be changed at run time.
"""

from __future__ import annotations

import math
import operator
from typing import TYPE_CHECKING, Any, Callable

from hlc.diagnostics import Span, error
from hlc.ir.expr import (Array, Binary, Bool, Call, Colon, Comprehension, Expr, IfExpr, Matrix,
                         Num, Range, Ref, Str, Unary)
from hlc.passes.frontend.resolve import (ConstRef, EnumValue, IterRef, NodeRef, TimeRef, absent,
                                         resolve)
from hlc.passes.frontend.scope import Instance, InstanceArray, Scope, Variable

if TYPE_CHECKING:
    from hlc.passes.frontend.instantiate import Builder

_ARITH: dict[str, Callable[[Any, Any], Any]] = {
    "+": operator.add, "-": operator.sub, "*": operator.mul, "/": operator.truediv,
    ".+": operator.add, ".-": operator.sub, ".*": operator.mul, "./": operator.truediv,
    "^": operator.pow, ".^": operator.pow,
}
_REL: dict[str, Callable[[Any, Any], bool]] = {
    "<": operator.lt, "<=": operator.le, ">": operator.gt, ">=": operator.ge,
    "==": operator.eq, "<>": operator.ne,
}
_MATH1: dict[str, Callable[[float], float]] = {
    "sqrt": math.sqrt, "exp": math.exp, "log": math.log, "log10": math.log10, "sin": math.sin,
    "cos": math.cos, "tan": math.tan, "asin": math.asin, "acos": math.acos, "atan": math.atan,
    "sinh": math.sinh, "cosh": math.cosh, "tanh": math.tanh, "abs": abs,
}


class Evaluator:
    """Evaluates expressions to values in a scope; `builder` supplies parameter values."""

    def __init__(self, builder: "Builder"):
        self.builder = builder

    def __call__(self, expr: Expr, scope: Scope) -> Any:
        try:
            return self._eval(expr, scope)
        except (ZeroDivisionError, OverflowError, ValueError) as exc:
            raise error("E304", f"cannot evaluate this expression: {exc}", _span(expr)) from None

    def _eval(self, e: Expr, scope: Scope) -> Any:
        if isinstance(e, (Num, Str, Bool)):
            return e.value
        if isinstance(e, Ref):
            return self._ref(e, scope)
        if isinstance(e, Unary):
            v = self._eval(e.operand, scope)
            if e.op == "not":
                return _map1(lambda x: not _bool(x, e), v)
            return _map1(operator.neg if e.op == "-" else operator.pos, v)
        if isinstance(e, Binary):
            return self._binary(e, scope)
        if isinstance(e, IfExpr):
            for cond, value in e.branches:
                if _bool(self._eval(cond, scope), cond):
                    return self._eval(value, scope)
            return self._eval(e.else_, scope)
        if isinstance(e, Array):
            return tuple(self._eval(x, scope) for x in e.items)
        if isinstance(e, Matrix):
            rows = [tuple(self._eval(x, scope) for x in row) for row in e.rows]
            return _concat_rows(rows, e)
        if isinstance(e, Range):
            return self._range(e, scope)
        if isinstance(e, Comprehension):
            return tuple(self._comprehension(e, scope))
        if isinstance(e, Call):
            return self._call(e, scope)
        if isinstance(e, Colon):
            raise error("E304", "`:` is only allowed as a subscript or dimension", e.span)
        raise error("E304", "this expression cannot be evaluated at compile time", _span(e))

    def _ref(self, e: Ref, scope: Scope) -> Any:
        r = resolve(e, scope, self)
        if isinstance(r, IterRef):
            return r.value
        if isinstance(r, ConstRef):
            return r.value
        if isinstance(r, TimeRef):
            raise error("E304", "`time` is not known at compile time", e.span)
        assert isinstance(r, NodeRef)
        node = r.node
        if isinstance(node, Variable):
            if node.variability not in ("parameter", "constant"):
                raise error("E304", f"`{node.path}` is a {node.variability} variable; only "
                            "parameters and constants are known at compile time", e.span)
            value = self.builder.value_of(node, e.span)
            return _select(value, r.select)
        if isinstance(node, (Instance, InstanceArray)):
            raise error("E310", f"`{e.dotted}` is a component, not a value", e.span)
        raise absent(node, e)

    def _binary(self, e: Binary, scope: Scope) -> Any:
        if e.op in ("and", "or"):
            left = _bool(self._eval(e.left, scope), e.left)
            if (e.op == "and" and not left) or (e.op == "or" and left):
                return left
            return _bool(self._eval(e.right, scope), e.right)
        a, b = self._eval(e.left, scope), self._eval(e.right, scope)
        if e.op in _REL:
            if isinstance(a, EnumValue) and isinstance(b, EnumValue):
                a, b = a.index, b.index
            if isinstance(a, tuple) or isinstance(b, tuple) or \
                    isinstance(a, str) != isinstance(b, str) or \
                    isinstance(a, EnumValue) or isinstance(b, EnumValue):
                raise error("E310", f"`{e.op}` cannot compare `{_show(a)}` with `{_show(b)}`",
                            e.span)
            return _REL[e.op](a, b)
        fn = _ARITH[e.op]
        if e.op == "/" and not isinstance(b, tuple) and b == 0:
            raise error("E304", "division by zero", e.span)
        if e.op in ("^", ".^"):
            fn = _power
        if e.op == "*" and isinstance(a, tuple) and isinstance(b, tuple):
            if len(a) != len(b):
                raise error("E306", "vectors of different sizes in a product", e.span)
            return sum(x * y for x, y in zip(a, b))  # scalar product of vectors
        return _map2(fn, a, b, e)

    def _range(self, e: Range, scope: Scope) -> tuple[int | float, ...]:
        start = self._eval(e.start, scope)
        step = self._eval(e.step, scope) if e.step is not None else 1
        stop = self._eval(e.stop, scope)
        if not all(isinstance(x, (int, float)) and not isinstance(x, bool)
                   for x in (start, step, stop)):
            raise error("E309", "a range needs numeric bounds", e.span)
        if step == 0:
            raise error("E309", "a range step cannot be zero", e.span)
        n = math.floor((stop - start) / step + 1e-12) + 1
        if n > 10_000_000:
            raise error("E309", f"range of {n} elements is too large", e.span)
        return tuple(start + k * step for k in range(max(0, n)))

    def _comprehension(self, e: Comprehension, scope: Scope) -> list[Any]:
        (name, rng), *rest = e.iterators
        if rest:
            raise error("E109", "comprehensions over several iterators are not supported", e.span)
        if rng is None:
            raise error("E309", "the iterator needs an explicit range (`for i in 1:n`)", e.span)
        values = self._eval(rng, scope)
        return [self._eval(e.body, scope.with_iterator(name, v)) for v in values]

    def _call(self, e: Call, scope: Scope) -> Any:
        f = e.func
        args = e.args
        if f in ("noEvent", "smooth", "homotopy") and args:
            return self._eval(args[-1] if f == "smooth" else args[0], scope)
        if f in ("sum", "product", "min", "max") and len(args) == 1:
            vals = _flatten(self._eval(args[0], scope))
            if f == "sum":
                return sum(vals)
            if f == "product":
                return math.prod(vals)
            return (min if f == "min" else max)(vals)
        if f == "size" and args and isinstance(args[0], Ref):
            r = resolve(args[0], scope, self)
            if isinstance(r, NodeRef) and isinstance(r.node, InstanceArray):
                shape = tuple(len(s) if isinstance(s, tuple) else 1 for s in r.select) \
                    if r.select else r.node.dims  # size() of an array of components
                rest = [self._eval(a, scope) for a in args[1:]]
                return _size([_nested(shape)] + rest, e)
        vals = [self._eval(a, scope) for a in args]
        if f in _MATH1 and len(vals) == 1:
            return _map1(_MATH1[f], vals[0])
        if f in ("min", "max") and len(vals) == 2:
            return (min if f == "min" else max)(vals[0], vals[1])
        if f == "size":
            return _size(vals, e)
        if f in ("fill", "zeros", "ones"):
            value, dims = (vals[0], vals[1:]) if f == "fill" else (0 if f == "zeros" else 1, vals)
            check_array_size(dims, e)
            for d in reversed(dims):
                value = tuple(value for _ in range(int(d)))
            return value
        simple: dict[str, Callable[..., Any]] = {
            "sign": lambda x: (x > 0) - (x < 0), "floor": math.floor, "ceil": math.ceil,
            "integer": math.floor, "mod": lambda x, y: x - math.floor(x / y) * y,
            "rem": lambda x, y: x - int(x / y) * y, "div": lambda x, y: int(x / y),
            "atan2": math.atan2, "Integer": lambda x: x.index if isinstance(x, EnumValue) else x,
            "ndims": lambda x: _ndims(x),
        }
        if f in simple:
            try:
                return simple[f](*vals)
            except TypeError:
                raise error("E312", f"wrong arguments to `{f}()`", e.span) from None
        raise error("E304", f"`{f}()` cannot be evaluated at compile time", e.span)


MAX_ELEMENTS = 5_000_000  # an array expression beyond this is surely a mistake


def check_array_size(dims: list[Any], e: Call) -> None:
    """fill()/zeros()/ones() dimensions: non-negative Integers, at most MAX_ELEMENTS in all."""
    total = 1
    for d in dims:
        if isinstance(d, bool) or not isinstance(d, int) or d < 0:
            raise error("E312", f"`{e.func}()` needs non-negative Integer sizes", e.span)
        total *= d
        if total > MAX_ELEMENTS:
            raise error("E304", f"`{e.func}()` would build more than {MAX_ELEMENTS} elements",
                        e.span)


def _nested(shape: tuple[int, ...]) -> Any:
    """A placeholder array of the given shape (for size())."""
    value: Any = 0
    for d in reversed(shape):
        value = tuple(value for _ in range(d))
    return value


def _power(a: Any, b: Any) -> Any:
    """`^` without Python's unbounded integer powers (10^(10^9) must not hang the compiler)."""
    if isinstance(a, int) and isinstance(b, int) and not isinstance(a, bool):
        if b < 0 or (abs(a) > 1 and b * math.log10(abs(a)) > 300):
            return float(a) ** b  # OverflowError beyond double range: reported as E304
    return a ** b


def _show(v: Any) -> str:
    text = repr(v) if isinstance(v, str) else str(v)
    return text if len(text) <= 40 else text[:37] + "..."


def _span(e: Expr) -> Span:
    return getattr(e, "span", Span.generated("expression"))


def _bool(v: Any, e: Expr) -> bool:
    if not isinstance(v, bool):
        raise error("E310", f"a condition must be Boolean, got `{v}`", _span(e))
    return v


def _map1(fn: Callable[[Any], Any], v: Any) -> Any:
    return tuple(_map1(fn, x) for x in v) if isinstance(v, tuple) else fn(v)


def _map2(fn: Callable[[Any, Any], Any], a: Any, b: Any, e: Binary) -> Any:
    if isinstance(a, tuple) and isinstance(b, tuple):
        if len(a) != len(b):
            raise error("E306", "arrays of different sizes in an element-wise operation", e.span)
        return tuple(_map2(fn, x, y, e) for x, y in zip(a, b))
    if isinstance(a, tuple):
        return tuple(_map2(fn, x, b, e) for x in a)
    if isinstance(b, tuple):
        return tuple(_map2(fn, a, y, e) for y in b)
    if isinstance(a, (str, EnumValue)) or isinstance(b, (str, EnumValue)):
        if fn is operator.add and isinstance(a, str) and isinstance(b, str):
            return a + b
        raise error("E310", f"operator `{e.op}` cannot be applied to `{a}` and `{b}`", e.span)
    return fn(a, b)


def _flatten(v: Any) -> list[Any]:
    if isinstance(v, tuple):
        return [x for item in v for x in _flatten(item)]
    return [v]


def _ndims(v: Any) -> int:
    n = 0
    while isinstance(v, tuple):
        n += 1
        v = v[0] if v else None
    return n


def _shape(v: Any) -> tuple[int, ...]:
    dims = []
    while isinstance(v, tuple):
        dims.append(len(v))
        v = v[0] if v else None
    return tuple(dims)


def _size(vals: list[Any], e: Call) -> Any:
    shape = _shape(vals[0])
    if len(vals) == 1:
        return shape
    k = vals[1]
    if not isinstance(k, int) or not 1 <= k <= len(shape):
        raise error("E312", f"size(a, {k}): dimension out of range", e.span)
    return shape[k - 1]


def _concat_rows(rows: list[tuple[Any, ...]], e: Matrix) -> tuple[Any, ...]:
    """``[a, b; c, d]``: each row is a horizontal concatenation of blocks, the rows are stacked.

    A scalar is a 1 x 1 block, a vector an n x 1 column, a matrix itself (Modelica's
    concatenation rules), so ``[v1, v2]`` of two n-vectors is n x 2."""
    stacked: list[tuple[Any, ...]] = []
    for row in rows:
        blocks = [_block(x, e) for x in row]
        heights = {len(b) for b in blocks}
        if len(heights) > 1:
            raise error("E306", "matrix row: the blocks have different numbers of rows "
                        f"({', '.join(str(len(b)) for b in blocks)})", e.span)
        stacked.extend(tuple(v for b in blocks for v in b[i]) for i in range(heights.pop()))
    width = {len(r) for r in stacked}
    if len(width) > 1:
        raise error("E306", "matrix rows have different lengths", e.span)
    return tuple(stacked)


def _block(x: Any, e: Matrix) -> tuple[tuple[Any, ...], ...]:
    """A concatenation operand as a tuple of rows."""
    if not isinstance(x, tuple):
        return ((x,),)
    if all(not isinstance(v, tuple) for v in x):
        return tuple((v,) for v in x)  # a vector is a column
    if all(isinstance(v, tuple) and all(not isinstance(w, tuple) for w in v) for v in x):
        return x
    raise error("E306", "matrix concatenation of arrays with more than 2 dimensions", e.span)


def _select(value: Any, select: tuple[int | tuple[int, ...], ...]) -> Any:
    if not select:
        return value
    first, rest = select[0], select[1:]
    if isinstance(first, int):
        return _select(value[first - 1], rest)
    return tuple(_select(value[i - 1], rest) for i in first)
