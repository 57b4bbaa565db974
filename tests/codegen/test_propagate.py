"""Copy and constant propagation over plan blocks (hlc/codegen/propagate.py)."""

from __future__ import annotations

import symengine as se

from hlc.codegen.propagate import propagate_copies
from hlc.ir.plan import Assign, LinearSystem

x, y, a, b, s = se.symbols("x y a b s")


def _exprs(blocks):
    return [(blk.target, blk.expr) for blk in blocks]


def test_readers_get_the_value_of_copies_and_constants_until_reassignment():
    blocks = [Assign("a", x), Assign("d", se.Integer(0)), Assign("b", a + 1),
              Assign("e", se.Symbol("d") + b), Assign("a", 2 * x), Assign("c", a)]
    assert _exprs(propagate_copies(blocks)) == [
        ("a", x), ("d", 0), ("b", x + 1), ("e", b),  # 0 + b: now a copy of b itself
        ("a", 2 * x), ("c", a)]                       # the new a is no copy


def test_a_copy_whose_source_is_assigned_again_is_read_as_itself():
    blocks = [Assign("s", 2 * y), Assign("a", s), Assign("s", 3 * y), Assign("b", a + s)]
    assert _exprs(propagate_copies(blocks))[-1] == ("b", a + s)


def test_systems_read_the_values_and_a_torn_fallback_ends_the_copies_of_its_loop():
    whole = LinearSystem(("t", "a"), (se.Integer(1), x, x, se.Integer(1)), (b, y))
    torn = LinearSystem(("t",), (b,), (a,), mixed=True, fallback=whole)
    out = propagate_copies([Assign("b", y), Assign("a", x), torn, Assign("c", a)])
    assert out[2].matrix == (y,) and out[2].rhs == (x,) and out[2].fallback.rhs == (y, y)
    assert out[3] == Assign("c", a)  # the fallback may have written a
