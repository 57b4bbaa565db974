"""Constraints: what the checks and the SQL schema reject, and that a rejected import writes
nothing."""

from __future__ import annotations

import sqlite3

import pytest

from hlc.kpd import KpdError, Record, import_file
from hlc.kpd.importers import check_record

from .conftest import write_csv

GOOD = Record("LRX-350", "GRA", "GRA-X", "eta_opp", 20.0, 0.86, 0.83, 0.89, "1", "test")


def _with(**changes) -> Record:
    values = {f: getattr(GOOD, f) for f in ("aircraft", "equipment_class", "name", "parameter",
                                             "temperature", "nominal", "min", "max", "unit",
                                             "source")}
    values.update(changes)
    return Record(**values)


def test_a_good_record_has_no_problem():
    assert check_record(GOOD) == []


@pytest.mark.parametrize("changes, expected", [
    ({"min": 0.9}, [("min", "min 0.9 is greater than nominal 0.86")]),
    ({"max": 0.8}, [("max", "max 0.8 is less than nominal 0.86")]),
    ({"unit": "furlong"}, [("unit", "unknown unit 'furlong'")]),
    ({"parameter": "eta"}, [("parameter", "unknown parameter 'eta' of class GRA")]),
    ({"equipment_class": "Flap"}, [("class", "unknown equipment class 'Flap'")]),
    ({"unit": "Nm"}, [("unit", "unit mismatch: 'Nm' is a torque unit, GRA.eta_opp is in 1 "
                               "(dimensionless)")]),
    ({"parameter": "J", "unit": "rad"},
     [("unit", "unit mismatch: 'rad' is a angle unit, GRA.J is in kg.m2 (inertia)")]),
])
def test_check_record_rejects(changes, expected):
    assert check_record(_with(**changes)) == expected


def test_units_of_the_same_dimension_are_accepted():
    assert check_record(_with(parameter="k_out", unit="MNm/rad", nominal=3, min=2, max=4)) == []
    assert check_record(_with(parameter="w_nom", unit="rpm", nominal=268, min=268,
                              max=268)) == []


@pytest.mark.parametrize("row, message", [
    ("LRX-350,GRA,GRA-X,eta_opp,55,0.86,0.9,0.89,1,t", "4:7: min 0.9 is greater than "
                                                        "nominal 0.86"),
    ("LRX-350,GRA,GRA-X,eta_opp,55,0.86,0.83,0.89,furlong,t", "4:9: unknown unit 'furlong'"),
    ("LRX-350,GRA,GRA-X,eta,20,0.86,0.83,0.89,1,t",
     "4:4: unknown parameter 'eta' of class GRA"),
    ("LRX-350,GRA,GRA-X,J,20,0.86,0.83,0.89,Nm,t",
     "4:9: unit mismatch: 'Nm' is a torque unit, GRA.J is in kg.m2 (inertia)"),
    ("LRX-350,GRA,GRA-X,eta_opp,-20,0.8,0.77,0.83,1,t",
     "4:1: duplicate record LRX-350 GRA GRA-X eta_opp @ -20 degC (first in row 2)"),
    ("LRX-350,GRA,GRA-X,eta_opp,55,abc,0.83,0.89,1,t", "4:6: nominal is not a number: 'abc'"),
    ("LRX-350,GRA,GRA-X,eta_opp,55,0.86,0.83,0.89,1", "4:1: expected 10 fields, found 9"),
    ("LRX-350,Shaft,GRA-X,GJ,55,1,1,1,Nm2,t", "4:2: equipment name 'GRA-X' is class GRA in "
                                              "row 2"),
])
def test_a_bad_row_in_the_middle_rejects_the_whole_import(seeded, tmp_path, row, message):
    path = write_csv(tmp_path / "bad.csv",
                     "LRX-350,GRA,GRA-X,eta_opp,-20,0.8,0.77,0.83,1,t",
                     "LRX-350,GRA,GRA-X,eta_opp,20,0.86,0.83,0.89,1,t",
                     row,
                     "LRX-350,GRA,GRA-X,eta_opp,70,0.87,0.84,0.9,1,t")
    before = seeded.records()
    with pytest.raises(KpdError) as info:
        import_file(seeded, path)
    assert str(info.value) == f"{path}:{message}"
    assert seeded.head() == 1 and seeded.records() == before  # nothing written, no revision


def test_every_bad_row_is_reported(seeded, tmp_path):
    path = write_csv(tmp_path / "bad.csv",
                     "LRX-350,GRA,GRA-X,eta_opp,20,0.86,0.9,0.89,1,t",
                     "LRX-350,GRA,GRA-X,eta_opp,70,0.87,0.84,0.9,zz,t")
    with pytest.raises(KpdError) as info:
        import_file(seeded, path)
    assert [str(p) for p in info.value.problems] == [
        f"{path}:2:7: min 0.9 is greater than nominal 0.86",
        f"{path}:3:9: unknown unit 'zz'"]


def test_missing_and_unknown_columns(seeded, tmp_path):
    path = write_csv(tmp_path / "cols.csv", "LRX-350,GRA,GRA-X,eta_opp,20,0.86,0.83,0.89,x",
                     header="aircraft,class,name,parameter,temperature,nominal,min,max,units")
    with pytest.raises(KpdError) as info:
        import_file(seeded, path)
    assert [str(p) for p in info.value.problems] == [
        f"{path}:1: missing column 'unit'", f"{path}:1:9: unknown column 'units'"]


def test_the_sql_schema_enforces_the_constraints_too(seeded):
    """Bypassing the Python checks (a foreign writer), the database still refuses bad rows."""
    db = seeded._db
    insert = ("INSERT INTO records (aircraft, class, name, parameter, temperature, nominal, min,"
              " max, unit, source, valid_from) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, 1)")
    row = ["LRX-350", "GRA", "GRA-X", "eta_opp", 20.0, 0.86, 0.83, 0.89, "1", "t"]
    cases = {
        "CHECK constraint failed": dict(enumerate(row)) | {6: 0.9},       # min > nominal
        "FOREIGN KEY constraint failed": dict(enumerate(row)) | {8: "furlong"},
        "FOREIGN KEY constraint failed ": dict(enumerate(row)) | {3: "eta"},
        "unit mismatch": dict(enumerate(row)) | {8: "Nm"},
        "equipment name used by two classes": dict(enumerate(row)) | {1: "Gearbox",
                                                                      2: "GRA-I", 3: "i"},
    }
    for expected, values in cases.items():
        with pytest.raises(sqlite3.IntegrityError, match=expected.strip()):
            db.execute(insert, [values[i] for i in range(len(row))])
    db.execute(insert, row)
    with pytest.raises(sqlite3.IntegrityError, match="UNIQUE constraint failed"):
        db.execute(insert, row)


def test_commit_rejects_duplicates_atomically(seeded):
    rec = _with()
    with pytest.raises(KpdError, match="duplicate records"):
        seeded.commit([rec, rec], source="t", message="", sha256="0" * 64)
    assert seeded.head() == 1


def test_a_name_of_another_class_in_the_database_is_located(seeded, tmp_path):
    path = write_csv(tmp_path / "c.csv", "LRX-350,Gearbox,GRA-I,i,20,1,1,1,-,t")
    with pytest.raises(KpdError) as info:
        import_file(seeded, path)
    assert str(info.value) == f"{path}:2:2: equipment name 'GRA-I' is class GRA in the database"


def test_sqlite_repository_implements_the_interface(seeded):
    from hlc.kpd import Repository
    assert isinstance(seeded, Repository)
