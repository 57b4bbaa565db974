"""Alias elimination, DAE conversion and the small symbolic tools."""

from __future__ import annotations

import symengine as se

from helpers import ROOT, flatten_source
from hlc.driver import front_end
from hlc.passes.symbolic.calculus import (diff, linear_coefficients, linear_system, solve_linear,
                                          time_derivative)
from hlc.passes.symbolic.to_dae import to_dae


def test_aliases_of_first_keep_balance_and_choose_differentiated_representatives():
    art = front_end(ROOT / "examples" / "msl" / "First.hlm")
    dae = to_dae(art.flat)
    assert len(dae.equations) == len(dae.unknowns)
    aliases = {a.name: (a.target, a.negate) for a in dae.aliases}
    assert aliases["inertia2.flange_a.phi"] == ("inertia2.phi", False)
    assert aliases["spring.flange_a.tau"] == ("spring.tau", True)      # flange_a.tau = -tau
    assert aliases["damper.flange_b.phi"] == ("fixed.phi0", False)     # grounded: a parameter
    names = {v.name for v in dae.unknowns}
    assert {"inertia2.phi", "inertia2.w", "inertia3.w", "spring.phi_rel"} <= names
    assert all(a.name not in names for a in dae.aliases)


def test_fixed_start_of_an_alias_becomes_an_initial_equation(tmp_path):
    art = flatten_source(tmp_path, """
    model A
      Real x;
      Real y(start = 2, fixed = true);
    equation
      der(x) = -x;
      y = x;
    end A;
    """)
    dae = to_dae(art.flat)
    assert [v.name for v in dae.unknowns] == ["x"]
    assert [str(r.expr) for r in dae.initial_equations] == ["-2 + x"]


def test_string_parameters_are_metadata_not_dae_parameters(tmp_path):
    art = flatten_source(tmp_path, """
    model S
      parameter String kpd = "POB" "KPD record";
      parameter Real k = 2;
      Real x(start = 1, fixed = true);
    equation
      der(x) = -k*x;
    end S;
    """)
    dae = to_dae(art.flat)
    assert [p.name for p in dae.parameters] == ["k"]


def test_der_of_an_expression_uses_the_chain_rule(tmp_path):
    art = flatten_source(tmp_path, """
    model D
      parameter Real k = 3;
      Real x(start = 1, fixed = true);
      Real y;
    equation
      der(k * x * x) = -y;
      y = x;
    end D;
    """)
    [eq] = [str(r.expr) for r in to_dae(art.flat).equations]
    assert eq == "x + 2*k*x*der(x)"


def test_solve_and_linear_tools():
    x, y, J = se.symbols("x y J")
    assert solve_linear(J * x - y, x) == y / J
    assert solve_linear(x * x - y, x) is None
    assert linear_system([x + 2 * y - 1, 3 * x - y], [x, y]) == ([1, 2, 3, -1], [1, 0])
    assert linear_system([x * y - 1], [x, y]) is None
    assert str(diff(se.Abs(x), x)) == "Piecewise((1, 0 <= x), (-1, True))"
    assert time_derivative(x * y, lambda s: se.Symbol(f"der({s})")) == \
        se.Symbol("der(x)") * y + x * se.Symbol("der(y)")


def test_piecewise_coefficients_that_agree_make_an_equation_solvable():
    x, y = se.symbols("x y")
    c = se.Lt(y, 0)
    r = se.Piecewise((x - y, c), (x + y, se.true))  # d r / d x = Piecewise((1, c), (1, True))
    assert linear_coefficients(r, [x]) == {x: 1}
    sol = solve_linear(r, x)
    assert [sol.xreplace({y: v}) for v in (-2, 3)] == [-2, -3]
    assert linear_system([r], [x]) == ([1], [-r.xreplace({x: 0})])
    # coefficients that differ between the branches stay unsolvable by assignment
    assert solve_linear(se.Piecewise((x - y, c), (2 * x, se.true)), x) is None
