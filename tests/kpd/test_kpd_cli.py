"""`hlc kpd ...` through `register`/`run` on a parser of our own: output, messages, exit
codes."""

from __future__ import annotations

import argparse
import subprocess
import sys

import pytest

from hlc.kpd import cli

from .conftest import write_csv


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    parser = argparse.ArgumentParser(prog="hlc")
    cli.register(parser.add_subparsers(dest="command", required=True),
                 argparse.ArgumentParser(add_help=False))
    try:
        args = parser.parse_args(["kpd", *argv])
    except SystemExit as exc:
        out = capsys.readouterr()
        return int(exc.code), out.out, out.err
    code = cli.run(args)
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture
def db(tmp_path) -> str:
    return str(tmp_path / "kpd.sqlite")


def test_revisions_and_validate_of_the_seed(capsys, db):
    code, out, err = _run(capsys, "revisions", "--db", db)
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert lines[0].split() == ["rev", "created", "(UTC)", "source", "sha256", "message"]
    assert lines[2].split()[0] == "1" and "highlift_kpd.json" in lines[2]
    assert _run(capsys, "validate", "--db", db) == (
        0, "revision 1: 676 records, 0 problem(s)\n", "")


def test_import_bad_csv_exit_1_with_located_message(capsys, db, tmp_path):
    path = write_csv(tmp_path / "bad.csv", "LRX-350,GRA,GRA-X,eta_opp,20,0.86,0.83,0.89,-,t",
                     "LRX-350,GRA,GRA-X,eta_opp,70,0.87,0.9,0.9,-,t")
    code, out, err = _run(capsys, "import", str(path), "--db", db)
    assert (code, out) == (1, "")
    assert err == f"hlc: error: {path}:3:7: min 0.9 is greater than nominal 0.87\n"
    assert "\n2 " not in _run(capsys, "revisions", "--db", db)[1]  # nothing imported


def test_import_show_diff_export(capsys, db, tmp_path):
    path = write_csv(tmp_path / "fix.csv", "LRX-350,GRA,GRA-I,eta_opp,20,0.85,0.83,0.89,-,lab")
    assert _run(capsys, "import", str(path), "--db", db, "-m", "bench test") == (
        0, f"revision 2: 0 added, 1 changed, 0 removed from {path}\n", "")
    code, out, _ = _run(capsys, "diff", "1", "2", "--db", db)
    assert (code, out) == (0, "revision 1 -> 2: 0 added, 0 removed, 1 changed\n"
                              "~ LRX-350 GRA GRA-I eta_opp @ 20 degC: 0.86 [0.83 .. 0.89] - "
                              "-> 0.85 [0.83 .. 0.89] -\n")
    code, out, _ = _run(capsys, "show", "gra", "GRA-I", "--db", db)
    row = [line.split() for line in out.splitlines() if " eta_opp " in line and " 20 " in line]
    assert code == 0 and row == [["LRX-350", "GRA-I", "eta_opp", "20", "0.85", "0.83", "0.89",
                                  "-", "2"]]
    code, out, _ = _run(capsys, "show", "GRA", "GRA-I", "-T", "0", "--value-type", "worst",
                        "--revision", "1", "--db", db)
    assert out.splitlines()[0] == "GRA at 0 degC, worst (revision 1):"
    row = [line.split() for line in out.splitlines() if " eta_opp " in line]
    assert row == [["LRX-350", "GRA-I", "eta_opp", "0.8", "1", "min", "-20,", "20", "min"]]
    out_file = tmp_path / "out.json"
    assert _run(capsys, "export", "-o", str(out_file), "--revision", "1", "--db", db)[0] == 0
    assert out_file.read_text().startswith('[\n {\n  "aircraft": "LRX-350",')
    code, out, _ = _run(capsys, "export", "--db", db)
    assert out.splitlines()[0] == "aircraft,class,name,parameter,temperature,nominal,min,max," \
                                  "unit,source"
    assert len(out.splitlines()) == 677


def test_usage_errors_exit_2(capsys, db):
    code, out, err = _run(capsys, "show", "Flap", "--db", db)
    assert code == 2 and err.startswith("hlc: error: unknown equipment class 'Flap' (known: ")
    assert _run(capsys, "diff", "1", "7", "--db", db) == (
        2, "", "hlc: error: no revision 7 (the database has revisions 1..1)\n")
    assert _run(capsys, "show", "GRA", "--value-type", "typical", "--db", db)[0] == 2
    assert _run(capsys, "frobnicate", "--db", db)[0] == 2


def test_resolution_outside_the_range_exit_1(capsys, db):
    code, out, err = _run(capsys, "show", "SteadyBearing", "SB", "-T", "90", "--db", db)
    assert code == 1
    assert err == ("hlc: error: SB J: temperature 90 degC is outside the tabulated range "
                   "-55 .. 70 degC (extrapolation not allowed)\n")
    assert _run(capsys, "show", "SteadyBearing", "SB", "-T", "90", "--extrapolate",
                "--db", db)[0] == 0


def test_validate_reports_gaps_exit_1(capsys, tmp_path):
    db = str(tmp_path / "gap.sqlite")
    path = write_csv(tmp_path / "gap.csv", "A,SteadyBearing,SB1,J,20,1e-4,1e-4,1e-4,kg m2,t",
                     "A,SteadyBearing,SB1,J,-20,1e-4,1e-4,1e-4,kg m2,t",
                     "A,SteadyBearing,SB1,T_breakout,20,0.1,0.1,0.1,Nm,t")
    assert _run(capsys, "import", str(path), "--db", db, "--no-seed")[0] == 0
    code, out, err = _run(capsys, "validate", "--db", db)
    assert (code, out) == (1, "revision 1: 3 records, 1 problem(s)\n")
    assert err == "hlc: error: A SteadyBearing SB1 T_breakout: missing at -20 degC\n"
    code, _, err = _run(capsys, "validate", "--strict", "--db", db)
    assert code == 1 and "SB1: no records of parameter w_nom" in err


def test_module_entry_point(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "hlc.kpd.cli", "kpd", "validate", "--db",
                           str(tmp_path / "m.sqlite")], capture_output=True, text=True)
    assert (proc.returncode, proc.stdout, proc.stderr) == (
        0, "revision 1: 676 records, 0 problem(s)\n", "")


def test_show_a_record_name_and_a_broken_database(capsys, db, tmp_path):
    code, out, _ = _run(capsys, "show", "TL-O", "--db", db)
    assert code == 0 and {line.split()[1] for line in out.splitlines()[2:]} == {"TL-O"}
    junk = tmp_path / "junk.sqlite"
    junk.write_text("this is not a database, it is text " * 100)
    code, out, err = _run(capsys, "revisions", "--db", str(junk))
    assert (code, out) == (1, "")
    assert err == f"hlc: error: {junk}: not a KPD database: file is not a database\n"
