"""hlc_dense_solve_cached (nls.c): the LU factorization kept between calls gives bit-identical
results to a fresh hlc_dense_solve / hlc_dense_solve_mixed (models/lu_cache_check.c)."""

from __future__ import annotations

import shutil
import subprocess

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
