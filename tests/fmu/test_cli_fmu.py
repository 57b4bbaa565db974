"""`hlc fmu` on the command line: outputs, located errors and exit codes, and model texts that
must not break the generated C or the XML."""

from __future__ import annotations

import zipfile

from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from hlc.cli import run
from fmu.conftest import MODELS

WEIRD_DESCRIPTION = 'A <model> & "quoted" */ %s %n ??= desc'


def test_writes_the_fmu_it_names(toolchain, tmp_path, capsys):
    out = tmp_path / "li.fmu"
    assert run(["fmu", str(MODELS / "LoadedInertia.hlm"), "--fmi", "3", "-o", str(out)]) == 0
    assert f"FMI 3.0 co-simulation -> {out}" in capsys.readouterr().out
    assert read_model_description(str(out)).fmiVersion == "3.0"


def test_bad_usage_exits_2(tmp_path, capsys):
    model = str(MODELS / "LoadedInertia.hlm")
    assert run(["fmu", model, "--fmi", "4"]) == 2
    assert run(["fmu", model, "--kind", "hybrid"]) == 2
    assert run(["fmu", model, "-o", str(tmp_path / "x.zip")]) == 2
    assert "must end in .fmu" in capsys.readouterr().err
    assert run(["fmu", str(tmp_path / "missing.hlm")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_model_problems_exit_1_with_a_diagnostic(tmp_path, capsys):
    assert run(["fmu", str(MODELS / "NoState.hlm"), "-o", str(tmp_path / "n.fmu")]) == 1
    err = capsys.readouterr().err
    assert "error[E501]" in err and "`NoState` has no continuous states" in err
    assert "Traceback" not in err and not (tmp_path / "n.fmu").exists()


def test_texts_cannot_break_the_c_or_the_xml(toolchain, tmp_path):
    out = tmp_path / "w.fmu"
    assert run(["fmu", str(MODELS / "Weird.hlm"), "--kind", "both", "-o", str(out)]) == 0
    assert validate_fmu(str(out)) == []
    md = read_model_description(str(out))
    assert md.description == WEIRD_DESCRIPTION
    by = {v.name: v for v in md.modelVariables}
    assert by["k"].description == "gain </Real> & <![CDATA[ x ]]>"
    assert by["x"].description == "state ]]> %s \\ end"
    with zipfile.ZipFile(out) as zf:
        c = zf.read("sources/model.c").decode()
    assert r'"A <model> & \"quoted\" */ %s %n \?\?= desc"' in c  # one escaped literal
    res = simulate_fmu(str(out), stop_time=1.0, output=["x"])  # and the binary runs
    assert abs(res["x"][-1] - 0.36787944) < 1e-5
