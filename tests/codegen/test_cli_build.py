"""`hlc build` and `hlc simulate` on hand-built plans (hlc.driver.plan_model stubbed)."""

from __future__ import annotations

import csv
import io
import subprocess
from types import SimpleNamespace

import numpy as np
import pytest

import handplans as plans
from hlc import cli, driver

pytestmark = pytest.mark.sundials


@pytest.fixture
def stub_plan(monkeypatch, tmp_path_factory, toolchain):
    """plan_model returns the plan named by the file's stem; builds go to a private cache."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.getbasetemp() / "cli-cache"))
    makers = {"osc": plans.oscillator, "nls": plans.nonlinear_block, "bad": plans.no_solution}

    def plan_model(path, model=None, lib_dirs=None):
        return SimpleNamespace(plan=makers[path.stem](), warnings=[])
    monkeypatch.setattr(driver, "plan_model", plan_model)


def run(capsys, *argv):
    code = cli.run([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_build_writes_the_executable_and_hits_the_cache(stub_plan, tmp_path, capsys):
    exe = tmp_path / "osc"
    code, out, err = run(capsys, "build", tmp_path / "osc.hlm", "-o", exe,
                         "--keep-c", tmp_path / "c")
    assert code == 0, err
    assert exe.is_file() and (tmp_path / "c" / "model.c").is_file()
    proc = subprocess.run([str(exe), "--list"], capture_output=True, text=True)
    assert "omega = 2" in proc.stdout
    code, out, err = run(capsys, "build", tmp_path / "osc.hlm", "-o", exe)
    assert code == 0 and "cache hit" in out


def test_build_into_a_folder_or_a_missing_folder_is_a_usage_error(stub_plan, tmp_path, capsys):
    (tmp_path / "taken").mkdir()
    code, out, err = run(capsys, "build", tmp_path / "osc.hlm", "-o", tmp_path / "taken")
    assert code == cli.EXIT_USAGE
    assert err.strip() == (f"hlc build: -o {tmp_path / 'taken'}: is a folder (give the "
                           "executable's file name)")
    code, out, err = run(capsys, "build", tmp_path / "osc.hlm", "-o", tmp_path / "no" / "exe")
    assert code == cli.EXIT_USAGE
    missing = tmp_path / "no"
    assert err.strip() == f"hlc build: -o {missing / 'exe'}: folder {missing} does not exist"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken"]  # nothing left behind


def test_simulate_prints_the_summary_and_where_the_result_is(stub_plan, tmp_path, capsys):
    res = tmp_path / "r.csv"
    code, out, err = run(capsys, "simulate", tmp_path / "osc.hlm", "-o", res,
                         "--stop-time", "2", "--interval", "0.5", "-p", "omega=3")
    assert code == 0, err
    assert "done at t = 2" in out and f"result: {res}" in out
    rows = list(csv.reader(io.StringIO(res.read_text())))
    assert [float(r[0]) for r in rows[1:]] == [0, 0.5, 1.0, 1.5, 2.0]
    code, _, _ = run(capsys, "simulate", tmp_path / "osc.hlm", "-o", tmp_path / "s.csv",
                     "--stop-time", "2", "--interval", "0.5")
    other = list(csv.reader(io.StringIO((tmp_path / "s.csv").read_text())))
    col = rows[0].index("mass.s")
    assert not np.allclose([float(r[col]) for r in rows[1:]], [float(r[col]) for r in other[1:]])


def test_simulate_reports_bad_parameters_as_usage_errors(stub_plan, tmp_path, capsys):
    code, out, err = run(capsys, "simulate", tmp_path / "osc.hlm", "-o", tmp_path / "r.csv",
                         "-p", "omegaa=3")
    assert code == cli.EXIT_USAGE and "did you mean 'omega'" in err


def test_simulate_reports_solver_failures_as_e604(stub_plan, tmp_path, capsys):
    code, out, err = run(capsys, "simulate", tmp_path / "bad.hlm", "-o", tmp_path / "r.csv")
    assert code == cli.EXIT_MODEL
    assert "error[E604]" in err and "nonlinear system" in err
