"""The runtime's C compiles against SUNDIALS 7.x too (the brief: 6.x and 7.x). The build here
uses 6.4.1; the 7.x headers come from the sundials4py wheel, which the bootstrap unpacks into
the machine's cache (`scripts/sundials.sh --fetch-7x`); only where that failed (offline) is the
test skipped."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

from hlcrt_build import CC, RUNTIME, WARN

S4PY = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "hlc" / "sundials4py"
INCLUDE = S4PY / "unpacked" / "include"


@pytest.mark.parametrize("source", sorted(p.name for p in (RUNTIME / "src").glob("*.c")))
def test_runtime_source_compiles_against_sundials_7(source):
    if shutil.which(CC) is None:
        pytest.skip(f"no C compiler ({CC})")
    if not (INCLUDE / "sundials" / "sundials_config.h").is_file():
        pytest.skip("no SUNDIALS 7.x headers (scripts/sundials.sh --fetch-7x)")
    assert '"7.' in (INCLUDE / "sundials" / "sundials_config.h").read_text()
    proc = subprocess.run([CC, "-std=c11", "-O2", *WARN, "-fsyntax-only",
                           f"-I{RUNTIME / 'include'}", f"-I{INCLUDE}", "-DHLC_USE_CVODES=1",
                           str(RUNTIME / "src" / source)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
