"""Generated models simulated in-process (hlc.api) and as executables, against exact results."""

from __future__ import annotations

import csv
import io
import subprocess

import numpy as np
import pytest

import handplans as plans
from hlc.api import SimulationError
from hlc.codegen import CodegenOptions
from helpers import oscillator_exact

pytestmark = pytest.mark.sundials


@pytest.mark.parametrize("jacobian", [True, False], ids=["forward-jacobian", "fd-jacobian"])
def test_oscillator_matches_the_exact_solution(compile_model, jacobian):
    m = compile_model(plans.oscillator(), options=CodegenOptions(jacobian=jacobian))
    assert m.parameters == {"omega": 2.0, "zeta": 0.1, "s0": 1.0, "v0": 0.0}
    assert list(m.dependent_parameters) == ["omega_d"]
    r = m.simulate()
    t = r["time"]
    np.testing.assert_allclose(t, np.linspace(0, 10, 1001), atol=1e-12)
    s, v = oscillator_exact(t)
    np.testing.assert_allclose(r["mass.s"], s, atol=2e-6)
    np.testing.assert_allclose(r["mass.v"], v, atol=4e-6)
    np.testing.assert_allclose(r["spring.s_rel"], -r["mass.s"])  # negated alias
    np.testing.assert_allclose(r["clock"], t)                      # alias of time
    np.testing.assert_allclose(r["energy"], 0.5 * v**2 + 2 * s**2, atol=2e-5)
    assert r.stats["jac_evals"] > 0 and r.stats["linear_solver"] == "dense"


def test_parameters_change_the_result_without_recompiling(compile_model, tmp_path):
    m = compile_model(plans.oscillator())
    exe = m.executable
    mtime = exe.stat().st_mtime_ns
    r = m.simulate(params={"omega": 3.0, "zeta": 0.25, "s0": 0.5}, stop_time=4)
    s, _ = oscillator_exact(r["time"], omega=3.0, zeta=0.25, s0=0.5)
    np.testing.assert_allclose(r["mass.s"], s, atol=2e-6)
    assert r["time"][-1] == pytest.approx(4.0)
    # the executable: same parameters on the command line, same numbers
    proc = subprocess.run([str(exe), "-o", "r.csv", "-p", "omega=3", "-p", "zeta=0.25",
                           "-p", "s0=0.5", "--stop-time", "4"], cwd=tmp_path,
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    rows = list(csv.reader(io.StringIO((tmp_path / "r.csv").read_text())))
    col = rows[0].index("mass.s")
    np.testing.assert_allclose([float(x[col]) for x in rows[1:]], r["mass.s"], rtol=1e-12)
    # a second compile of the same plan is a cache hit, the executable is untouched
    again = compile_model(plans.oscillator())
    assert again.build.cached and again.executable == exe
    assert exe.stat().st_mtime_ns == mtime


def test_dependent_parameters_cannot_be_set(compile_model):
    m = compile_model(plans.oscillator())
    with pytest.raises(ValueError, match="computed from other parameters"):
        m.simulate(params={"omega_d": 1.0})
    with pytest.raises(ValueError, match="did you mean 'omega'"):
        m.simulate(params={"omegaa": 1.0})
    with pytest.raises(KeyError, match="did you mean 'energy'"):
        m.simulate(outputs=["energie"])


def test_output_selection(compile_model):
    m = compile_model(plans.oscillator())
    r = m.simulate(outputs=["energy", "mass.v"], stop_time=1)
    assert list(r) == ["time", "energy", "mass.v"]
    full = m.simulate(stop_time=1)
    np.testing.assert_array_equal(r["mass.v"], full["mass.v"])


def test_linear_system_block(compile_model):
    m = compile_model(plans.linear_block())
    for m11 in (2.0, 4.0):
        r = m.simulate(params={"m11": m11})
        t = r["time"]
        M = np.array([[m11, 1.0], [1.0, 3.0]])
        lam, Q = np.linalg.eigh(np.linalg.inv(M))
        x0 = np.array([1.0, 2.0])
        exact = np.array([Q @ (np.exp(-lam * tk) * (Q.T @ x0)) for tk in t])
        np.testing.assert_allclose(r["x1"], exact[:, 0], atol=1e-6)
        np.testing.assert_allclose(r["x2"], exact[:, 1], atol=1e-6)
        np.testing.assert_allclose(m11 * r["a"] + r["b"], r["x1"], atol=1e-12)


def test_nonlinear_system_blocks(compile_model):
    m = compile_model(plans.nonlinear_block())
    for y0 in (1.0, 0.5):
        r = m.simulate(params={"y0": y0})
        assert r["x"][0] == pytest.approx(y0**3 + y0, rel=1e-12)   # Newton in initialize
        y = r["y"]
        np.testing.assert_allclose(y**3 + y, r["x"], rtol=1e-10)    # finite-difference Newton
        np.testing.assert_allclose(r["y2"], y, rtol=1e-10)          # given Jacobian + inner
        np.testing.assert_allclose(r["w"], y**2, rtol=1e-10)
        invariant = 1.5 * y**2 + np.log(y) + r["time"]
        np.testing.assert_allclose(invariant, invariant[0], atol=1e-6)


def test_newton_failure_names_the_block(compile_model):
    label = 'y^2 + 1 = 0 "never" %s */'
    m = compile_model(plans.no_solution(label))
    with pytest.raises(SimulationError) as info:
        m.simulate()
    assert f"nonlinear system {label}" in str(info.value)


def test_piecewise_and_nonsmooth_functions(compile_model):
    m = compile_model(plans.piecewise())
    r = m.simulate()
    t, x = r["time"], r["x"]
    np.testing.assert_allclose(x, np.where(t < 0.5, 2 * t, 1 - (t - 0.5)), atol=1e-6)
    expect_r = (np.maximum(x, 0.3) + np.abs(x - 0.5) + np.sign(x - 0.7) + np.floor(3 * x)
                + np.minimum(np.minimum(x, 0.2), t))
    near_jump = (np.abs(x - 0.7) < 1e-5) | (np.abs(3 * x - np.round(3 * x)) < 1e-5)
    np.testing.assert_allclose(r["r"][~near_jump], expect_r[~near_jump], atol=1e-9)
    expect_q = np.where((x > 0.2) & ((t < 0.4) | (x > 0.8)), 1, np.where(~(x > 0.1), 2, 3))
    assert np.mean(r["q"] == expect_q) > 0.98  # the branch flips where x crosses a threshold


def test_hostile_names_compile_warning_free_and_appear_verbatim(compile_model, tmp_path):
    m = compile_model(plans.hostile())  # -Wall -Wextra -Werror
    names = [n for n in plans.HOSTILE]
    assert m.name == 'Hostile."Model" */ ??= \\'
    assert m.variables[:len(names)] == names
    assert 'k"*/??(' in m.parameters and 'alias"\\n*/' in m.variables
    proc = subprocess.run([str(m.executable), "-o", "out.csv", "-p", 'k"*/??(=2'],
                          cwd=tmp_path, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    header = next(csv.reader(io.StringIO((tmp_path / "out.csv").read_text(), newline="")))
    assert header[0] == "time"
    assert header[1:1 + len(names)] == names
    assert header[1 + len(names):1 + 2 * len(names)] == [f"der({n})" for n in names]
    assert 'y\\"*/' in header and header[-1] == 'alias"\\n*/'
    r = m.simulate(params={'k"*/??(': 2.0})
    np.testing.assert_allclose(r[names[1]], np.exp(-2.0 * r["time"]), rtol=1e-5)


def test_a_larger_sparse_model_runs(compile_model):
    m = compile_model(plans.chain(40))  # 80 states: sparse, forward-mode Jacobian
    r = m.simulate()
    assert r.stats["linear_solver"] == "band" and r.stats["jac_evals"] > 0  # narrow: band
    fd = compile_model(plans.chain(40), options=CodegenOptions(jacobian=False)).simulate()
    np.testing.assert_allclose(r["seg[0].w"], fd["seg[0].w"], atol=1e-3)
    tight = m.simulate(tolerance=1e-10)
    for linear_solver in ("klu", "dense"):  # the same model through the other solvers
        other = m.simulate(tolerance=1e-10, linear_solver=linear_solver)
        assert other.stats["linear_solver"] == linear_solver
        np.testing.assert_allclose(other["seg[0].w"], tight["seg[0].w"], rtol=0, atol=1e-7)
    with pytest.raises(ValueError, match="linear_solver must be one of auto, dense, klu, band"):
        m.simulate(linear_solver="lu")


def test_a_model_without_states_with_a_discrete_variable(compile_model):
    m = compile_model(plans.algebraic())
    r = m.simulate(interval=0.125)
    t = r["time"]
    np.testing.assert_allclose(r["v"], np.sin(2 * np.pi * t), atol=1e-12)
    np.testing.assert_array_equal(r["positive"], (np.sin(2 * np.pi * t) > 0).astype(float))


def test_instances_are_independent_in_parallel_threads(compile_model):
    from concurrent.futures import ThreadPoolExecutor
    m = compile_model(plans.nonlinear_block())  # Newton state lives in d->work per instance
    y0s = [0.3, 0.6, 0.9, 1.2]
    serial = [m.simulate(params={"y0": y})["y"] for y in y0s]
    with ThreadPoolExecutor(4) as pool:
        parallel = list(pool.map(lambda y: m.simulate(params={"y0": y})["y"], y0s))
    for a, b in zip(serial, parallel):
        np.testing.assert_array_equal(a, b)
