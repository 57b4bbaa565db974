"""The symengine -> C99 printer: a table of expressions and their exact C text."""

from __future__ import annotations

import re

import pytest
import symengine as se

from hlc.codegen.cprinter import CPrinter
from hlc.codegen.errors import CodegenError
from hlc.codegen.literals import c_double

x, y, z, t = se.symbols("x y z time")
ACCESS = {"x": ("x[0]", "x"), "y": ("v[1]", "v"), "z": ("p[0]", "p"), "time": ("t", "t")}

CASES = [
    (x, "x[0]"),
    (t * x, "t*x[0]"),
    (x + 2 * y, "2.0*v[1] + x[0]"),
    (-x, "-x[0]"),
    (x - 1, "x[0] - 1.0"),
    (1 - x, "1.0 - x[0]"),
    (x * (y + z), "(p[0] + v[1])*x[0]"),
    (-(x + y) * z, "-(v[1] + x[0])*p[0]"),
    # powers: small integer powers of a symbol multiply, others call pow/sqrt/exp
    (x**2, "x[0]*x[0]"),
    (x**3, "x[0]*x[0]*x[0]"),
    (x**4, "x[0]*x[0]*x[0]*x[0]"),
    (x**5, "pow(x[0], 5.0)"),
    (x**-2, "1.0/(x[0]*x[0])"),
    ((x + y)**2, "pow(v[1] + x[0], 2.0)"),
    ((x + y)**-3, "1.0/pow(v[1] + x[0], 3.0)"),
    (se.sqrt(x), "sqrt(x[0])"),
    (1 / se.sqrt(x), "1.0/sqrt(x[0])"),
    (x**se.Rational(3, 2), "pow(x[0], 3.0/2.0)"),
    (x**y, "pow(x[0], v[1])"),
    (2**x, "pow(2.0, x[0])"),
    (se.exp(x), "exp(x[0])"),
    # products with negative powers become one division; rationals are double divisions
    (x / 3, "x[0]/3.0"),
    (2 * x / (3 * y * z), "2.0*x[0]/(3.0*p[0]*v[1])"),
    (-2.5 * x * y**-2, "-2.5*x[0]/(v[1]*v[1])"),
    ((x + 1) / (y - 1), "(1.0 + x[0])/(v[1] - 1.0)"),
    (se.Rational(1, 3), "1.0/3.0"),
    (se.Rational(-1, 3), "-1.0/3.0"),
    # numbers: exact doubles
    (se.Integer(-3), "-3.0"),
    (se.RealDouble(0.1), "0.1"),
    (se.RealDouble(1e300) * x, "1e+300*x[0]"),
    (se.Integer(10)**40, "1e+40"),
    (se.pi * x, "3.141592653589793*x[0]"),
    (se.E, "2.718281828459045"),
    (se.oo, "HUGE_VAL"),
    # functions
    (se.sin(x) + se.cos(x) + se.tan(x), None),
    (se.atan2(y, x), "atan2(v[1], x[0])"),
    (se.Abs(x), "fabs(x[0])"),
    (se.sign(x), "hlc_sign(x[0])"),
    (se.floor(x), "floor(x[0])"),
    (se.ceiling(x), "ceil(x[0])"),
    (se.Max(x, y, 1), "fmax(1.0, fmax(x[0], v[1]))"),
    (se.Min(x, y), "fmin(x[0], v[1])"),
    (se.log(x), "log(x[0])"),
    (se.cot(x), "1.0/tan(x[0])"),
    (-se.sin(x), "-sin(x[0])"),
    (se.asin(x) + se.acos(x) + se.atan(x), None),
    (se.sinh(x) * se.cosh(x) * se.tanh(x), None),
    # logic
    (se.Piecewise((x, x > 0), (y, True)), "(0.0 < x[0] ? x[0] : v[1])"),
    (se.Piecewise((x, x > 0), (y, y < 0)), "(0.0 < x[0] ? x[0] : v[1] < 0.0 ? v[1] : NAN)"),
    (se.Piecewise((x, True)), "x[0]"),
    (se.Piecewise((1, se.And(x > 0, y <= 1)), (2, True)),
     "(0.0 < x[0] && v[1] <= 1.0 ? 1.0 : 2.0)"),
    (se.Piecewise((1, se.Or(x > 0, se.Not(y <= 1))), (2, True)),
     "(0.0 < x[0] || 1.0 < v[1] ? 1.0 : 2.0)"),
    (se.Piecewise((1, se.And(x > 0, se.Or(y < 1, z < 1))), (2, True)),
     "(0.0 < x[0] && (v[1] < 1.0 || p[0] < 1.0) ? 1.0 : 2.0)"),
    (se.Eq(x, y), "x[0] == v[1]"),
    (se.Ne(x, y), "x[0] != v[1]"),
    (se.Not(se.Eq(x, 1)), "1.0 != x[0]"),
]


@pytest.mark.parametrize("expr, text", CASES, ids=[str(c[0]) for c in CASES])
def test_prints(expr, text):
    out = CPrinter(ACCESS).doprint(expr)
    if text is not None:
        assert out == text
    else:  # function names map 1:1; the order of the terms is symengine's
        for name in ("sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh", "tanh"):
            if f"{name}(x)" in str(expr).replace(" ", ""):
                assert f"{name}(x[0])" in out


def test_records_the_arrays_it_uses():
    pr = CPrinter(ACCESS)
    pr.doprint(x + z * t)
    assert pr.used == {"x", "p", "t"}


def test_unknown_symbols_and_functions_are_errors():
    with pytest.raises(CodegenError, match="no storage"):
        CPrinter(ACCESS).doprint(x + se.Symbol("nope"))
    with pytest.raises(CodegenError, match="cannot print"):
        CPrinter(ACCESS).doprint(se.Function("f")(x))


def test_cse_boolean_temporaries_print_as_tests():
    repl, red = se.cse([se.Piecewise((x * y, x * y > 0), (se.sin(x * y), True)),
                        se.Piecewise((1, x * y > 0), (2, True))])
    acc = dict(ACCESS)
    for k, (sym, _) in enumerate(repl):
        acc[sym.name] = (f"q{k}", None)
    pr = CPrinter(acc)
    assert [pr.doprint(e) for e in red] == ["(q1 != 0 ? q0 : sin(q0))", "(q1 != 0 ? 1.0 : 2.0)"]


@pytest.mark.parametrize("value", [0.1, 1 / 3, 2.0**-1074, 1.7976931348623157e308, -0.0, 1e22,
                                   123456789.123456789, 5e-324])
def test_doubles_round_trip(value):
    text = c_double(value)
    assert float(text) == value and (str(value).startswith("-") == text.startswith("-"))
    assert "." in text or "e" in text


def test_instances_of_a_component_print_alike_whatever_their_names():
    """symengine orders the operands of each instance's sums and products by the hashes of its
    names; the printer by their shapes, then their indices: 40 instances, one text but for
    the indices (what reroll.py makes a loop of)."""
    texts = set()
    for i in range(40):
        a, b, c, d = se.symbols(f"s{i}.a s{i}.b s{i}.c s{i}.d")
        access = {f"s{i}.a": (f"x[{i}]", "x"), f"s{i}.b": (f"v[{2 * i}]", "v"),
                  f"s{i}.c": (f"p[{3 * i}]", "p"), f"s{i}.d": (f"v[{2 * i + 1}]", "v")}
        expr = a * b * c + c * se.tanh(a / d) - b / (c * d) + 3 * d - a * d
        texts.add(re.sub(r"\[\d+\]", "[]", CPrinter(access).doprint(expr)))
    assert len(texts) == 1
