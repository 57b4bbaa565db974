"""Resolution: interpolation in temperature, range errors, extrapolation, value types, SI
conversion and provenance."""

from __future__ import annotations

import math

import pytest

from hlc.kpd import KpdError, KpdUsageError, import_file, records_used, resolve, to_csv

from .conftest import write_csv

ROWS = (  # a made-up GRA with exactly representable values
    "A1,GRA,G,eta_opp,-20,0.5,0.25,0.75,1,t",
    "A1,GRA,G,eta_opp,20,1,0.5,1,1,t",
    "A1,GRA,G,T_breakout,-20,4,2,8,Nm,t",
    "A1,GRA,G,T_breakout,20,2,1,4,Nm,t",
    "A1,GRA,G,k_out,-20,3,2,4,MNm/rad,t",
    "A1,GRA,G,k_out,20,2,1,3,MNm/rad,t",
    "A1,GRA,G,i,-20,375,375,375,-,t",
    "A1,GRA,G,i,20,375,375,375,-,t",
)


@pytest.fixture
def repo(empty, tmp_path):
    import_file(empty, write_csv(tmp_path / "g.csv", *ROWS))
    return empty


def test_midpoint_between_tabulated_temperatures_is_exact(repo):
    b = resolve(repo, "A1", "G", 0.0, "nominal")
    assert b["eta_opp"].value == 0.75
    assert b["T_breakout"].value == 3.0
    assert b["k_out"].value == 2.5e6 and b["k_out"].unit == "N.m/rad"
    assert [str(k) for k in b["eta_opp"].records] == ["A1 GRA G eta_opp @ -20 degC",
                                                      "A1 GRA G eta_opp @ 20 degC"]
    assert b["eta_opp"].revision == 1 and not b["eta_opp"].extrapolated


def test_interpolation_is_linear(repo):
    assert resolve(repo, "A1", "G", 10.0)["T_breakout"].value == 2.5
    assert resolve(repo, "A1", "G", -10.0, "max")["T_breakout"].value == 7.0


def test_a_tabulated_temperature_uses_one_record(repo):
    b = resolve(repo, "A1", "G", 20.0)["eta_opp"]
    assert b.value == 1.0 and len(b.records) == 1


def test_outside_the_range_is_an_error_naming_the_range(repo):
    with pytest.raises(KpdError) as info:
        resolve(repo, "A1", "G", 30.0)
    assert str(info.value) == ("G T_breakout: temperature 30 degC is outside the tabulated "
                               "range -20 .. 20 degC (extrapolation not allowed)")


def test_extrapolation_when_allowed(repo):
    hot = resolve(repo, "A1", "G", 60.0, allow_extrapolation=True)
    assert hot["T_breakout"].value == 0.0 and hot["T_breakout"].extrapolated
    cold = resolve(repo, "A1", "G", -60.0, "min", allow_extrapolation=True)
    assert cold["T_breakout"].value == 3.0
    assert cold["i"].value == 375.0


@pytest.mark.parametrize("value_type, expected", [
    ("nominal", {"eta_opp": 0.75, "T_breakout": 3.0, "k_out": 2.5e6, "i": 375.0}),
    ("min", {"eta_opp": 0.375, "T_breakout": 1.5, "k_out": 1.5e6, "i": 375.0}),
    ("max", {"eta_opp": 0.875, "T_breakout": 6.0, "k_out": 3.5e6, "i": 375.0}),
    # worst: min efficiency, max breakout, nominal stiffness and ratio
    ("worst", {"eta_opp": 0.375, "T_breakout": 6.0, "k_out": 2.5e6, "i": 375.0}),
])
def test_value_types(repo, value_type, expected):
    b = resolve(repo, "A1", "G", 0.0, value_type)
    assert {p: x.value for p, x in b.items()} == expected
    if value_type == "worst":
        assert {p: x.column for p, x in b.items()} == {
            "eta_opp": "min", "T_breakout": "max", "k_out": "nominal", "i": "nominal"}


def test_worst_case_of_the_data_set(seeded):
    cold = resolve(seeded, "LRX-350", "GRA-I", -55.0, "worst")
    assert cold["eta_aid"].value == 0.3 and cold["T_drag_nom"].value == 9.1
    assert cold["J"].value == 0.00126 and cold["k_out"].value == pytest.approx(3.03e6)
    tl = resolve(seeded, "LRX-350", "TL-O", 20.0, "worst")
    assert tl["T_trip"].value == 90.0  # trip torques: nominal
    assert tl["backlash"].value == pytest.approx(0.3 * math.pi / 180)
    assert tl["hysteresis"].value == pytest.approx(0.05)  # inherited from TL-I, % -> 1


def test_bad_requests(repo):
    with pytest.raises(KpdUsageError, match="unknown value type 'typical'"):
        resolve(repo, "A1", "G", 0.0, "typical")
    with pytest.raises(KpdError, match="no KPD record 'H' for aircraft 'A1' in revision 1"):
        resolve(repo, "A1", "H", 0.0)


def test_records_used_lists_exactly_the_points(repo, tmp_path):
    a = resolve(repo, "A1", "G", 0.0)
    b = resolve(repo, "A1", "G", 20.0)
    import_file(repo, write_csv(tmp_path / "later.csv", "A1,GRA,G,i,20,376,376,376,-,t"))
    used = records_used(repo, [a, b])
    assert len(used) == 8 and all(r.revision == 1 for r in used)
    assert [r.nominal for r in used if r.parameter == "i"] == [375.0, 375.0]  # as of rev 1
    assert to_csv(used).count("\n") == 9
