"""Fixtures for the FMU tests: the toolchain (or a skip, a failure in CI) and FMUs built once
per session into a temporary folder (the C builds go through the user's build cache)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from helpers import ROOT  # noqa: E402,F401
MODELS = Path(__file__).resolve().parent / "models"


@pytest.fixture(scope="session")
def toolchain():
    from hlc.codegen.build import find_toolchain
    from hlc.diagnostics import HlcError
    try:
        return find_toolchain()
    except HlcError as exc:
        if os.environ.get("CI"):  # in CI a missing toolchain is a failure, not a skip
            pytest.fail(str(exc))
        pytest.skip(str(exc))
