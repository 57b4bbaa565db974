"""Importers: the data-set format (composites, inheritance, reference speeds, errors), the flat
JSON format and export -> import round trips."""

from __future__ import annotations

import json

import pytest

from hlc.kpd import KpdError, import_file, open_repository, parse_bytes, to_csv, to_json
from hlc.kpd.repository import seed_bytes


def _dataset(params: dict, type_name: str = "DDGB", extra: dict | None = None) -> bytes:
    obj = {"_meta": {"aircraft": "XR-1 (test)"}, type_name: {"desc": "", "params": params}}
    obj.update(extra or {})
    return json.dumps(obj).encode()


def _all_t(nom, lo, hi, temps=("-20", "20")):
    return {t: [nom, lo, hi] for t in temps}


def test_composite_values_give_two_parameters():
    recs = parse_bytes(_dataset({"J main / branch [kg m2]": _all_t("2.5e-3 / 1.0e-3",
                                                                    "2e-3 / 0.9e-3",
                                                                    "3e-3 / 1.1e-3")}),
                       "d.json", source="d.json")
    got = {(r.parameter, r.temperature): (r.nominal, r.min, r.max, r.unit) for r in recs}
    assert got == {("J_main", -20.0): (2.5e-3, 2e-3, 3e-3, "kg m2"),
                   ("J_main", 20.0): (2.5e-3, 2e-3, 3e-3, "kg m2"),
                   ("J_branch", -20.0): (1e-3, 0.9e-3, 1.1e-3, "kg m2"),
                   ("J_branch", 20.0): (1e-3, 0.9e-3, 1.1e-3, "kg m2")}
    assert {r.aircraft for r in recs} == {"XR-1"}
    assert {r.source for r in recs} == {'d.json: DDGB "J main / branch [kg m2]"'}


def test_reference_speed_in_a_label_gives_the_speed_record():
    recs = parse_bytes(_dataset({"T_drag nominal (268 rpm) [Nm]": _all_t(1, 0.8, 1.25)},
                                "GRA-I"), "d.json", source="d.json")
    assert sorted((r.parameter, r.nominal, r.unit) for r in recs if r.temperature == 20) == [
        ("T_drag_nom", 1.0, "Nm"), ("w_nom", 268.0, "rpm")]


def test_inheritance_copies_what_the_type_does_not_define(seeded):
    tlo = {r.parameter: r for r in seeded.records(name="TL-O") if r.temperature == 20}
    tli = {r.parameter: r for r in seeded.records(name="TL-I") if r.temperature == 20}
    assert set(tlo) == set(tli)
    assert tlo["T_trip"].nominal == 90.0 and tli["T_trip"].nominal == 130.0
    assert tlo["k"].nominal == tli["k"].nominal == 15000.0
    assert tlo["k"].source == 'highlift_kpd.json: TL-I "k below trip [Nm/rad]" (inherited by TL-O)'


@pytest.mark.parametrize("params, type_name, message", [
    ({"J main / branch [kg m2]": _all_t(1.0, 1.0, 1.0)}, "DDGB",
     'd.json:DDGB."J main / branch [kg m2]"."-20":nominal: expected 2 value(s) '
     "(J_main / J_branch), found 1.0"),
    ({"eta_opp branch [-]": _all_t("x", 1, 1)}, "DDGB",
     'd.json:DDGB."eta_opp branch [-]"."-20":nominal: not a number: \'x\''),
    ({"colour [-]": _all_t(1, 1, 1)}, "DDGB",
     'd.json:DDGB."colour [-]": unknown KPD label \'colour\' of class DDGB'),
    ({"i_branch [furlong]": _all_t(1, 1, 1)}, "DDGB",
     'd.json:DDGB."i_branch [furlong]": unknown unit \'furlong\' in label'),
    ({"i_branch [-]": _all_t(1.6, 1.7, 1.6)}, "DDGB",
     'd.json:DDGB."i_branch [-]"."-20":min: min 1.7 is greater than nominal 1.6'),
    ({"i_branch [Nm]": _all_t(1, 1, 1)}, "DDGB",
     'd.json:DDGB."i_branch [Nm]"."-20":unit: unit mismatch: \'Nm\' is a torque unit, '
     "DDGB.i_branch is in 1 (dimensionless)"),
    ({"(other KPD as X)": _all_t("=X", "=X", "=X")}, "TL-O",
     'd.json:TL-O."(other KPD as X)": inherits from unknown type \'X\''),
    ({"i [-]": _all_t(1, 1, 1)}, "FLAP", "d.json:FLAP: unknown KPD type 'FLAP' (known: "),
])
def test_data_set_errors_are_located(params, type_name, message):
    with pytest.raises(KpdError) as info:
        parse_bytes(_dataset(params, type_name), "d.json", source="d.json")
    assert str(info.value.problems[0]).startswith(message)


def test_inheritance_from_another_class_is_rejected():
    data = _dataset({"(other)": _all_t("=GB", "=GB", "=GB")}, "TL-O",
                    {"GB": {"params": {"i [-]": _all_t(1, 1, 1)}}})
    with pytest.raises(KpdError, match="inherits from 'GB' of another class"):
        parse_bytes(data, "d.json", source="d.json")


def test_flat_json_errors_name_index_and_key(seeded, tmp_path):
    path = tmp_path / "r.json"
    good = {"aircraft": "A", "class": "GRA", "name": "G", "parameter": "i", "temperature": 20,
            "nominal": 375, "min": 375, "max": 375, "unit": "1", "source": "s"}
    path.write_text(json.dumps([good, dict(good, temperature=70, nominal="375"),
                                {k: v for k, v in good.items() if k != "unit"}]))
    with pytest.raises(KpdError) as info:
        import_file(seeded, path)
    assert [str(p) for p in info.value.problems] == [
        f"{path}:[2]:unit: missing key 'unit'"]
    path.write_text(json.dumps([good, dict(good, nominal=True)]))
    with pytest.raises(KpdError) as info:
        import_file(seeded, path)
    assert [str(p) for p in info.value.problems] == [
        f"{path}:[1]:nominal: nominal is not a number: True"]
    assert seeded.head() == 1


def test_invalid_json_is_located(seeded, tmp_path):
    path = tmp_path / "r.json"
    path.write_text('[{"a": 1,\n  }]')
    with pytest.raises(KpdError) as info:
        import_file(seeded, path)
    assert str(info.value) == f"{path}:2:3: invalid JSON: Expecting property name enclosed " \
                              "in double quotes"


@pytest.mark.parametrize("fmt", ["csv", "json"])
def test_export_import_round_trip_is_identical(seeded, tmp_path, fmt):
    write = to_csv if fmt == "csv" else to_json
    text = write(seeded.records())
    path = tmp_path / f"all.{fmt}"
    path.write_text(text)
    with open_repository(tmp_path / "copy.sqlite", seed=False) as copy:
        import_file(copy, path)
        assert copy.records() == seeded.records()
        assert write(copy.records()) == text


def test_importing_the_data_set_file_equals_the_seed(empty, seeded, tmp_path):
    path = tmp_path / "highlift_kpd.json"
    path.write_bytes(seed_bytes())
    import_file(empty, path)
    assert empty.records() == seeded.records()
