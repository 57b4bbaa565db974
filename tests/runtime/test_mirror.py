"""Mirror symmetry in the KLU solver (runtime/src/mirror.c), on tests/runtime/models/mirror.c:
a line of 40 masses between two walls, built with (-DMIRROR) and without a proposed mirror.

The solver keeps a symmetric problem exactly symmetric, and leaves every other problem alone:
where the Jacobian (kL != kR) or only the right-hand side (a force F on one end) breaks the
symmetry, the results are the same bits as without the proposal."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from hlcrt_build import read_dymola_mat, run_exe

pytestmark = pytest.mark.sundials

HALF = 20
M = 2 * HALF


@pytest.fixture
def klu(builder):
    if not builder.info["klu"]:
        pytest.skip("this SUNDIALS has no KLU")
    return builder


def simulate(builder, folder: Path, mirrored: bool, *params: str) -> tuple[dict, str]:
    folder.mkdir()
    exe = builder.model_exe("mirror", *(("MIRROR",) if mirrored else ()))
    args = ["-v", "-o", "r.mat", "--linear-solver", "klu"]
    for p in params:
        args += ["-p", p]
    proc = run_exe(exe, *args, cwd=folder)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    _, values, _, _ = read_dymola_mat(folder / "r.mat")
    return values, proc.stderr


def kept_symmetric(log: str) -> tuple[int, int]:
    m = re.search(r"mirror symmetry: (\d+) of (\d+) linear solves kept exactly symmetric", log)
    assert m, log
    return int(m.group(1)), int(m.group(2))


def analytic(t: np.ndarray, k: float = 1e3, c: float = 1.0) -> np.ndarray:
    """s_i(t) of the symmetric line (kL = kR = k, unit masses), by eigenvectors."""
    n = 2 * M
    a = np.zeros((n, n))
    for i in range(M):
        a[2 * i, 2 * i + 1] = 1.0
        for j, w in ((i - 1, 1.0), (i, -2.0), (i + 1, 1.0)):
            if 0 <= j < M:
                a[2 * i + 1, 2 * j] += w * k
                a[2 * i + 1, 2 * j + 1] += w * c
    lam, vec = np.linalg.eig(a)
    x0 = np.zeros(n)
    x0[2 * (HALF - 1)] = x0[2 * HALF] = 1.0
    coef = np.linalg.solve(vec, x0)
    return np.array([(vec @ (np.exp(lam * tk) * coef)).real[0::2] for tk in t])


def test_symmetric_problem_stays_exactly_symmetric(klu, tmp_path):
    values, log = simulate(klu, tmp_path / "mirror", True)
    projected, solves = kept_symmetric(log)
    assert solves > 100 and projected == solves
    for i in range(1, HALF + 1):
        for var in ("s", "v"):
            left, right = values[f"mass[{i}].{var}"], values[f"mass[{M + 1 - i}].{var}"]
            assert np.array_equal(left, right), (i, var)
    t = values["time"]
    s = np.stack([values[f"mass[{i}].s"] for i in range(1, M + 1)], axis=1)
    rows = [10, 50, 100]
    np.testing.assert_allclose(s[rows], analytic(t[rows]), atol=1e-5)


@pytest.mark.parametrize("broken", ["kR=1500", "F=10"], ids=["jacobian", "rhs-only"])
def test_asymmetric_problem_is_solved_as_without_the_mirror(klu, tmp_path, broken):
    values, log = simulate(klu, tmp_path / "mirror", True, broken)
    plain, _ = simulate(klu, tmp_path / "plain", False, broken)
    projected, solves = kept_symmetric(log)
    assert solves > 100 and projected == 0
    assert values.keys() == plain.keys()
    for name in values:
        assert np.array_equal(values[name], plain[name]), name
    assert not np.array_equal(values["mass[1].s"], values[f"mass[{M}].s"])


def test_a_mirror_that_is_no_involution_is_rejected(builder, tmp_path):
    exe = builder.model_exe("mirror", "MIRROR", "BAD_MIRROR")
    proc = run_exe(exe, cwd=tmp_path)
    assert proc.returncode == 5
    assert "invalid model descriptor: state_mirror is not an involution of the states at 2" in proc.stderr
