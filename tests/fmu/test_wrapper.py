"""The FMI wrapper (runtime/fmi) compiles without a warning in every configuration, with the
runtime's flags (the FMU build itself does not use -Werror)."""

from __future__ import annotations

import subprocess

import pytest

from fmu.conftest import ROOT

FMI = ROOT / "runtime" / "fmi"
WARN = ("-Wall", "-Wextra", "-Werror", "-Wshadow", "-Wformat=2")


@pytest.mark.parametrize("kinds", [("-DHLC_FMU_CS=1",), ("-DHLC_FMU_ME=1",),
                                   ("-DHLC_FMU_CS=1", "-DHLC_FMU_ME=1")], ids=["cs", "me", "both"])
@pytest.mark.parametrize("fmi", [2, 3])
def test_wrapper_compiles_without_warnings(toolchain, fmi, kinds):
    flags = toolchain.runtime_flags(WARN) + [f"-I{FMI}", f"-I{FMI / 'include' / f'fmi{fmi}'}"]
    for src in (FMI / "fmu_core.c", FMI / f"fmi{fmi}.c"):
        proc = subprocess.run([toolchain.cc, *flags, *kinds, "-fsyntax-only", str(src)],
                              capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
