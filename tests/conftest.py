"""Test configuration: the `--update-golden` flag for regenerating golden IR dumps, and the
C toolchain fixture shared by the suites that compile."""

import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))


def pytest_addoption(parser):
    parser.addoption("--update-golden", action="store_true",
                     help="rewrite tests/golden/* from the current output instead of comparing")


@pytest.fixture(scope="session")
def toolchain():
    """The C toolchain (compiler + SUNDIALS); skipped without one, except in CI."""
    from hlc.codegen.build import find_toolchain
    from hlc.diagnostics import HlcError
    try:
        return find_toolchain()
    except HlcError as exc:
        if os.environ.get("CI"):  # in CI a missing toolchain is a failure, not a skip
            pytest.fail(str(exc))
        pytest.skip(str(exc))
