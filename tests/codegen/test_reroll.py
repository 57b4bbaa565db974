"""Loop rerolling (hlc/codegen/reroll.py): repeated statements -> loops, the same results."""

from __future__ import annotations

import numpy as np
import pytest

import handplans as plans
from hlc.codegen import CodegenOptions, generate
from hlc.codegen.reroll import Line, Loop, reroll


def segment(i: int) -> list[Line]:
    """The statements of segment i of a chain: a temporary, two targets, 13 cells apart."""
    q = 100 + 2 * i
    return [Line(f"const hlc_real q{q} = p[{5 + 12 * i}]/2.0;", defines=q),
            Line(f"v[{7 + 13 * i}] = x[{2 + 2 * i}] - q{q};", f"seg[{i}].phi_rel"),
            Line(f"xdot[{2 * i}] = x[{1 + 2 * i}]*p[0];")]


def test_segments_become_one_loop_over_the_first():
    lines = [Line("v[0] = t;")] + [s for i in range(6) for s in segment(i)] + [Line("v[1] = 0.0;")]
    out = reroll(lines)
    assert [type(o) for o in out] == [Line, Loop, Line]
    loop = out[1]
    assert (loop.count, loop.n_stmts) == (6, 3)
    assert loop.lines == [
        "for (int32_t hlc_i = 0; hlc_i < 6; hlc_i++) { /* seg[0].phi_rel (6 times) */",
        "  const hlc_real q100 = p[5 + 12*hlc_i]/2.0;",
        "  v[7 + 13*hlc_i] = x[2 + 2*hlc_i] - q100;",
        "  xdot[0 + 2*hlc_i] = x[1 + 2*hlc_i]*p[0];",  # p[0]: the same in every segment
        "}"]


def test_too_few_repetitions_or_statements_stay_unrolled():
    assert all(isinstance(o, Line) for o in reroll([s for i in range(3) for s in segment(i)]))
    short = [Line(f"v[{i}] = w[{i}];") for i in range(15)]  # 15 statements: not worth a loop
    assert all(isinstance(o, Line) for o in reroll(short))
    assert isinstance(reroll(short + [Line("v[15] = w[15];")])[0], Loop)


def test_a_run_ends_where_the_strides_change():
    lines = [Line(f"v[{i}] = w[{2 * i}];") for i in range(20)]
    lines += [Line(f"v[{20 + i}] = w[{100 + 3 * i}];") for i in range(20)]
    out = reroll(lines)
    assert [(o.count, o.lines[1]) for o in out] == [
        (20, "  v[0 + hlc_i] = w[0 + 2*hlc_i];"), (20, "  v[20 + hlc_i] = w[100 + 3*hlc_i];")]


def test_literals_and_shapes_must_match():
    lines = [Line(f"v[{i}] = {1 + i % 2}.0*w[{i}];") for i in range(32)]
    out = reroll(lines)  # alternating literals: a unit of two statements
    assert len(out) == 1 and (out[0].count, out[0].n_stmts) == (16, 2)
    assert out[0].lines[1:3] == ["  v[0 + 2*hlc_i] = 1.0*w[0 + 2*hlc_i];",
                                 "  v[1 + 2*hlc_i] = 2.0*w[1 + 2*hlc_i];"]


def test_a_temporary_shared_with_the_next_unit_prevents_the_loop():
    # q(i) is read by unit i + 1: a loop body could not see it
    lines = []
    for i in range(8):
        lines += [Line(f"const hlc_real q{i + 1} = v[{i}];", defines=i + 1),
                  Line(f"v[{10 + i}] = q{i + 1} + q{i};"),
                  Line(f"v[{20 + i}] = q{i + 1};")]
    lines[1] = Line("v[10] = q1;")
    assert not any(isinstance(o, Loop) for o in reroll(lines))


def test_a_temporary_read_after_the_run_keeps_its_unit_unrolled():
    lines = [s for i in range(7) for s in segment(i)] + [Line("v[1] = q112;")]  # q112: unit 6
    out = reroll(lines)
    assert isinstance(out[0], Loop) and out[0].count == 6
    assert [o.text for o in out[1:]] == [line.text for line in lines[18:]]


def test_a_temporary_of_an_earlier_unit_read_after_the_run_ends_it_there():
    lines = [s for i in range(10) for s in segment(i)] + [Line("v[1] = q112;")]  # q112: unit 6
    out = reroll(lines)
    assert isinstance(out[0], Loop) and out[0].count == 6
    assert [o.text for o in out[1:]] == [line.text for line in lines[18:]]


def test_a_temporary_from_before_the_run_is_not_shared_by_its_units():
    lines = [Line("const hlc_real q1 = p[0]*p[0];", defines=1)]
    lines += [Line(f"v[{i}] = q1*w[{i}];") for i in range(20)]
    out = reroll(lines)  # each unit reads q1 from farther back: not the same unit
    assert all(isinstance(o, Line) for o in out)


@pytest.mark.sundials
def test_a_chain_is_generated_as_loops_and_gives_the_same_bits(compile_model):
    rolled = generate(plans.chain(60))["model.c"]
    ode = rolled[rolled.index("int hlcg_ode_0(hlc_eval *e) {"):]
    assert "for (int32_t hlc_i = 0; hlc_i < 58; hlc_i++) {" in ode[:ode.index("return 0;")]
    assert "for (int32_t hlc_i" not in generate(plans.chain(60), CodegenOptions(loops=False))["model.c"]
    a = compile_model(plans.chain(60)).simulate(stop_time=0.2)
    b = compile_model(plans.chain(60), options=CodegenOptions(loops=False)).simulate(stop_time=0.2)
    assert a.stats["steps"] == b.stats["steps"] and a.stats["jac_evals"] == b.stats["jac_evals"]
    for name in ("seg[0].w", "seg[30].phi", "seg[59].spring.tau", "seg[17].rel"):
        np.testing.assert_array_equal(a[name], b[name])


@pytest.mark.parametrize("n", [5, 12])
def test_generation_with_loops_is_deterministic(n):
    assert generate(plans.chain(n)) == generate(plans.chain(n))
