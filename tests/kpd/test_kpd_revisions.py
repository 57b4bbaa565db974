"""Revisions: the seed, one revision per import, stable history, diff, merge and replace."""

from __future__ import annotations

import hashlib

import pytest

from hlc.kpd import KpdUsageError, import_file, open_repository
from hlc.kpd.repository import SEED_SOURCE, seed_bytes

from .conftest import write_csv

ETA_20 = "LRX-350,GRA,GRA-I,eta_opp,20.0,{},0.83,0.89,-,fix.csv"


def test_a_new_database_is_seeded_as_revision_1(seeded):
    (rev,) = seeded.revisions()
    assert (rev.number, rev.source) == (1, SEED_SOURCE)
    assert rev.sha256 == hashlib.sha256(seed_bytes()).hexdigest()
    records = seeded.records()
    assert len(records) == 676 and {r.revision for r in records} == {1}
    assert {r.aircraft for r in records} == {"LRX-350"}
    assert len({r.name for r in records}) == 19  # every data-set type


def test_reopening_keeps_the_data(tmp_path):
    with open_repository(tmp_path / "a.sqlite") as repo:
        first = repo.records()
    with open_repository(f"sqlite:///{tmp_path / 'a.sqlite'}") as repo:
        assert repo.head() == 1 and repo.records() == first


def test_an_import_creates_a_revision_and_history_is_stable(seeded, tmp_path):
    before = seeded.records(1)
    path = write_csv(tmp_path / "fix.csv", ETA_20.format(0.85),
                     "LRX-350,GRA,GRA-I,eta_opp,0.0,0.84,0.8,0.88,-,fix.csv")
    rev = import_file(seeded, path, message="GRA-I test results")
    assert (rev.number, rev.message, rev.source) == (2, "GRA-I test results", "fix.csv")
    assert rev.sha256 == hashlib.sha256(path.read_bytes()).hexdigest()
    assert seeded.records(1) == before                         # revision 1 unchanged
    now = {r.key: r for r in seeded.records()}
    assert len(now) == len(before) + 1
    changed = [r for r in now.values() if r.name == "GRA-I" and r.parameter == "eta_opp"
               and r.temperature == 20.0]
    assert [(r.nominal, r.revision) for r in changed] == [(0.85, 2)]

    import_file(seeded, write_csv(tmp_path / "fix2.csv", ETA_20.format(0.84)))
    assert seeded.records(1) == before
    assert [r.nominal for r in seeded.records(2) if r.key == changed[0].key] == [0.85]
    assert [r.nominal for r in seeded.records(3) if r.key == changed[0].key] == [0.84]

    d = seeded.diff(1, 2)
    assert [str(r.key) for r in d.added] == ["LRX-350 GRA GRA-I eta_opp @ 0 degC"]
    assert d.removed == ()
    assert [(o.nominal, n.nominal) for o, n in d.changed] == [(0.86, 0.85)]
    back = seeded.diff(3, 1)
    assert [str(r.key) for r in back.removed] == ["LRX-350 GRA GRA-I eta_opp @ 0 degC"]
    assert [(o.nominal, n.nominal) for o, n in back.changed] == [(0.84, 0.86)]
    assert seeded.diff(2, 2).empty


def test_an_unchanged_value_keeps_its_revision(seeded, tmp_path):
    import_file(seeded, write_csv(tmp_path / "same.csv", ETA_20.format(0.86)))
    assert seeded.head() == 2 and seeded.diff(1, 2).empty
    rec = next(r for r in seeded.records() if r.name == "GRA-I" and r.parameter == "eta_opp"
               and r.temperature == 20.0)
    assert rec.revision == 1 and rec.source.startswith(SEED_SOURCE)


def test_replace_removes_what_the_file_does_not_hold(seeded, tmp_path):
    rev = import_file(seeded, write_csv(tmp_path / "only.csv", ETA_20.format(0.86)),
                      replace=True)
    assert len(seeded.records()) == 1
    d = seeded.diff(1, rev.number)
    assert len(d.removed) == 675 and not d.added and not d.changed
    assert len(seeded.records(1)) == 676


def test_unknown_revisions_are_usage_errors(seeded, empty):
    with pytest.raises(KpdUsageError, match=r"no revision 5 \(the database has revisions 1..1\)"):
        seeded.records(5)
    with pytest.raises(KpdUsageError, match="no revision 0"):
        seeded.diff(0, 1)
    assert empty.head() is None and empty.records() == []
    with pytest.raises(KpdUsageError, match=r"has no revisions"):
        empty.records(1)


def test_unsupported_url_scheme():
    with pytest.raises(KpdUsageError, match="unsupported repository URL scheme 'postgresql'"):
        open_repository("postgresql://server/kpd")


def test_default_location(monkeypatch, tmp_path):
    from hlc.kpd import default_location
    monkeypatch.setenv("HLC_KPD_DB", str(tmp_path / "x.sqlite"))
    assert default_location() == tmp_path / "x.sqlite"
    monkeypatch.delenv("HLC_KPD_DB")
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    assert default_location() == tmp_path / "data" / "hlc" / "kpd.sqlite"
    monkeypatch.delenv("XDG_DATA_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert default_location() == tmp_path / "home" / ".local" / "share" / "hlc" / "kpd.sqlite"
    with open_repository() as repo:  # created and seeded at the default location
        assert repo.head() == 1
    assert (tmp_path / "home" / ".local" / "share" / "hlc" / "kpd.sqlite").is_file()
