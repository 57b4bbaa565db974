"""A fast printer of symengine expressions to C99.

Why not sympy's `ccode`: it costs about 1 ms per expression (toolchain.md §4) and needs sympy
objects.  This walks the symengine tree directly (about 2 µs per node) and knows the runtime's
storage: every symbol is looked up in a name -> C accessor table (``x[3]``, ``v[12]``, ``p[0]``,
``t``, ...), and the printer records which local arrays the printed text touched, so the
enclosing function declares exactly those (no unused-variable warnings under -Wall -Wextra).

Printing rules: numbers as exact double literals (shortest round-trip form), rationals as double
divisions (``1.0/3.0``), products with negative integer/rational powers as divisions, small
integer powers of a symbol as repeated multiplication (``x*x*x``), other powers with ``pow``
(``sqrt``/``exp`` where they apply), Piecewise as nested ``?:``, relationals and And/Or/Not as C
operators, Abs -> fabs, sign -> hlc_sign (hlc_rt.h), Min/Max -> fmin/fmax.  Parentheses come
from operator precedence, so the C text evaluates the expression in the order printed.  The
operands of a sum (positive terms first) or product are printed in a canonical order
(`_sorted_operands`), not symengine's.
"""

from __future__ import annotations

import re
from typing import Callable, Mapping

import symengine as se

from hlc.codegen.errors import CodegenError
from hlc.codegen.literals import c_double

# C operator precedence (higher binds tighter).
ATOM, UNARY, MUL, ADD, REL, EQ, AND, OR, COND = 100, 90, 80, 70, 60, 55, 40, 30, 10

MAX_INLINE_POWER = 4  # x**n with |n| <= this (x a symbol) is printed as repeated multiplication

_ONE_ARG = {
    "sin": "sin", "cos": "cos", "tan": "tan", "asin": "asin", "acos": "acos", "atan": "atan",
    "sinh": "sinh", "cosh": "cosh", "tanh": "tanh", "asinh": "asinh", "acosh": "acosh",
    "atanh": "atanh", "log": "log", "Abs": "fabs", "sign": "hlc_sign", "floor": "floor",
    "ceiling": "ceil", "exp": "exp", "erf": "erf", "erfc": "erfc", "gamma": "tgamma",
}
_RECIPROCAL = {"cot": "tan", "sec": "cos", "csc": "sin", "coth": "tanh", "sech": "cosh",
               "csch": "sinh"}
_RELATIONAL = {"Equality": ("==", EQ), "Unequality": ("!=", EQ), "LessThan": ("<=", REL),
               "StrictLessThan": ("<", REL), "GreaterThan": (">=", REL),
               "StrictGreaterThan": (">", REL)}
_CONSTANTS = {"Pi": 3.141592653589793, "Exp1": 2.718281828459045,
              "EulerGamma": 0.5772156649015329, "GoldenRatio": 1.618033988749895,
              "Catalan": 0.915965594177219}

Access = Mapping[str, tuple[str, str | None]]  # name -> (C text, local array it uses or None)


# the numbers that differ between instances of a component: array indices and temporaries
NUMBERED = re.compile(r"((?<=\[)\d+(?=\])|(?<=\bq)\d+\b)")
_NO_DIGITS = str.maketrans("", "", "0123456789")


def _sorted_operands(texts: list[str]) -> list[int]:
    """The order in which the operands of a sum or product are printed: by their text without
    array indices and temporary numbers, then by those numbers.  Not symengine's order, which
    follows the hashes of the names: so instances of one component print alike, differing
    only in those numbers (`reroll` makes loops of them), and a result does not depend on
    what its components are called.  (Their text without any digits decides at once when
    those all differ.)"""
    quick = [t.translate(_NO_DIGITS) for t in texts]
    if len(quick) == 2 and quick[0] != quick[1]:
        return [0, 1] if quick[0] < quick[1] else [1, 0]
    if len(set(quick)) == len(quick):
        return sorted(range(len(texts)), key=quick.__getitem__)

    def key(k: int) -> tuple[str, tuple[int, ...]]:
        pieces = NUMBERED.split(texts[k])
        return "\0".join(pieces[0::2]), tuple(map(int, pieces[1::2]))
    return sorted(range(len(texts)), key=key)


def _wrap(text_prec: tuple[str, int], above: int) -> str:
    """The text, parenthesized unless its precedence is strictly above `above`."""
    text, prec = text_prec
    return text if prec > above else f"({text})"


class CPrinter:
    """Print expressions against one accessor table.

    `access` maps symbol names to their C text; `overlay` (set by the caller per statement
    group) is consulted first and maps common-subexpression temporaries.  `used` collects the
    array names (``"v"``, ``"x"``, ...) that printed text refers to; callers clear it.
    """

    def __init__(self, access: Access):
        self.access = access
        self.overlay: Mapping[str, tuple[str, str | None]] = {}
        self.used: set[str] = set()
        self._handlers: dict[type, Callable[[object], tuple[str, int]]] = {}

    # ---------------------------------------------------------------- entry points
    def doprint(self, expr: se.Basic) -> str:
        """C text of `expr`."""
        return self._p(expr)[0]

    def symbol(self, name: str) -> str:
        """C text of a named quantity (records its use)."""
        acc = self.overlay.get(name) or self.access.get(name)
        if acc is None:
            raise CodegenError(f"expression refers to {name!r}, which has no storage")
        if acc[1]:
            self.used.add(acc[1])
        return acc[0]

    # ---------------------------------------------------------------- dispatch
    def _p(self, e) -> tuple[str, int]:
        h = self._handlers.get(type(e))
        if h is None:
            h = self._handler_for(type(e))
        return h(e)

    def _handler_for(self, cls: type) -> Callable[[object], tuple[str, int]]:
        for base in cls.__mro__:
            name = base.__name__
            if name in _ONE_ARG:
                h = self._fn1(_ONE_ARG[name])
            elif name in _RECIPROCAL:
                h = self._reciprocal(_RECIPROCAL[name])
            elif name in _RELATIONAL:
                h = self._relational(*_RELATIONAL[name])
            elif name in _CONSTANTS:
                value = c_double(_CONSTANTS[name])
                h = lambda e, value=value: (value, ATOM)  # noqa: E731
            else:
                h = getattr(self, "_print_" + name, None)
                if h is None:
                    continue
            self._handlers[cls] = h
            return h
        raise CodegenError(f"cannot print {cls.__name__} in C")

    # ---------------------------------------------------------------- atoms
    def _print_Symbol(self, e) -> tuple[str, int]:
        return self.symbol(e.name), ATOM

    def _print_Integer(self, e) -> tuple[str, int]:
        v = int(e)
        text = f"{v}.0" if abs(v) < 2**53 else c_double(float(v))
        return text, (UNARY if v < 0 else ATOM)

    def _print_Rational(self, e) -> tuple[str, int]:
        p, q = int(e.p), int(e.q)
        text = f"{self._int_double(p)}/{self._int_double(q)}"
        return text, MUL

    def _print_RealDouble(self, e) -> tuple[str, int]:
        v = float(e)
        text = c_double(v)
        return text, (UNARY if text.startswith(("-", "(")) else ATOM)

    def _print_Infinity(self, e) -> tuple[str, int]:
        return "HUGE_VAL", ATOM

    def _print_NegativeInfinity(self, e) -> tuple[str, int]:
        return "-HUGE_VAL", UNARY

    def _print_NaN(self, e) -> tuple[str, int]:
        return "NAN", ATOM

    def _print_BooleanTrue(self, e) -> tuple[str, int]:
        return "1", ATOM

    def _print_BooleanFalse(self, e) -> tuple[str, int]:
        return "0", ATOM

    @staticmethod
    def _int_double(v: int) -> str:
        return f"{v}.0" if abs(v) < 2**53 else c_double(float(v))

    # ---------------------------------------------------------------- arithmetic
    def _print_Add(self, e) -> tuple[str, int]:
        parts: list[str] = []
        terms = [self._term(a) for a in e.args]
        plus = [t for t in terms if not t[0]]  # positive summands first
        minus = [t for t in terms if t[0]]
        terms = [plus[k] for k in _sorted_operands([t[1] for t in plus])] + \
                [minus[k] for k in _sorted_operands([t[1] for t in minus])]
        for k, (neg, text, prec) in enumerate(terms):
            if neg:
                body = text if prec >= MUL else f"({text})"
                parts.append(("-" if k == 0 else " - ") + body)
            else:
                body = text if prec > ADD else f"({text})"
                parts.append(body if k == 0 else " + " + body)
        return "".join(parts), ADD

    def _term(self, e) -> tuple[bool, str, int]:
        """(negative, text of the magnitude, its precedence) of a summand."""
        if type(e).__name__ == "Mul":
            return self._mul(e)
        if e.is_Number and e.is_negative:
            text, prec = self._p(-e)
            return True, text, prec
        text, prec = self._p(e)
        return False, text, prec

    def _print_Mul(self, e) -> tuple[str, int]:
        neg, text, prec = self._mul(e)
        return ("-" + text, MUL) if neg else (text, prec)

    def _mul(self, e) -> tuple[bool, str, int]:
        """A product as (negative, magnitude text, MUL): numerator factors, then one division
        by the factors with negative integer/rational exponents."""
        neg = False
        num: list[str] = []
        den: list[str] = []
        for a in e.args:
            if a.is_Number:
                if a.is_negative:
                    neg = not neg
                    a = -a
                if isinstance(a, se.Integer):
                    if int(a) != 1:
                        num.append(self._int_double(int(a)))
                elif isinstance(a, se.Rational):
                    p, q = int(a.p), int(a.q)
                    if p != 1:
                        num.append(self._int_double(p))
                    den.append(self._int_double(q))
                else:
                    num.append(self._p(a)[0])
                continue
            if type(a).__name__ == "Pow":
                base, ex = a.args
                if isinstance(ex, se.Rational) and ex.is_negative:
                    den.append(_wrap(self._pow(base, -ex), MUL))
                    continue
            text, prec = self._p(a)
            num.append(text if prec >= MUL and not text.startswith("-") else f"({text})")
        if len(num) > 1:
            num = [num[k] for k in _sorted_operands(num)]
        if len(den) > 1:
            den = [den[k] for k in _sorted_operands(den)]
        text = "*".join(num) if num else "1.0"
        if den:
            text += "/" + (den[0] if len(den) == 1 else "(" + "*".join(den) + ")")
        return neg, text, MUL

    def _print_Pow(self, e) -> tuple[str, int]:
        base, ex = e.args
        if isinstance(ex, se.Rational) and ex.is_negative:
            return "1.0/" + _wrap(self._pow(base, -ex), MUL), MUL
        return self._pow(base, ex)

    def _pow(self, base, ex) -> tuple[str, int]:
        """base**ex for an exponent that is not a negative integer or rational."""
        if type(base).__name__ == "Exp1":
            return f"exp({self.doprint(ex)})", ATOM
        if isinstance(ex, se.Integer):
            n = int(ex)
            if n == 0:
                return "1.0", ATOM
            if n == 1:
                return self._p(base)
            if n <= MAX_INLINE_POWER and isinstance(base, se.Symbol):
                b = self._p(base)[0]
                return "*".join([b] * n), MUL
            return f"pow({self.doprint(base)}, {self._int_double(n)})", ATOM
        if isinstance(ex, se.Rational) and int(ex.p) == 1 and int(ex.q) == 2:
            return f"sqrt({self.doprint(base)})", ATOM
        return f"pow({self.doprint(base)}, {self.doprint(ex)})", ATOM

    # ---------------------------------------------------------------- functions
    def _fn1(self, cname: str) -> Callable[[object], tuple[str, int]]:
        def h(e) -> tuple[str, int]:
            (arg,) = e.args
            return f"{cname}({self.doprint(arg)})", ATOM
        return h

    def _reciprocal(self, cname: str) -> Callable[[object], tuple[str, int]]:
        def h(e) -> tuple[str, int]:
            (arg,) = e.args
            return f"1.0/{cname}({self.doprint(arg)})", MUL
        return h

    def _print_atan2(self, e) -> tuple[str, int]:
        y, x = e.args
        return f"atan2({self.doprint(y)}, {self.doprint(x)})", ATOM

    def _minmax(self, cname: str, args) -> tuple[str, int]:
        texts = [self.doprint(a) for a in args]
        out = texts[-1]
        for t in reversed(texts[:-1]):
            out = f"{cname}({t}, {out})"
        return out, ATOM

    def _print_Max(self, e) -> tuple[str, int]:
        return self._minmax("fmax", e.args)

    def _print_Min(self, e) -> tuple[str, int]:
        return self._minmax("fmin", e.args)

    def _print_Piecewise(self, e) -> tuple[str, int]:
        args = e.args
        pairs = [(args[i], args[i + 1]) for i in range(0, len(args), 2)]
        if type(pairs[0][1]).__name__ == "BooleanTrue":
            return self._p(pairs[0][0])
        out: list[str] = []
        for val, cond in pairs:
            if type(cond).__name__ == "BooleanTrue":
                out.append(self.doprint(val))
                break
            out.append(f"{_wrap(self._p(cond), COND)} ? {self.doprint(val)} : ")
        else:
            out.append("NAN")  # no branch applies: the value is undefined
        return "(" + "".join(out) + ")", ATOM

    # ---------------------------------------------------------------- logic
    def _relational(self, op: str, prec: int) -> Callable[[object], tuple[str, int]]:
        def h(e) -> tuple[str, int]:
            lhs, rhs = e.args
            if op in ("==", "!="):  # `flag == True`: cse moved a condition into a temporary
                for a, b in ((lhs, rhs), (rhs, lhs)):
                    kind = type(b).__name__
                    if kind in ("BooleanTrue", "BooleanFalse"):
                        text = _wrap(self._p(a), UNARY - 1)
                        if (kind == "BooleanTrue") == (op == "=="):
                            return f"{text} != 0", EQ
                        return f"!{text}", UNARY
            return f"{_wrap(self._p(lhs), prec)} {op} {_wrap(self._p(rhs), prec)}", prec
        return h

    def _print_And(self, e) -> tuple[str, int]:
        return " && ".join(_wrap(self._p(a), AND) for a in e.args), AND

    def _print_Or(self, e) -> tuple[str, int]:
        return " || ".join(_wrap(self._p(a), OR) for a in e.args), OR

    def _print_Not(self, e) -> tuple[str, int]:
        (arg,) = e.args
        return "!" + _wrap(self._p(arg), UNARY - 1), UNARY

    def _print_Xor(self, e) -> tuple[str, int]:
        texts = [f"!{_wrap(self._p(a), UNARY - 1)}" for a in e.args]
        return " != ".join(texts), EQ
