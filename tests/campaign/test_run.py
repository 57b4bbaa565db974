"""Campaigns end to end (issue 6): model input files, KPD binding, one build, parallel runs,
resume, bit-identical rerun, Dask, bad input. On tests/campaign/models/MiniLine.hlm (fast)."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hlc.campaign.model_input import CampaignError, load
from hlc.campaign.run import run_campaign
from hlc.campaign.rerun import rerun

pytestmark = pytest.mark.sundials

MODELS = Path(__file__).parent / "models"
ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def kpd_db(tmp_path_factory) -> str:
    path = tmp_path_factory.mktemp("kpd") / "kpd.sqlite"
    os.environ["HLC_KPD_DB"] = str(path)
    yield str(path)
    os.environ.pop("HLC_KPD_DB", None)


@pytest.fixture
def campaign(tmp_path: Path) -> Path:
    """A copy of the mini campaign (model input file and topology) in tmp_path."""
    for f in ("mini.toml", "MiniLine.hlm"):
        shutil.copy(MODELS / f, tmp_path / f)
    return tmp_path / "mini.toml"


@pytest.fixture(scope="module")
def finished(tmp_path_factory, kpd_db) -> Path:
    """One complete run of the mini campaign (shared by the read-only tests)."""
    d = tmp_path_factory.mktemp("camp")
    for f in ("mini.toml", "MiniLine.hlm"):
        shutil.copy(MODELS / f, d / f)
    run_campaign(d / "mini.toml", d / "out", jobs=2, progress=False)
    return d / "out"


def _hlc(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "hlc", *args], capture_output=True, text=True,
                          cwd=cwd, env={**os.environ})


def test_run_writes_complete_folder(finished: Path):
    man = json.loads((finished / "manifest.json").read_text())
    assert man["complete"] is True and man["builds"] == 1
    assert sorted(man["cases"]) == sorted(["run_m55C_nominal", "run_m55C_worst",
                                           "run_20C_nominal", "run_20C_worst",
                                           "break_20C_nominal", "gust_20C_nominal",
                                           "jam_20C_nominal"])
    assert all(c["status"] == "ok" for c in man["cases"].values())
    for rel, digest in man["inputs"].items():  # every input copied, with its hash
        assert (finished / rel).is_file() and len(digest) == 64
    assert "inputs/mini.toml" in man["inputs"] and "inputs/model/MiniLine.hlm" in man["inputs"]
    assert "inputs/library/HighLift/Equipment/GRA.hlm" in man["inputs"]
    used = json.loads((finished / "inputs" / "kpd_records.json").read_text())
    assert {r["name"] for r in used} == {"SHAFT-ST", "JOINT", "GRA-I"}
    case = finished / "cases" / "run_m55C_worst"
    for f in ("case.json", "params.json", "provenance.json", "model", "run.sh", "result.csv",
              "result.mat", "log.txt", "summary.json"):
        assert (case / f).is_file(), f
    assert (finished / "report" / "report.html").is_file()


def test_parameters_bound_from_kpd(finished: Path):
    """Worst case at -55 degC: minimum efficiency, maximum drag; the procedure's air load."""
    worst = json.loads((finished / "cases" / "run_m55C_worst" / "params.json").read_text())
    nominal = json.loads((finished / "cases" / "run_20C_nominal" / "params.json").read_text())
    assert worst["gra.eta_opp"] == pytest.approx(0.62) and worst["gra.T_drag_nom"] == 9.1
    assert nominal["gra.eta_opp"] == pytest.approx(0.86) and nominal["s1.GJ"] == 12220.0
    brk = json.loads((finished / "cases" / "break_20C_nominal" / "params.json").read_text())
    assert brk["s1.t_fail"] == 0.4 and brk["air.table[1,2]"] == 4000.0
    gust = json.loads((finished / "cases" / "gust_20C_nominal" / "params.json").read_text())
    assert gust["air.useAngle"] == 0.0 and gust["air.table[2,1]"] == 0.4
    prov = json.loads((finished / "cases" / "run_m55C_worst" / "provenance.json").read_text())
    assert prov["gra.eta_opp"].startswith("kpd GRA-I.eta_opp min at -55 degC, revision 1")


def test_figures_and_checks(finished: Path):
    def summary(name):
        return json.loads((finished / "cases" / name / "summary.json").read_text())
    cold, warm = summary("run_m55C_nominal"), summary("run_20C_nominal")
    assert cold["figures"]["mean drive torque"] > 1.3 * warm["figures"]["mean drive torque"]
    assert summary("run_m55C_worst")["figures"]["mean drive torque"] > \
        cold["figures"]["mean drive torque"]
    for name in ("break_20C_nominal", "gust_20C_nominal", "jam_20C_nominal", "run_20C_worst"):
        assert all(c["passed"] for c in summary(name)["checks"]), name


def test_case_folder_alone_reproduces(finished: Path, tmp_path: Path):
    src = finished / "cases" / "jam_20C_nominal"
    dst = shutil.copytree(src, tmp_path / "alone")
    (dst / "result.csv").unlink()
    subprocess.run(["sh", str(dst / "run.sh")], check=True, capture_output=True)
    assert (dst / "result.csv").read_bytes() == (src / "result.csv").read_bytes()


def test_rerun_from_copied_folder_is_bit_identical(finished: Path, tmp_path: Path):
    copy = shutil.copytree(finished, tmp_path / "moved")
    results = rerun(copy)
    assert len(results) == 7 and all(r.identical for r in results)
    r = _hlc("campaign", "rerun", str(copy))
    assert r.returncode == 0 and "7 of 7 case(s) bit-identical" in r.stdout
    man = json.loads((copy / "manifest.json").read_text())
    man["cases"]["run_20C_nominal"]["files"]["result.csv"] = "0" * 64
    (copy / "manifest.json").write_text(json.dumps(man))
    r = _hlc("campaign", "rerun", str(copy))
    assert r.returncode == 1 and "run_20C_nominal: DIFFERENT: result.csv" in r.stdout


def _killed_after_first_case(campaign: Path, out: Path) -> dict:
    """Run the campaign in a process, SIGKILL it (and its case processes) as soon as one case
    is done, and return the manifest it left."""
    proc = subprocess.Popen([sys.executable, "-m", "hlc", "campaign", "run", str(campaign),
                             "-o", str(out), "-j", "1", "-q"], env={**os.environ},
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    def finished_cases() -> int:
        try:
            man = json.loads((out / "manifest.json").read_text())
        except (OSError, ValueError):
            return 0
        return sum(c["status"] == "ok" for c in man["cases"].values())
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not finished_cases():
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    return json.loads((out / "manifest.json").read_text())


def test_resume_after_killed_run(campaign: Path, kpd_db):
    out = campaign.parent / "out"
    # The mini cases take 10-150 ms: on a loaded machine the whole run can be over before the
    # kill lands. Then the run is repeated with cases 4x as long (bounded), until it is caught
    # in the middle -- the state this test is about.
    stop_time = 0.6
    for _ in range(4):
        man = _killed_after_first_case(campaign, out)
        done_before = {n for n, c in man["cases"].items() if c["status"] == "ok"}
        if len(done_before) < 7:
            break
        shutil.rmtree(out)
        longer = stop_time * 4
        campaign.write_text(campaign.read_text().replace(f"stop_time = {stop_time}",
                                                         f"stop_time = {longer}"))
        stop_time = longer
    assert man["complete"] is False
    assert 1 <= len(done_before) < 7
    report = run_campaign(campaign, out, jobs=2, progress=False, report=False)
    assert set(report.kept) >= done_before and len(report.kept) + len(report.ran) == 7
    man = json.loads((out / "manifest.json").read_text())
    assert man["complete"] is True and all(c["status"] == "ok" for c in man["cases"].values())


def test_resume_redoes_damaged_cases(campaign: Path, kpd_db):
    out = campaign.parent / "out"
    run_campaign(campaign, out, jobs=2, progress=False, report=False)
    (out / "cases" / "jam_20C_nominal" / "summary.json").unlink()
    with (out / "cases" / "run_20C_worst" / "result.csv").open("a") as f:
        f.write("1,2,3\n")
    report = run_campaign(campaign, out, jobs=2, progress=False, report=False)
    assert sorted(report.ran) == ["jam_20C_nominal", "run_20C_worst"]
    assert len(report.kept) == 5


def test_twenty_cases_one_build(campaign: Path, kpd_db, monkeypatch):
    import hlc.driver
    head = campaign.read_text().split("[[procedure]]")[0]
    campaign.write_text(head + '[[procedure]]\nname = "sweep"\nstop_time = 0.1\n'
                        'temperature = [-55, -20, 0, 20, 70]\n'
                        'value_type = ["nominal", "min", "max", "worst"]\n')
    calls = []
    real = hlc.driver.build_model
    monkeypatch.setattr(hlc.driver, "build_model", lambda *a, **k: calls.append(a) or real(*a, **k))
    report = run_campaign(campaign, campaign.parent / "out", jobs=2, progress=False,
                          report=False)
    assert len(report.ran) == 20 and len(calls) == 1 and not report.failed
    inodes = {(campaign.parent / "out" / "cases" / n / "model").stat().st_ino for n in report.ran}
    assert len(inodes) == 1  # one executable, hard-linked into every case


def test_dask_local_cluster(campaign: Path, kpd_db):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        report = run_campaign(campaign, campaign.parent / "out", scheduler=cluster.scheduler_address,
                              progress=False, report=False)
    assert len(report.ran) == 7 and not report.failed
    man = json.loads((campaign.parent / "out" / "manifest.json").read_text())
    assert man["complete"] is True


def test_init_round_trip(tmp_path: Path, kpd_db):
    out = tmp_path / "c.toml"
    r = _hlc("campaign", "init", "--aircraft", "LRX-350", "--topology",
             str(MODELS / "MiniLine.hlm"), "-o", str(out))
    assert r.returncode == 0, r.stderr
    mi = load(out)
    assert {k: (e.equipment_class, e.kpd) for k, e in mi.equipment.items()} == {
        "s1": ("Shaft", "SHAFT-ST"), "j1": ("Joint", "JOINT"), "gra": ("GRA", "GRA-I")}
    assert mi.topology.resolve() == (MODELS / "MiniLine.hlm").resolve()
    assert mi.kpd_revision == 1 and mi.procedures[0].temperatures == (20.0,)
    assert "eta_opp = 0.86" in out.read_text()
    assert _hlc("campaign", "init", "--aircraft", "LRX-350", "--topology",
                str(MODELS / "MiniLine.hlm"), "-o", str(out)).returncode == 1  # exists


@pytest.mark.parametrize("edit, message", [
    (("[defaults]", "[defaults\n"), "mini.toml:16: malformed TOML: Expected ']' at the end of a table declaration"),
    (('equipment = "s1", time = 0.4', 'equipment = "s9", time = 0.4'),
     "procedure 'break': fault on unknown equipment 's9' (not in [equipment])"),
    (('temperature = 20\nair_loads', 'temperature = 90\nair_loads'),
     "equipment 'gra' (KPD 'GRA-I') at 90 degC: GRA-I J: temperature 90 degC is outside the "
     "tabulated range -55 .. 70 degC (extrapolation not allowed)"),
    (('name = "jam"', 'name = "jam"\nparameters = { "gra.nope" = 1 }'),
     "procedure 'jam': the model has no parameter 'gra.nope'"),
    (('signals = ["sensor.tau"', 'signals = ["sensor.nope", "sensor.tau"'),
     "signal 'sensor.nope' is not a variable of the model"),
    (('value_type = ["nominal", "worst"]', 'value_type = ["nominal", "best"]'),
     "mini.toml:26: procedure[0].value_type: unknown value type 'best'"),
    (('gra = { class = "GRA", kpd = "GRA-I" }', 'gra = { class = "GRA", kpd = "GRA-X" }'),
     "no KPD record 'GRA-X'"),
])
def test_bad_input_is_located_and_writes_nothing(campaign: Path, kpd_db, edit, message):
    text = campaign.read_text()
    assert edit[0] in text
    campaign.write_text(text.replace(edit[0], edit[1], 1))
    out = campaign.parent / "out"
    r = _hlc("campaign", "run", str(campaign), "-o", str(out), "-q")
    assert r.returncode == 1, r.stdout + r.stderr
    assert message in r.stderr and "Traceback" not in r.stderr
    assert not out.exists()


def test_unwritable_output_folder(campaign: Path, kpd_db):
    blocker = campaign.parent / "file"
    blocker.write_text("")
    r = _hlc("campaign", "run", str(campaign), "-o", str(blocker / "out"), "-q")
    assert r.returncode == 1 and "cannot write to output folder" in r.stderr
    with pytest.raises(CampaignError, match="not empty and holds no campaign"):
        (campaign.parent / "junk").mkdir()
        (campaign.parent / "junk" / "x").write_text("")
        run_campaign(campaign, campaign.parent / "junk", progress=False)
