"""examples/wing_line.hlm through the campaign examples/campaigns/wing_line.toml (issues 5, 6).

The drive torque of the line while it runs at nominal speed under the sizing air load must
match a quasi-static torque budget of the line (highlift.md §4: the station torques
T_air/(i_GRA*eta_GRA) through the DDGB branch, plus every element's running drag and the
efficiencies along the shaft), computed here from each case's own bound KPD parameters; cold
needs more torque than warm and the worst case more than nominal (§4.1, §4.8); no torque
limiter trips; the disconnected shaft carries no torque; the jam holds without a trip at +20 degC.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hlc.campaign.results import column, read_result_csv

pytestmark = [pytest.mark.sundials, pytest.mark.slow]

ROOT = Path(__file__).resolve().parents[2]
G_DELTA = [0, 5, 10, 15, 20, 25, 30, 35]  # highlift.md §2 flap panels: g(delta)
G = [0.15, 0.35, 0.55, 0.70, 0.82, 0.92, 0.98, 1.00]
T_REF = 22000.0  # N.m per inner-flap station at the GRA output

# The line from the wing tip to the drive, as in examples/wing_line.hlm.
OUTBOARD_TO_DRIVE = ["wtb", "j14", "j13", "ddgb2", "j12", "j11", "sb03", "j10", "j09", "ddgb1",
                     "j08", "j07", "sb02", "j06", "j05", "gb01", "j04", "j03", "sb01", "j02",
                     "j01", "stl"]


def budget(p: dict[str, float], delta: float) -> float:
    """Quasi-static drive torque [N.m] at nominal speed and flap angle `delta` [deg]."""
    t_air = T_REF * float(np.interp(delta, G_DELTA, G))
    tau = 0.0
    for el in OUTBOARD_TO_DRIVE:
        if el.startswith("ddgb"):
            k = el[-1]
            station = (p[f"air{k}.gain"] * t_air / (p[f"gra{k}.i"] * p[f"gra{k}.eta_opp"])
                       + p[f"gra{k}.T_drag_nom"] + p[f"tl{k}.T_drag_nom"])
            tau += station / (p[f"{el}.i_branch"] * p[f"{el}.eta_opp"]) + p[f"{el}.T_drag_nom"]
        elif el.startswith("j"):
            tau = tau / p[f"{el}.eta"] + p[f"{el}.T_drag_nom"]
        elif el == "gb01":
            tau = tau / (p["gb01.i"] * p["gb01.eta_opp"]) + p["gb01.T_drag_nom"]
        else:  # wtb, sb, stl: drag only
            tau += p[f"{el}.T_drag_nom"]
    return tau


@pytest.fixture(scope="module")
def campaign(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("wing_line")
    env = {**os.environ, "HLC_KPD_DB": str(d / "kpd.sqlite")}
    r = subprocess.run([sys.executable, "-m", "hlc", "campaign", "run",
                        str(ROOT / "examples" / "campaigns" / "wing_line.toml"), "-o",
                        str(d / "out"), "-j", "2", "-q"], capture_output=True, text=True,
                       env=env)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "report: " in r.stdout and (d / "out" / "report" / "report.html").is_file()
    return d / "out"


def _case(folder: Path, name: str):
    d = folder / "cases" / name
    params = json.loads((d / "params.json").read_text())
    names, data = read_result_csv(d / "result.csv")
    return params, names, data, json.loads((d / "summary.json").read_text())


@pytest.mark.parametrize("name", ["extension_20C_nominal", "extension_20C_worst",
                                  "extension_m55C_nominal", "extension_m55C_worst"])
def test_drive_torque_matches_budget(campaign: Path, name: str):
    params, names, data, summary = _case(campaign, name)
    t = data[:, 0]
    running = (t >= 1.0) & (t <= 2.0)
    assert np.all(np.abs(column(names, data, "pcu.w")[running] - 44.88) < 0.5)  # nominal speed
    delta = float(np.mean(column(names, data, "delta_flap")[running]))
    expected = budget(params, delta)
    mean = summary["figures"]["mean drive torque"]
    assert mean == pytest.approx(expected, rel=0.03), (mean, expected, delta)
    assert all(c["passed"] for c in summary["checks"]), summary["checks"]


def test_cold_and_worst_need_more_torque(campaign: Path):
    mean = {n: _case(campaign, f"extension_{n}")[3]["figures"]["mean drive torque"]
            for n in ("20C_nominal", "20C_worst", "m55C_nominal", "m55C_worst")}
    assert mean["m55C_nominal"] > 1.5 * mean["20C_nominal"]
    assert mean["20C_worst"] > mean["20C_nominal"] and mean["m55C_worst"] > mean["m55C_nominal"]


def test_disconnection_and_jam(campaign: Path):
    for name in ("disconnection_20C_nominal", "jam_20C_nominal"):
        summary = _case(campaign, name)[3]
        assert summary["status"] == "ok" and all(c["passed"] for c in summary["checks"]), name
    params, names, data, _ = _case(campaign, "disconnection_20C_nominal")
    t = data[:, 0]
    tau = column(names, data, "s05.shaft.tau")
    assert np.mean(np.abs(tau[(t > 0.9) & (t < 1.2)])) > 3  # S05 drove DS2 before the break


def test_extension_to_config_1f(tmp_path):
    """A whole extension 0 -> 8 deg (config 1+F) at +20 degC nominal: nominal speed, slow-down
    at 1 deg before the target, a stop on the FPPU within 0.02 deg; the torque at nominal
    speed follows the budget as the air load grows with the flap angle."""
    import hlc
    model = hlc.compile(ROOT / "examples" / "wing_line.hlm", cache_root=tmp_path)
    r = model.simulate(stop_time=9, interval=0.01, params={"command.delta_target": 8},
                       outputs=["drive.tau", "delta_flap", "pcu.w", "command.moving",
                                "command.delta"])
    t, w, moving = r["time"], r["pcu.w"], r["command.moving"]
    stop = t[np.argmax((moving == 0) & (t > 1))]
    assert 7.0 < stop < 8.5  # 8 deg at 1.22 deg/s (highlift.md §3.1: 7.6 s from 0 with 2 motors)
    assert abs(r["command.delta"][-1] - 8) <= 0.02 + 1e-9
    assert np.all(np.abs(w[t > stop + 0.5]) < 0.05)
    slow = (r["command.delta"] > 7.1) & (moving == 1) & (np.abs(w - 22.44) < 0.5)
    assert slow.sum() > 20  # the 50 % speed segment
    p = dict(model.parameters)
    for lo, hi in ((2.0, 3.0), (5.0, 6.0)):
        seg = (t >= lo) & (t <= hi)
        assert np.all(np.abs(w[seg] - 44.88) < 0.5)
        delta = float(np.mean(r["delta_flap"][seg]))
        expected = budget(p, delta)
        assert float(np.mean(r["drive.tau"][seg])) == pytest.approx(expected, rel=0.05), (lo, delta)
