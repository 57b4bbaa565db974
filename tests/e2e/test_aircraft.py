"""examples/aircraft.hlm (issue 7, in progress): the LRX-350 topology of highlift.md §1 --
150 equipment instances of the right classes and KPD records, balanced, built, initialized and
at rest with both wings identical until the drive starts. (The seed campaign's behaviour is
not tested yet: see the issue.)"""

from __future__ import annotations

import collections
from pathlib import Path

import numpy as np
import pytest

import hlc
from hlc.campaign.init import equipment_of
from hlc.driver import front_end

ROOT = Path(__file__).resolve().parents[2]
AIRCRAFT = ROOT / "examples" / "aircraft.hlm"


def test_topology_has_every_instance_of_highlift_md():
    eq = equipment_of(front_end(AIRCRAFT).flat)
    assert len(eq) == 150  # 8 PCU + 2 x 71 (highlift.md §1.5)
    per_class = collections.Counter(cls for _, cls in eq.values())
    assert per_class == {"Joint": 60, "Shaft": 30, "SteadyBearing": 14, "TorqueLimiter": 10,
                         "DDGB": 8, "GRA": 8, "POB": 4, "Gearbox": 4, "PPU": 3, "ADGB": 2,
                         "ElectricMotor": 2, "WTB": 2, "HydraulicMotor": 2, "DGB": 1}
    kpd = {name: k for name, (k, _) in eq.items()}
    assert kpd["l_s07"] == "SHAFT-ST" and kpd["l_s08"] == "SHAFT-AL"
    assert kpd["r_tl3"] == "TL-O" and kpd["r_gra2"] == "GRA-I" and kpd["stl_r"] == "STL"
    assert kpd["l_emb"] == "EMB" and kpd["vdhm2"] == "VDHM"
    for name in eq:  # the right wing mirrors the left, instance by instance
        if name.startswith("l_"):
            assert eq["r_" + name[2:]] == eq[name]


@pytest.mark.sundials
@pytest.mark.slow
def test_builds_and_rests_symmetric_before_the_command(tmp_path):
    model = hlc.compile(AIRCRAFT, cache_root=tmp_path)
    r = model.simulate(stop_time=0.2, interval=0.01,
                       outputs=["fppu.y", "l_appu.y", "r_appu.y", "drive_tau", "monitor.tripped",
                                "pob1.f", "l_gra1.flange_b.phi", "r_gra1.flange_b.phi"])
    assert np.all(r["fppu.y"] == 0) and np.all(r["drive_tau"] == 0)
    assert np.all(r["l_appu.y"] == r["r_appu.y"]) and not np.any(r["monitor.tripped"])
    assert np.all(r["l_gra1.flange_b.phi"] == r["r_gra1.flange_b.phi"])
    assert r["pob1.f"][0] == pytest.approx(1.0)  # the POBs hold until the command
