"""The seed campaign examples/campaigns/seed.toml on examples/aircraft.hlm (issue 7), shortened.

The campaign file itself runs here, with only its times shortened for CI: every extension stops
at 3 s (the drive has started, the air load is fully applied and the line runs at nominal
speed from 1 s on), and the L-S07 disconnection comes at 1.5 s instead of 6 s (the
disconnection cases stop at 3.6 s; every figure and check window of a fault procedure moves
with the fault). What is asserted is the seed's behaviour (highlift.md §4):
- the drive torque grows as the temperature falls (+20 -> -20 -> -55 degC), the worst case
  needs more than the nominal at every temperature, and at +20 degC the torque oscillates
  more than at -55 degC;
- nominal runs trip no torque limiter and no monitor, L/R asymmetry stays below 0.05 deg, and
  the torque decreases outboard along the wing;
- at +20 degC the freed outer flap blows back, the asymmetry monitor trips (4 deg), both WTBs
  engage and the PCU shuts down; at -55 degC the flap holds and the monitor has not tripped
  while the intact side travels on;
- on the green hydraulic system alone (TP-04) the drive runs at half speed with motor 1 still
  at 6000 rpm.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
import tomli_w

from hlc.campaign.results import column, read_result_csv

pytestmark = [pytest.mark.sundials, pytest.mark.slow]

ROOT = Path(__file__).resolve().parents[2]
SEED = ROOT / "examples" / "campaigns" / "seed.toml"
EXTENSION_STOP = 3.0
BREAK, DISCONNECTION_STOP = 1.5, 3.6
PPU_PER_FLAP = 8.43  # PPU degrees per flap degree (HighLift.Control.AsymmetryMonitor)


def shortened(seed: dict) -> dict:
    """The seed campaign with CI durations: see the module docstring."""
    seed["campaign"]["topology"] = str(ROOT / "examples" / "aircraft.hlm")
    procedures = []
    for proc in seed["procedure"]:
        if proc["name"] == "extension":
            proc["stop_time"] = EXTENSION_STOP
        elif proc["name"] == "disconnection":
            shift = BREAK - proc["faults"][0]["time"]
            proc["faults"][0]["time"] = BREAK
            proc["stop_time"] = DISCONNECTION_STOP
            for m in proc["figures"] + proc["checks"]:
                for key in ("after", "before"):
                    if key in m:
                        m[key] += shift
        elif proc["name"] == "single_hydraulic":
            proc["stop_time"], proc["temperature"] = EXTENSION_STOP, 20
        else:  # jam (needs the load of a later flap angle) and dfs (16 s): not run here
            continue
        procedures.append(proc)
    seed["procedure"] = procedures
    seed["report"]["plot"] = [p for p in seed["report"]["plot"]
                              if p["name"] not in ("jam_tl3", "dfs_offset")]
    return seed


@pytest.fixture(scope="module")
def campaign(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("seed")
    toml = d / "seed.toml"
    toml.write_text(tomli_w.dumps(shortened(tomllib.loads(SEED.read_text()))))
    env = {**os.environ, "HLC_KPD_DB": str(d / "kpd.sqlite")}
    r = subprocess.run([sys.executable, "-m", "hlc", "campaign", "run", str(toml), "-o",
                        str(d / "out"), "-j", "2", "-q"], capture_output=True, text=True,
                       env=env)
    assert r.returncode == 0, r.stdout + r.stderr
    report = d / "out" / "report" / "report.html"
    assert f"report: {report}" in r.stdout and report.is_file()
    return d / "out"


def summary(folder: Path, case: str) -> dict:
    return json.loads((folder / "cases" / case / "summary.json").read_text())


def figure(folder: Path, case: str, name: str) -> float:
    return summary(folder, case)["figures"][name]


def result(folder: Path, case: str, signal: str) -> tuple[np.ndarray, np.ndarray]:
    names, data = read_result_csv(folder / "cases" / case / "result.csv")
    return data[:, 0], column(names, data, signal)


TEMPERATURES = ["20C", "m20C", "m55C"]  # warm to cold


@pytest.mark.parametrize("value_type", ["nominal", "worst"])
@pytest.mark.parametrize("stat", ["peak drive torque", "mean drive torque"])
def test_drive_torque_grows_as_the_temperature_falls(campaign, value_type, stat):
    values = [figure(campaign, f"extension_{t}_{value_type}", stat) for t in TEMPERATURES]
    assert values[0] < values[1] < values[2], values
    # highlift.md §4.1 at full load: -55 degC needs ~2x the +20 degC torque
    assert values[2] > 1.6 * values[0], values


@pytest.mark.parametrize("temperature", TEMPERATURES)
def test_worst_case_exceeds_nominal(campaign, temperature):
    for stat in ("peak drive torque", "mean drive torque"):
        nominal = figure(campaign, f"extension_{temperature}_nominal", stat)
        worst = figure(campaign, f"extension_{temperature}_worst", stat)
        assert worst > 1.05 * nominal, (stat, nominal, worst)


def test_warm_torque_oscillates_more_than_cold(campaign):
    warm = figure(campaign, "extension_20C_nominal", "drive torque ripple")
    cold = figure(campaign, "extension_m55C_nominal", "drive torque ripple")
    assert warm > 3 * cold, (warm, cold)


@pytest.mark.parametrize("case", [f"extension_{t}_{v}" for t in TEMPERATURES
                                  for v in ("nominal", "worst")])
def test_nominal_runs_trip_nothing_and_stay_symmetric(campaign, case):
    s = summary(campaign, case)
    assert s["status"] == "ok"
    failed = [c["name"] for c in s["checks"] if not c["passed"]]
    assert not failed  # every STL and TL nominal, no monitor trip, asymmetry < 0.05 deg
    assert s["figures"]["max asymmetry"] < 0.05
    t, moving = result(campaign, case, "command.moving")
    assert moving[-1] == 1  # still extending at the end of the shortened run


@pytest.mark.parametrize("case", [f"extension_{t}_{v}" for t in TEMPERATURES
                                  for v in ("nominal", "worst")])
def test_symmetric_extensions_are_exactly_symmetric(campaign, case):
    # mirror-symmetric parameters: the KLU solver keeps the wings' trajectories the same bits
    # (runtime/src/mirror.c), so every switching element switches on both wings in one event
    assert figure(campaign, case, "max asymmetry") == 0.0
    for shaft in ("s01", "s07", "s15"):
        _, left = result(campaign, case, f"l_{shaft}.shaft.tau")
        _, right = result(campaign, case, f"r_{shaft}.shaft.tau")
        assert np.array_equal(left, right), shaft
    _, left = result(campaign, case, "l_appu.y")
    _, right = result(campaign, case, "r_appu.y")
    assert np.array_equal(left, right) and left[-1] > 1.0


@pytest.mark.parametrize("case", [f"extension_{t}_{v}" for t in TEMPERATURES
                                  for v in ("nominal", "worst")])
@pytest.mark.parametrize("wing", ["L", "R"])
def test_torque_decreases_outboard(campaign, case, wing):
    shafts = ["S01", "S05", "S07", "S12", "S15"]  # root to tip
    torques = [abs(figure(campaign, case, f"{wing}-{s} torque")) for s in shafts]
    assert all(a > b for a, b in zip(torques, torques[1:])), torques
    assert torques[-1] < 0.02 * torques[0]  # beyond DS4 only the WTB and APPU drag


def test_warm_disconnection_blows_back_trips_and_stops(campaign):
    case = "disconnection_20C_nominal"
    s = summary(campaign, case)
    assert all(c["passed"] for c in s["checks"]), s["checks"]  # S07 free, WTBs on, PCU off
    f = s["figures"]
    assert f["L-APPU min after the break"] < f["L-APPU at the break"] - 5.0  # moves back
    t_trip = f["monitor trip time"]
    assert BREAK < t_trip < BREAK + 2.0
    t, asym = result(campaign, case, "asymmetry")
    assert np.max(np.abs(asym[t <= t_trip])) > 4.0  # the threshold, before the trip
    assert f["L-WTB applied at"] == pytest.approx(t_trip, abs=0.01)
    # the intact side stops: the FPPU stands still over the last 0.2 s
    t, fppu = result(campaign, case, "fppu.y")
    assert np.ptp(fppu[t >= DISCONNECTION_STOP - 0.2]) < 0.05
    t, r_appu = result(campaign, case, "r_appu.y")
    assert np.ptp(r_appu[t >= DISCONNECTION_STOP - 0.2]) < 0.05


def test_cold_disconnection_holds_and_is_not_detected_yet(campaign):
    case = "disconnection_m55C_nominal"
    f = summary(campaign, case)["figures"]
    assert f["L-APPU min after the break"] > f["L-APPU at the break"] - 0.1  # holds
    assert f["monitor trip time"] is None  # not tripped by the end of the shortened run
    # the intact side has travelled on at nominal speed: 1.22 flap deg/s (highlift.md §4.5)
    t, r_appu = result(campaign, case, "r_appu.y")
    travel = (np.interp(DISCONNECTION_STOP, t, r_appu) - np.interp(BREAK, t, r_appu))
    assert travel / PPU_PER_FLAP == pytest.approx(1.22 * (DISCONNECTION_STOP - BREAK), rel=0.2)
    assert 0.5 * 4.0 < f["final asymmetry"] < 4.0


def test_single_hydraulic_system_runs_at_half_speed(campaign):
    def fppu_rate(case: str) -> float:
        t, y = result(campaign, case, "fppu.y")
        window = (t >= 1.5) & (t <= EXTENSION_STOP)
        return float(np.polyfit(t[window], y[window], 1)[0])

    single = "single_hydraulic_20C_nominal"
    assert fppu_rate(single) == pytest.approx(fppu_rate("extension_20C_nominal") / 2, rel=0.03)
    assert figure(campaign, single, "VDHM1 speed") == pytest.approx(6000 * 2 * np.pi / 60,
                                                                   rel=0.01)
    s = summary(campaign, single)
    assert all(c["passed"] for c in s["checks"]), s["checks"]  # VDHM2 held by POB2


def test_the_drive_slows_down_and_stops_at_full(tmp_path):
    # The extension at -20 degC through the slow-down and the stop at FULL (27.4 s), which the
    # shortened runs above never reach: KLU refactoring with pivots kept from before an event
    # once made the Newton iteration fail right there (CV_CONV_FAILURE at 27.44 s).
    seed = tomllib.loads(SEED.read_text())
    seed["campaign"]["topology"] = str(ROOT / "examples" / "aircraft.hlm")
    ext = next(p for p in seed["procedure"] if p["name"] == "extension")
    ext.update(temperature=-20, value_type="nominal", stop_time=30.0)
    seed["procedure"] = [ext]
    seed["report"]["plot"] = []
    toml = tmp_path / "stop.toml"
    toml.write_text(tomli_w.dumps(seed))
    env = {**os.environ, "HLC_KPD_DB": str(tmp_path / "kpd.sqlite")}
    r = subprocess.run([sys.executable, "-m", "hlc", "campaign", "run", str(toml), "-o",
                        str(tmp_path / "out"), "-q"], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stdout + r.stderr
    case = "extension_m20C_nominal"
    assert summary(tmp_path / "out", case)["status"] == "ok"
    t, moving = result(tmp_path / "out", case, "command.moving")
    stopped = t[np.flatnonzero(moving == 1)[-1] + 1]
    assert 25.0 < stopped < 29.0  # FULL reached (seed: 0 -> FULL in ~27 s at -20 degC)
    t, w = result(tmp_path / "out", case, "vdhm1.w")
    assert abs(w[-1]) < 0.01 * np.max(np.abs(w))  # the motors stand still at the end
