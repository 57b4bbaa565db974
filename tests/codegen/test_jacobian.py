"""The generated forward-mode Jacobian against central differences of the generated rhs."""

from __future__ import annotations

import numpy as np
import pytest
import symengine as se

import handplans as plans
from hlc.api import _ffi
from hlc.codegen.context import CodegenOptions
from hlc.codegen.jacobian import (TangentSegment, color_columns, fit_segments, order_groups,
                                  segment_tangent)
from hlc.ir.plan import Assign
from hlc.ir.plan import SparsityPattern

pytestmark = pytest.mark.sundials

RHS = "int(*)(void *, double, const double *, double *)"
JAC = "int(*)(void *, double, const double *, const double *, double *)"


def jacobians(model, x0: np.ndarray, t: float = 0.3):
    """(generated J as dense n x n, central-difference J) at (t, x0)."""
    lib, m = model._lib, model._model
    n = m.n_states
    d = lib.hlc_data_new(m)
    try:
        assert _ffi.cast("int(*)(void *)", m.initialize)(d) == 0
        rhs, jac = _ffi.cast(RHS, m.rhs), _ffi.cast(JAC, m.jacobian)
        assert m.jacobian != _ffi.NULL

        def f(x):
            xb, fb = _ffi.new("double[]", list(x)), _ffi.new("double[]", n)
            assert rhs(d, t, xb, fb) == 0
            return np.array([fb[i] for i in range(n)])

        fd = np.zeros((n, n))
        for j in range(n):
            h = 1e-6 * max(1.0, abs(x0[j]))
            e = np.zeros(n)
            e[j] = h
            fd[:, j] = (f(x0 + e) - f(x0 - e)) / (2 * h)
        f0 = f(x0)
        sparse = m.linear_solver == 1
        size = m.jac_nnz if sparse else n * n
        buf = _ffi.new("double[]", size)
        assert jac(d, t, _ffi.new("double[]", list(x0)), _ffi.new("double[]", list(f0)),
                   buf) == 0
        first = [buf[k] for k in range(size)]
        # again: the segments that ran for the last group of the first evaluation left their
        # cells set, and the first groups of this one must not see them
        assert jac(d, t, _ffi.new("double[]", list(x0)), _ffi.new("double[]", list(f0)),
                   buf) == 0
        assert [buf[k] for k in range(size)] == first
        J = np.zeros((n, n))
        if sparse:
            for j in range(n):
                for q in range(m.jac_colptr[j], m.jac_colptr[j + 1]):
                    J[m.jac_rowind[q], j] = buf[q]
        else:
            J = np.array([buf[k] for k in range(n * n)]).reshape(n, n).T  # column-major
        return J, fd
    finally:
        lib.hlc_data_free(d)


@pytest.mark.parametrize("make, x0", [
    (plans.oscillator, [0.3, -0.2]),
    (plans.linear_block, [0.7, 1.1]),
    (plans.nonlinear_block, [1.7]),
    (plans.piecewise, [0.35]),
    (lambda: plans.chain(20), None),
], ids=["oscillator", "linear", "nonlinear", "piecewise", "chain-sparse"])
@pytest.mark.parametrize("segment_ops", [100, 1], ids=["segments", "block-by-block"])
def test_forward_jacobian_matches_differences(compile_model, make, x0, segment_ops):
    """Block by block, most tangent segments are skipped for most groups and read cells of
    skipped ones: the zeroing of hlc_jacobian_forward is what keeps those entries right."""
    model = compile_model(make(), options=CodegenOptions(tangent_segment_ops=segment_ops,
                                                         tangent_max_share=1.0))
    n = model._model.n_states
    x = np.array(x0) if x0 is not None else np.linspace(-1e-4, 2e-4, n)
    J, fd = jacobians(model, x)
    np.testing.assert_allclose(J, fd, rtol=1e-5, atol=1e-6 * max(1.0, np.abs(fd).max()))


def test_coloring_separates_columns_that_share_rows():
    # arrow pattern: row 0 touches every column -> every column its own group
    n = 4
    colptr, rowind = [0], []
    for j in range(n):
        rows = sorted({0, j})
        rowind += rows
        colptr.append(len(rowind))
    groups = color_columns(SparsityPattern(tuple(colptr), tuple(rowind)), n)
    assert sorted(len(g) for g in groups) == [1, 1, 1, 1]
    # diagonal: one group
    diag = SparsityPattern(tuple(range(n + 1)), tuple(range(n)))
    assert color_columns(diag, n) == [list(range(n))]


def test_nonsmooth_tangents():
    from hlc.codegen.jacobian import ForwardMode
    from hlc.codegen.lower import Storage
    x, dx = se.Symbol("x"), se.Symbol("dx")
    fm = ForwardMode(Storage(["x"]), {"x": dx}, {})
    for expr, at, slope in [(se.Abs(x), -2.0, -1.0), (se.Max(x, 1), 3.0, 1.0),
                            (se.Max(x, 1), 0.0, 0.0), (se.Min(x, 1), 0.0, 1.0),
                            (se.floor(x) * x, 2.5, 2.0), (se.sign(x), 1.0, 0.0)]:
        d = fm.tangent(expr, {"x": dx})
        value = 0.0 if d is None else float(d.xreplace({x: se.Float(at), dx: se.Integer(1)}))
        assert value == pytest.approx(slope), (expr, at)


def test_tangent_segments_know_the_columns_they_read():
    """Columns flow through tangent cells: c reads a (column 0) and b (column 1)."""
    s0, s1, a, b = (se.Symbol(n) for n in ("s0", "s1", "a", "b"))
    blocks = [Assign("a", 2 * s0), Assign("b", s1 * s1), Assign("c", a + b),
              Assign("d", 3 * b)]
    segments = segment_tangent(blocks, {"s0": 0, "s1": 1}, max_ops=1)
    assert [(sg.cells, sorted(sg.columns)) for sg in segments] == [
        (("a",), [0]), (("b",), [1]), (("c",), [0, 1]), (("d",), [1])]
    # a block reading no seed (a nonlinear block's own Jacobian) runs for every group
    free = segment_tangent([Assign("j", 2 * se.Symbol("x")), *blocks], {"s0": 0, "s1": 1}, 1)
    assert (free[0].cells, sorted(free[0].columns)) == (("j",), [0, 1])
    assert sorted(free[3].columns) == [0, 1]
    whole = segment_tangent(blocks, {"s0": 0, "s1": 1}, max_ops=1000)
    assert [(sg.cells, sorted(sg.columns)) for sg in whole] == [(("a", "b", "c", "d"), [0, 1])]


def test_segments_are_joined_where_the_same_groups_reach_them_or_all_when_they_save_little():
    s0, s1, s2 = (se.Symbol(n) for n in ("s0", "s1", "s2"))
    blocks = [Assign("a", 2 * s0), Assign("b", 3 * s0), Assign("c", s1 + s2), Assign("d", s2)]
    segments = segment_tangent(blocks, {"s0": 0, "s1": 1, "s2": 2}, max_ops=1)
    groups = [[0], [1], [2]]
    # a and b: group 0 only -> one segment; c (groups 1, 2) and d (group 2) stay apart
    fitted = fit_segments(segments, groups, max_share=1.0)
    assert [sg.cells for sg in fitted] == [("a", "b"), ("c",), ("d",)]
    assert sum(sg.ops for sg in fitted) == sum(sg.ops for sg in segments)
    # the share of the operations an average group runs (c is reached by two groups): above
    # max_share everything becomes one segment
    share = sum(sg.ops * n for sg, n in zip(segments, (1, 1, 2, 1))) / (3 * sum(
        sg.ops for sg in segments))
    whole = fit_segments(segments, groups, max_share=share - 1e-9)
    assert len(whole) == 1 and whole[0].cells == ("a", "b", "c", "d")
    assert fit_segments(segments, groups, max_share=share + 1e-9) == fitted


def test_groups_are_ordered_to_zero_the_fewest_cells_between_them():
    def seg(cols, ncells):
        return TangentSegment((), frozenset(cols), tuple(f"c{cols}_{k}" for k in range(ncells)), 1)

    # segment k is read by column k only; segment 4 (10 cells) by columns 0 and 2
    segments = [seg([0], 1), seg([1], 1), seg([2], 1), seg([3], 1), seg([0, 2], 10)]
    groups = [[0], [1], [2], [3]]

    def zeroed(order):  # what runtime/src/jacobian.c zeroes between consecutive groups
        runs = [{s for s, sg in enumerate(segments) if not sg.columns.isdisjoint(g)}
                for g in order]
        return sum(len(segments[s].cells) for a, b in zip(runs, runs[1:]) for s in a - b)

    ordered = order_groups(groups, segments)
    # group 0 first, then group 2 (it reuses segment 4's cells), the rest by index
    assert ordered == [[0], [2], [1], [3]]
    assert zeroed(ordered) == 1 + 11 + 1 < zeroed(groups) == 11 + 1 + 11
    assert sorted(ordered) == sorted(groups)
    assert order_groups(groups[:2], segments) == groups[:2]  # nothing to choose
