"""`[build] artifact = "fmu"` in a model input file: an FMU of every test case, whose
parameters (KPD-bound, command, faults) are those the case's executable run uses."""

from __future__ import annotations

import json
import shutil
import subprocess

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from hlc.campaign.model_input import CampaignError, load
from hlc.campaign.run import run_campaign
from fmu.conftest import ROOT
from fmu.fmutools import worst_mismatch

MINI = ROOT / "tests" / "campaign" / "models"


@pytest.fixture
def campaign(tmp_path, monkeypatch):
    monkeypatch.setenv("HLC_KPD_DB", str(tmp_path / "kpd.sqlite"))
    for f in ("mini.toml", "MiniLine.hlm"):
        shutil.copy(MINI / f, tmp_path / f)
    return tmp_path / "mini.toml"


def test_every_case_gets_its_fmu(toolchain, campaign):
    with campaign.open("a") as f:
        f.write('\n[build]\nartifact = "fmu"\nfmi = 2\nkind = "both"\n')
    out = campaign.parent / "out"
    r = run_campaign(campaign, out, progress=False, report=False)
    assert r.artifact == "fmu" and len(r.ran) > 0  # the CLI says "N FMU(s) written"
    man = json.loads((out / "manifest.json").read_text())
    assert man["complete"] and man["fmu"]["kind"] == "both" and "bin/MiniLine.fmu" in man["fmu"]
    case = out / "cases" / "break_20C_nominal"
    fmu = case / "MiniLine.fmu"
    assert set(man["cases"]) == {p.name for p in (out / "cases").iterdir()}
    assert all((out / "cases" / n / "MiniLine.fmu").is_file() for n in man["cases"])
    assert validate_fmu(str(fmu)) == []
    params = json.loads((case / "params.json").read_text())
    md = read_model_description(str(fmu))
    starts = {v.name: v.start for v in md.modelVariables if v.causality == "parameter"}
    assert all(float(starts[k]) == pytest.approx(v) for k, v in params.items())
    assert md.defaultExperiment.stopTime == "0.6" and md.defaultExperiment.stepSize == "0.01"
    # the case's executable run and its FMU (no start values applied by FMPy: the binary
    # reads resources/parameters.json) agree: the disconnection at 0.4 s included
    proc = subprocess.run(["sh", "run.sh"], cwd=case, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    ref = np.genfromtxt(case / "result.csv", delimiter=",", names=True, deletechars="")
    names = ["sensor.tau", "flap.w", "s1.shaft.tau"]
    res = simulate_fmu(str(fmu), output=names)
    err, name, at = worst_mismatch(ref, res, names)
    assert err < 1e-4, f"{name} at t = {at}: {err:.2e} of its range"
    assert np.max(np.abs(ref["s1.shaft.tau"][ref["time"] > 0.5])) < 0.5  # the shaft broke


@pytest.mark.parametrize("table,message", [
    ('artifact = "zip"', "build.artifact: unknown artifact 'zip' (use executable or fmu)"),
    ('artifact = "executable"\nfmi = 3', 'build.fmi: goes with artifact = "fmu"'),
    ('artifact = "fmu"\nfmi = 3\nkind = "hybrid"', "build.kind: 'hybrid' is not cs, me or both"),
    ('artifact = "fmu"\nversion = 2', "build.version: unknown key"),
])
def test_bad_build_tables_are_located(campaign, table, message):
    with campaign.open("a") as f:
        f.write(f"\n[build]\n{table}\n")
    with pytest.raises(CampaignError) as info:
        load(campaign)
    assert message in str(info.value) and "mini.toml:" in str(info.value)
