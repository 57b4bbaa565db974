"""Fixtures for the FMU tests (the toolchain fixture is tests/conftest.py's): FMUs built once
per session into a temporary folder (the C builds go through the user's build cache)."""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import pytest

from helpers import ROOT  # noqa: F401  (re-exported for the test modules)

MODELS = Path(__file__).resolve().parent / "models"


@pytest.fixture(scope="session")
def fmu(toolchain, tmp_path_factory) -> Callable[..., Path]:
    """fmu(model_path, fmi=2, kind="both") -> the .fmu, built once per session (one plan per
    model, shared by its FMI 2 and FMI 3 exports)."""
    from hlc.driver import plan_model
    from hlc.fmu.package import export_plan, fmu_plan
    folder = tmp_path_factory.mktemp("fmus")
    plans: dict[Path, tuple] = {}
    built: dict[tuple, Path] = {}

    def get(path: Path, fmi: int = 2, kind: str = "both") -> Path:
        key = (path, fmi, kind)
        if key not in built:
            if path not in plans:
                plans[path] = fmu_plan(plan_model(path))
            plan, iface = plans[path]
            out = folder / f"{path.stem}_fmi{fmi}_{kind}.fmu"
            built[key] = export_plan(plan, iface, out, fmi=fmi, kind=kind,
                                     toolchain=toolchain).path
        return built[key]
    return get


@pytest.fixture(scope="session")
def exe(toolchain) -> Callable[[Path], Path]:
    """The standalone executable of a model (hlc build, cached)."""
    from hlc.driver import build_model
    return lambda path: build_model(path, toolchain=toolchain).build.exe
