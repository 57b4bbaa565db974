"""The KPD repository: a small storage interface and its SQLite implementation (the default).

`Repository` is what the rest of hlc uses (resolution, campaigns, the CLI); `SQLiteRepository`
implements it on one SQLite file with the stdlib `sqlite3`, and a server database can replace
it by registering a factory for its URL scheme in `BACKENDS`.

Revisions: every import creates one revision (number, UTC timestamp, source, message, sha256 of
the imported bytes). Records carry a validity interval [valid_from, valid_to): an import closes
the records it changes or removes (valid_to = new revision) and inserts the new values
(valid_from = new revision). `records(revision=N)` is therefore exactly the data as of N, no
matter what was imported later, without copying unchanged records per revision.
"""

from __future__ import annotations

import hashlib
import os
import sqlite3
from datetime import datetime, timezone
from importlib import resources
from pathlib import Path
from typing import Callable, Iterable, Protocol, Sequence, runtime_checkable

from hlc.kpd import importers
from hlc.kpd.errors import KpdError, KpdUsageError, Problem
from hlc.kpd.model import Diff, Record, RecordKey, Revision
from hlc.kpd.schema import CLASSES, DEFINITIONS, SCHEMA_SQL, SCHEMA_VERSION
from hlc.kpd.units import UNITS

SEED_SOURCE = "highlift_kpd.json"
SEED_MESSAGE = "LRX-350 KPD data set (seed)"


@runtime_checkable
class Repository(Protocol):
    """Storage of KPD records with revisions."""

    location: str

    def revisions(self) -> list[Revision]:
        """Every revision, oldest first."""
        ...

    def head(self) -> int | None:
        """The latest revision number, None for an empty database."""
        ...

    def records(self, revision: int | None = None, *, aircraft: str | None = None,
                equipment_class: str | None = None, name: str | None = None) -> list[Record]:
        """The records as of `revision` (default: head), sorted by key, optionally filtered."""
        ...

    def commit(self, records: Sequence[Record], *, source: str, message: str, sha256: str,
               replace: bool = False) -> Revision:
        """Store checked records as a new revision in one transaction. Merge (default): a
        record replaces the stored one with the same key, other stored records stay;
        `replace`: the records are the complete new state (records not given are removed)."""
        ...

    def diff(self, rev1: int, rev2: int) -> Diff:
        """Records added, removed and changed from revision `rev1` to `rev2`."""
        ...

    def close(self) -> None:
        ...


def default_location() -> Path:
    """``$HLC_KPD_DB``, else ``$XDG_DATA_HOME/hlc/kpd.sqlite`` (``~/.local/share/hlc/...``)."""
    env = os.environ.get("HLC_KPD_DB")
    if env:
        return Path(env)
    base = os.environ.get("XDG_DATA_HOME") or str(Path.home() / ".local" / "share")
    return Path(base) / "hlc" / "kpd.sqlite"


def seed_bytes() -> bytes:
    """The LRX-350 data set shipped with hlc (``hlc/kpd/data/lrx350_kpd.json``)."""
    return resources.files("hlc.kpd").joinpath("data/lrx350_kpd.json").read_bytes()


class SQLiteRepository:
    """A `Repository` in one SQLite file (created with the schema if new)."""

    def __init__(self, path: str | Path, *, seed: bool = True):
        self.path = Path(path)
        self.location = str(self.path)
        new = not self.path.exists() or self.path.stat().st_size == 0
        if new:
            try:
                self.path.parent.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise KpdError([Problem(f"cannot create the database folder: {exc.strerror}",
                                        str(self.path.parent))]) from None
        try:
            self._db = sqlite3.connect(self.path, isolation_level=None)
            self._db.execute("PRAGMA foreign_keys = ON")
            version = self._db.execute("PRAGMA user_version").fetchone()[0]
        except sqlite3.DatabaseError as exc:
            raise KpdError([Problem(f"not a KPD database: {exc}", self.location)]) from None
        if version > SCHEMA_VERSION:
            raise KpdError([Problem(f"database schema version {version} is newer than this "
                                    f"hlc ({SCHEMA_VERSION})", self.location)])
        try:
            self._install_schema()
        except sqlite3.DatabaseError as exc:
            raise KpdError([Problem(f"not a KPD database: {exc}", self.location)]) from None
        if seed and self.head() is None:
            data = seed_bytes()
            recs = importers.parse_bytes(data, "hlc/kpd/data/lrx350_kpd.json",
                                         source=SEED_SOURCE)
            self.commit(recs, source=SEED_SOURCE, message=SEED_MESSAGE,
                        sha256=hashlib.sha256(data).hexdigest())

    # ------------------------------------------------------------------ schema and definitions
    def _install_schema(self) -> None:
        """Create the tables and (re)load the definitions, which are owned by hlc's code."""
        db = self._db
        db.execute("BEGIN IMMEDIATE")
        try:
            for statement in _statements(SCHEMA_SQL):
                db.execute(statement)
            db.executemany("INSERT OR REPLACE INTO units VALUES (?, ?, ?, ?)",
                           [(u.symbol, u.dimension, u.factor, u.si) for u in UNITS.values()])
            db.executemany("INSERT OR IGNORE INTO classes VALUES (?)", [(c,) for c in CLASSES])
            db.executemany(
                "INSERT INTO parameters VALUES (?, ?, ?, ?, ?, ?) ON CONFLICT (class, parameter)"
                " DO UPDATE SET si_unit = excluded.si_unit, adverse = excluded.adverse,"
                " in_library = excluded.in_library, description = excluded.description",
                [(d.equipment_class, d.parameter, d.si_unit, d.adverse, int(d.in_library),
                  d.full_description) for d in DEFINITIONS])
            db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
            db.execute("COMMIT")
        except BaseException:
            db.execute("ROLLBACK")
            raise

    # ------------------------------------------------------------------------------ reading
    def revisions(self) -> list[Revision]:
        rows = self._db.execute(
            "SELECT number, created, source, message, sha256 FROM revisions ORDER BY number")
        return [Revision(*row) for row in rows]

    def head(self) -> int | None:
        return self._db.execute("SELECT max(number) FROM revisions").fetchone()[0]

    def _check_revision(self, revision: int | None) -> int | None:
        head = self.head()
        if revision is None:
            return head
        if head is None or not 1 <= revision <= head:
            have = "no revisions" if head is None else f"revisions 1..{head}"
            raise KpdUsageError(f"no revision {revision} (the database has {have})")
        return revision

    def records(self, revision: int | None = None, *, aircraft: str | None = None,
                equipment_class: str | None = None, name: str | None = None) -> list[Record]:
        rev = self._check_revision(revision)
        if rev is None:
            return []
        sql = ["SELECT aircraft, class, name, parameter, temperature, nominal, min, max, unit,"
               " source, valid_from FROM records WHERE valid_from <= ?"
               " AND (valid_to IS NULL OR valid_to > ?)"]
        args: list[object] = [rev, rev]
        for column, value in (("aircraft", aircraft), ("class", equipment_class),
                              ("name", name)):
            if value is not None:
                sql.append(f"AND {column} = ?")
                args.append(value)
        sql.append("ORDER BY aircraft, class, name, parameter, temperature")
        return [Record(*row) for row in self._db.execute(" ".join(sql), args)]

    def diff(self, rev1: int, rev2: int) -> Diff:
        self._check_revision(rev1)
        self._check_revision(rev2)
        old = {r.key: r for r in self.records(rev1)}
        new = {r.key: r for r in self.records(rev2)}
        added = tuple(new[k] for k in sorted(new.keys() - old.keys()))
        removed = tuple(old[k] for k in sorted(old.keys() - new.keys()))
        changed = tuple((old[k], new[k]) for k in sorted(old.keys() & new.keys())
                        if not old[k].same_value(new[k]))
        return Diff(rev1, rev2, added, removed, changed)

    # ------------------------------------------------------------------------------ writing
    def commit(self, records: Sequence[Record], *, source: str, message: str, sha256: str,
               replace: bool = False) -> Revision:
        db = self._db
        created = datetime.now(timezone.utc).isoformat(timespec="seconds")
        db.execute("BEGIN IMMEDIATE")
        try:
            cur = db.execute("INSERT INTO revisions (created, source, message, sha256) "
                             "VALUES (?, ?, ?, ?)", (created, source, message, sha256))
            number = int(cur.lastrowid)
            current = {r.key: r for r in self._current()}
            incoming: dict[RecordKey, Record] = {r.key: r for r in records}
            if len(incoming) != len(records):
                raise KpdError("duplicate records in one commit")
            close = [k for k, r in incoming.items()
                     if k in current and not current[k].same_value(r)]
            if replace:
                close += [k for k in current if k not in incoming]
            db.executemany(
                "UPDATE records SET valid_to = ? WHERE valid_to IS NULL AND aircraft = ? AND "
                "class = ? AND name = ? AND parameter = ? AND temperature = ?",
                [(number, *_key_tuple(k)) for k in close])
            fresh = [r for k, r in incoming.items()
                     if k not in current or not current[k].same_value(r)]
            db.executemany(
                "INSERT INTO records (aircraft, class, name, parameter, temperature, nominal, "
                "min, max, unit, source, valid_from) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                [(r.aircraft, r.equipment_class, r.name, r.parameter, r.temperature, r.nominal,
                  r.min, r.max, r.unit, r.source, number) for r in fresh])
            db.execute("COMMIT")
        except sqlite3.IntegrityError as exc:
            db.execute("ROLLBACK")
            raise KpdError([Problem(f"rejected by the database: {exc}", self.location)]
                           ) from None
        except BaseException:
            db.execute("ROLLBACK")
            raise
        return Revision(number, created, source, message, sha256)

    def _current(self) -> list[Record]:
        rows = self._db.execute(
            "SELECT aircraft, class, name, parameter, temperature, nominal, min, max, unit, "
            "source, valid_from FROM records WHERE valid_to IS NULL")
        return [Record(*row) for row in rows]

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> "SQLiteRepository":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _key_tuple(k: RecordKey) -> tuple:
    return (k.aircraft, k.equipment_class, k.name, k.parameter, k.temperature)


def _statements(sql: str) -> Iterable[str]:
    """Split the schema script into statements (triggers contain ';' inside BEGIN..END)."""
    buf: list[str] = []
    for line in sql.strip().splitlines():
        buf.append(line)
        text = "\n".join(buf).strip()
        if text.endswith(";") and sqlite3.complete_statement(text):
            yield text
            buf = []


def _sqlite(location: str, seed: bool) -> Repository:
    return SQLiteRepository(location, seed=seed)


# URL scheme -> factory(location without the scheme, seed) -> Repository
BACKENDS: dict[str, Callable[[str, bool], Repository]] = {"sqlite": _sqlite}


def open_repository(location: str | Path | None = None, *, seed: bool = True) -> Repository:
    """Open (or create, seeded with the LRX-350 data set as revision 1 unless `seed` is false)
    the repository at `location`: a path, ``sqlite:///path``, another registered URL scheme,
    or None for `default_location()`."""
    if location is None:
        location = default_location()
    text = str(location)
    if "://" in text:
        scheme, rest = text.split("://", 1)
        factory = BACKENDS.get(scheme)
        if factory is None:
            raise KpdUsageError(f"unsupported repository URL scheme '{scheme}' "
                                f"(known: {', '.join(sorted(BACKENDS))})")
        return factory(rest[1:] if scheme == "sqlite" and rest.startswith("/") else rest, seed)
    return SQLiteRepository(text, seed=seed)


def import_file(repo: Repository, path: str | Path, *, message: str = "",
                source: str | None = None, replace: bool = False,
                aircraft: str | None = None) -> Revision:
    """Check and import one KPD file (CSV, flat JSON, data-set JSON) as a new revision; all or
    nothing."""
    path = Path(path)
    existing = {} if replace else {(r.aircraft, r.name): r.equipment_class
                                   for r in repo.records()}
    records, data = importers.read_file(path, source=source, aircraft=aircraft,
                                        existing=existing)
    return repo.commit(records, source=source or path.name, message=message or
                       f"import {path.name}", sha256=hashlib.sha256(data).hexdigest(),
                       replace=replace)
