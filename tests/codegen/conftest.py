"""Fixtures for the codegen tests: a session-wide build cache (the toolchain: tests/conftest.py)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from handplans import WARN  # noqa: E402


@pytest.fixture(scope="session")
def cache_root(tmp_path_factory) -> Path:
    """A private build cache for the session (the user's ~/.cache stays untouched)."""
    return tmp_path_factory.mktemp("hlc-build-cache")


@pytest.fixture(scope="session")
def compile_model(toolchain, cache_root):
    """compile_plan with the test flags and the session cache."""
    from hlc.api import compile_plan

    def run(plan, **kw):
        kw.setdefault("extra_cflags", WARN)
        return compile_plan(plan, cache_root=cache_root, **kw)
    return run
