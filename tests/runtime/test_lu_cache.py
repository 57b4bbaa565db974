"""hlc_dense_solve_cached (nls.c): the LU factorization kept between calls gives bit-identical
results to a fresh hlc_dense_solve / hlc_dense_solve_mixed (models/lu_cache_check.c)."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

from hlcrt_build import CC, RUNTIME, SANITIZE, WARN, MODELS, sanitizer_works


def test_cached_solve_matches_the_uncached_one(tmp_path):
    if shutil.which(CC) is None:
        pytest.skip(f"no C compiler ({CC})")
    exe = tmp_path / "lu_cache_check"
    flags = ["-std=c11", "-O2", *WARN, f"-I{RUNTIME / 'include'}"]
    if sanitizer_works(tmp_path):
        flags += SANITIZE
    srcs = [MODELS / "lu_cache_check.c"] + [RUNTIME / "src" / n for n in
                                             ("nls.c", "log.c", "model_api.c")]
    subprocess.run([CC, *flags, *map(str, srcs), "-lm", "-o", str(exe)], check=True)
    proc = subprocess.run([str(exe)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.startswith("ok ")


def _deficient_systems(rng: np.random.Generator) -> list[tuple[np.ndarray, np.ndarray]]:
    """Consistent systems of rank n - 1 .. n - 3 (products of thin integer matrices: repeated
    and combined rows and columns, as locked friction elements on one rigid body give), with b
    in the range of A."""
    systems = []
    for n in (2, 3, 5, 8, 12):
        for deficiency in (1, 2, 3):
            if deficiency >= n:
                continue
            for _ in range(4):
                r = n - deficiency
                A = rng.integers(-3, 4, (n, r)).astype(float) @ rng.integers(-2, 3, (r, n))
                if np.linalg.matrix_rank(A) != r:
                    continue
                b = A @ rng.integers(-5, 6, n).astype(float)
                systems.append((A, b))
    return systems


def _system_text(A: np.ndarray, b: np.ndarray) -> str:
    """A system as deficient_solve.c reads it."""
    rows = [" ".join(f"{v:.17g}" for v in row) for row in [*A, b]]
    return f"{len(b)}\n" + "\n".join(rows) + "\n"


@pytest.mark.parametrize("split", ["minimum-norm", "basic"])
def test_a_consistent_singular_mixed_system_gets_its_minimum_norm_or_basic_solution(tmp_path,
                                                                                    split):
    # Two stuck friction elements holding one motion: only the sum of their torques is
    # determined. By default the runtime returns the least-norm solution (numpy's lstsq); with
    # HLC_SOLVE_BASIC a solution with as many zeros as the rank deficiency. Cached and uncached
    # solves agree bit for bit; an inconsistent singular system fails in both.
    if shutil.which(CC) is None:
        pytest.skip(f"no C compiler ({CC})")
    exe = tmp_path / "deficient_solve"
    srcs = [MODELS / "deficient_solve.c"] + [RUNTIME / "src" / n for n in
                                             ("nls.c", "log.c", "model_api.c")]
    subprocess.run([CC, "-std=c11", "-O2", *WARN, f"-I{RUNTIME / 'include'}", *map(str, srcs),
                    "-lm", "-o", str(exe)], check=True)
    systems = _deficient_systems(np.random.default_rng(7))
    assert len(systems) > 30
    inconsistent = systems[0][0], systems[0][1] + np.eye(len(systems[0][1]))[0] * 7.0
    text = "".join(_system_text(A, b) for A, b in [*systems, inconsistent])
    args = [str(exe)] + (["basic"] if split == "basic" else [])
    proc = subprocess.run(args, input=text, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert len(lines) == len(systems) + 1
    for (A, b), line in zip(systems, lines):
        rc, rc_cached, *x = line.split()
        assert (rc, rc_cached) == ("0", "0"), line
        x = np.array(x, float)
        scale = max(1.0, np.abs(b).max())
        np.testing.assert_allclose(A @ x, b, rtol=0, atol=1e-9 * scale * len(b))
        if split == "minimum-norm":
            expected = np.linalg.lstsq(A, b, rcond=None)[0]
            np.testing.assert_allclose(x, expected, rtol=0,
                                       atol=1e-9 * max(1.0, np.abs(expected).max()))
        else:
            deficiency = len(b) - np.linalg.matrix_rank(A)
            assert np.count_nonzero(x == 0.0) >= deficiency, line
    rc, rc_cached, *_ = lines[-1].split()
    assert rc != "0" and rc == rc_cached
