"""The CVODE driver against analytic solutions and the MSL reference result."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from hlcrt_build import read_csv, run_exe
from helpers import oscillator_exact

pytestmark = pytest.mark.sundials

SHARED_REF = Path(__file__).resolve().parents[1] / "e2e" / "refdata" / "msl" / "First" / "First.csv"


def summary(proc) -> dict[str, str]:
    m = re.search(r"steps (\d+), rhs evals (\d+), jacobian evals (\d+), events (\d+) "
                  r"\((\d+) state, (\d+) time\), rows (\d+), linear solver (\w+), wall ([\d.]+) s",
                  proc.stdout)
    assert m, proc.stdout + proc.stderr
    return dict(zip(["steps", "rhs", "jac", "events", "state_events", "time_events", "rows",
                     "linsol", "wall"], m.groups()))


@pytest.mark.parametrize("defines", [(), ("NO_JAC",)], ids=["jacobian", "dq-jacobian"])
def test_oscillator_matches_analytic_solution(builder, tmp_path, defines):
    exe = builder.model_exe("oscillator", *defines)
    proc = run_exe(exe, "-o", "r.csv", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    s = summary(proc)
    assert s["linsol"] == "dense" and int(s["rows"]) == 1001 and int(s["steps"]) > 0
    assert int(s["jac"]) > 0
    header, data = read_csv(tmp_path / "r.csv")
    t = data[:, 0]
    np.testing.assert_allclose(t, np.linspace(0, 10, 1001), atol=1e-12)
    se, ve = oscillator_exact(t)
    np.testing.assert_allclose(data[:, header.index("seg[1].mass.s")], se, atol=2e-6)
    np.testing.assert_allclose(data[:, header.index("seg[1].mass.v")], ve, atol=4e-6)
    # derivative and algebraic outputs are consistent with the states
    np.testing.assert_allclose(data[:, header.index("der(seg[1].mass.s)")],
                               data[:, header.index("seg[1].mass.v")], atol=1e-12)
    np.testing.assert_allclose(data[:, header.index("seg[1].spring.f")],
                               -4.0 * data[:, header.index("seg[1].mass.s")], rtol=1e-12)


def test_parameters_change_the_result_without_recompiling(builder, tmp_path):
    exe = builder.model_exe("oscillator")
    mtime = exe.stat().st_mtime_ns
    proc = run_exe(exe, "-o", "r.csv", "-p", "omega=3", "-p", "zeta=0.25", "-p", "s0=0.5",
                   "--stop-time", "4", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    header, data = read_csv(tmp_path / "r.csv")
    assert data[-1, 0] == pytest.approx(4.0)
    se, ve = oscillator_exact(data[:, 0], omega=3.0, zeta=0.25, s0=0.5)
    np.testing.assert_allclose(data[:, 1], se, atol=2e-6)
    np.testing.assert_allclose(data[:, 2], ve, atol=5e-6)
    # the same values from a JSON file, and the command line applies in order (last wins)
    (tmp_path / "p.json").write_text('{"omega": 3, "zeta": 0.9, "s0": 0.5}')
    proc = run_exe(exe, "-o", "j.csv", "--params", "p.json", "-p", "zeta=0.25",
                   "--stop-time", "4", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    _, data2 = read_csv(tmp_path / "j.csv")
    np.testing.assert_array_equal(data, data2)
    # Boolean parameter: no damping -> energy is conserved
    proc = run_exe(exe, "-o", "b.csv", "-p", "useDamping=false", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    header, data = read_csv(tmp_path / "b.csv")
    energy = data[:, header.index("energy")]
    np.testing.assert_allclose(energy, 2.0, rtol=1e-5)
    assert set(data[:, header.index("damped")]) == {0.0}
    assert exe.stat().st_mtime_ns == mtime


def test_dependent_parameter_is_computed_and_cannot_be_set(builder, tmp_path):
    exe = builder.model_exe("oscillator")
    proc = run_exe(exe, "-p", "omega_d=1", cwd=tmp_path)
    assert proc.returncode == 2
    assert "omega_d" in proc.stderr and "computed from other parameters" in proc.stderr
    proc = run_exe(exe, "--list", "-p", "omega=4", cwd=tmp_path)
    assert proc.returncode == 0
    assert re.search(r"Real\s+omega = 4\b", proc.stdout)
    assert re.search(r"Real\s+omega_d \(computed from other parameters\)", proc.stdout)
    assert "seg[1].mass.s" in proc.stdout


def test_initialization_failure_is_reported(builder, tmp_path):
    exe = builder.model_exe("oscillator")
    proc = run_exe(exe, "-p", "zeta=1.5", "-o", "r.csv", cwd=tmp_path)
    assert proc.returncode == 3
    assert "initialization failed" in proc.stderr and "zeta = 1.5" in proc.stderr


def test_first_matches_msl_reference(builder, tmp_path):
    exe = builder.model_exe("first")
    proc = run_exe(exe, "-o", "First.csv", "--interval", "0.0005", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    header, data = read_csv(tmp_path / "First.csv")
    final = {n: data[-1, header.index(n)] for n in
             ["damper.phi_rel", "damper.w_rel", "inertia3.phi", "inertia3.w"]}
    # final values from shared/reference/msl-rotational.md 5.1 (Dymola, tolerance 1e-6)
    expect = {"damper.phi_rel": -0.162328, "damper.w_rel": 0.112219, "inertia3.phi": 0.16286,
              "inertia3.w": -0.138332}
    for name, value in expect.items():
        assert final[name] == pytest.approx(value, abs=2e-3), name
    if SHARED_REF.is_file():  # the whole trajectory, where the reference data is at hand
        lines = SHARED_REF.read_text().splitlines()
        rnames = [h.strip('"') for h in lines[0].split(",")]
        ref = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
        for j, name in enumerate(rnames[1:], start=1):
            ours = np.interp(ref[:, 0], data[:, 0], data[:, header.index(name)])
            scale = np.max(np.abs(ref[:, j]))
            assert np.max(np.abs(ours - ref[:, j])) < 5e-3 * scale, name


def chain_matrix(n=100, k=1e4, c=10.0, m=1.0):
    ns = 2 * n
    a = np.zeros((ns, ns))
    for i in range(n):
        a[2 * i, 2 * i + 1] = 1.0
        for j, w in ((i - 1, 1), (i, -2 if i + 1 < n else -1), (i + 1, 1)):
            if 0 <= j < n:
                a[2 * i + 1, 2 * j] += w * k / m
                a[2 * i + 1, 2 * j + 1] += w * c / m
    return a


@pytest.mark.parametrize("defines,linsol,expect", [
    ((), "klu", "klu"),
    (("NO_JAC",), "klu", "klu"),
    ((), "dense", "dense"),
    ((), "auto", "band"),
    (("NO_JAC",), "band", "band"),
], ids=["klu-jacobian", "klu-colored-fd", "dense-override", "band-jacobian", "band-colored-fd"])
def test_chain_200_states(builder, tmp_path, defines, linsol, expect):
    exe = builder.model_exe("chain", *defines)
    proc = run_exe(exe, "-o", "c.csv", "--linear-solver", linsol, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    if not builder.info["klu"] and expect == "klu":
        expect = "dense"  # a runtime without KLU falls back to dense, with a warning
    assert summary(proc)["linsol"] == expect
    header, data = read_csv(tmp_path / "c.csv")
    assert header[1:4] == ["seg[1].s", "seg[1].v", "seg[2].s"] and len(header) == 201
    a = chain_matrix()
    lam, vec = np.linalg.eig(a)
    x0 = np.zeros(200)
    x0[198] = 1.0
    coef = np.linalg.solve(vec, x0)
    for row in (10, 50, 100):
        t = data[row, 0]
        exact = (vec @ (np.exp(lam * t) * coef)).real
        np.testing.assert_allclose(data[row, 1:], exact, atol=2e-5)


def test_band_order_recovers_the_bandwidth_of_shuffled_chains_and_paths(builder, tmp_path):
    # reverse Cuthill-McKee (linsol_band.c) on patterns whose states are numbered at random
    proc = run_exe(builder.model_exe("rcm_check"), cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.startswith("ok 400")


def test_band_lu_solves_every_width_to_rounding_level(builder, tmp_path):
    # linsol_band.c's factor and substitution (unrolled up to widths 4 + 4 and 8, general
    # beyond) on random band matrices: with and without row exchanges, permuted states, and
    # transmission-like matrices that must keep their diagonal pivots
    proc = run_exe(builder.model_exe("band_check", internal=True), cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    cases, exchanged = map(int, proc.stdout.split()[1:3])
    assert cases == 2420 and 0 < exchanged < cases


def test_vector_operations_match_sundials_bit_for_bit(builder, tmp_path):
    # vector_ops.c (installed on CVODE's vectors) against SUNDIALS' serial operations, and
    # the deferred ones of the state vector's clones on CVODE's sequences of them
    proc = run_exe(builder.model_exe("vector_ops_check", internal=True), cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert re.match(r"ok 3450 (avx2|portable)$", proc.stdout.strip()), proc.stdout


def test_auto_takes_the_band_solver_for_a_narrow_sparse_model(builder, tmp_path):
    proc = run_exe(builder.model_exe("chain"), "-o", "c.csv", "--stop-time", "0.01", "-v",
                   cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert summary(proc)["linsol"] == "band"
    # chain.c numbers the states along the chain: its own order is the narrowest
    assert "bandwidths 3 (lower), 2 (upper) for 200 states in the model's order" in proc.stderr
    # -v adds CVODE's own counters: at least one Newton iteration per step, a setup per Jacobian
    m = re.search(r"solver: (\d+) Newton iterations, (\d+) linear-solver setups, (\d+) "
                  r"error-test failures, (\d+) convergence failures", proc.stdout)
    assert m, proc.stdout
    iters, setups = int(m.group(1)), int(m.group(2))
    assert iters >= int(summary(proc)["steps"]) and setups >= int(summary(proc)["jac"]) > 0
    # every setup factors the band matrix, and a chain's I - gamma J keeps its diagonal
    # pivots (the twisted LU: no fallback to partial pivoting)
    m = re.search(r"band linear solver: (\d+) factorizations, (\d+) with row exchanges",
                  proc.stderr)
    assert m and int(m.group(1)) == setups and int(m.group(2)) == 0, proc.stderr
    dense = run_exe(builder.model_exe("first"), "-o", "f.csv", cwd=tmp_path)
    assert summary(dense)["linsol"] == "dense"  # a dense descriptor keeps the dense solver


def test_sparse_pattern_without_diagonal_is_rejected(builder, tmp_path):
    exe = builder.model_exe("chain", "BAD_PATTERN")
    proc = run_exe(exe, cwd=tmp_path)
    assert proc.returncode == 5
    assert "diagonal entry (6, 6)" in proc.stderr


def test_root_functions_reuse_the_last_rhs_of_the_same_time(builder, tmp_path):
    """zc_reuse (cv_roots): the model, which fails the run when asked to reuse reals that are
    not from an evaluation at that time or derivatives that are not that evaluation's, is asked
    to reuse after nearly every step, and the crossings stay where they are. (One output row:
    a step that passes an output time has its crossings checked at that time first, with
    interpolated states, which is not a reuse.)"""
    exe = builder.model_exe("zc_reuse_check")
    proc = run_exe(exe, "-o", "z.csv", "--interval", "1.5", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    header, data = read_csv(tmp_path / "z.csv")
    t, pos, n = (data[:, header.index(c)] for c in ["time", "pos", "changes"])
    reused, recomputed = (data[-1, header.index(c)] for c in ["reused", "recomputed"])
    steps = int(summary(proc)["steps"])
    assert 0.9 * steps <= reused <= steps and recomputed > 0
    changes = np.flatnonzero(np.diff(n) == 1)
    np.testing.assert_allclose(t[changes], [0.25, 0.75, 1.25], atol=1e-7)
    assert np.all(np.abs(pos[changes]) < 1e-6) and n[-1] == 3


def test_zero_crossing_events(builder, tmp_path):
    exe = builder.model_exe("bouncing")
    proc = run_exe(exe, "-o", "b.csv", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    header, data = read_csv(tmp_path / "b.csv")
    t, h, v, n = (data[:, header.index(c)] for c in ["time", "ball.h", "ball.v", "bounces"])
    t1 = np.sqrt(2 * 1.0 / 9.81)                 # first impact
    t2 = t1 + 2 * 0.8 * np.sqrt(2 * 9.81) / 9.81  # second: rebound speed e*sqrt(2 g h0)
    events = np.flatnonzero(np.diff(t) == 0)     # an event gives two rows with the same time
    assert int(summary(proc)["events"]) == len(events)
    # bounces; other events are the upward crossings of h just after a bounce (h restarts at
    # -1e-13 and passes 0: a real sign change of the zero-crossing function, no discrete change)
    bounces = [i for i in events if n[i + 1] != n[i]]
    assert len(bounces) == 2 and len(events) <= 4
    np.testing.assert_allclose(t[bounces], [t1, t2], rtol=1e-6)
    events = bounces
    i = events[0]
    assert v[i] < 0 and v[i + 1] == pytest.approx(-0.8 * v[i]) and abs(h[i]) < 1e-6
    assert (n[i], n[i + 1]) == (0, 1) and n[-1] == 2
    assert np.all(h > -1e-6)
