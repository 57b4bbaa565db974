"""`hlc kpd ...`: the command line of the KPD database.

`register(subparsers, common_parent)` adds the ``kpd`` command to hlc's parser, `run(args)`
executes it and returns the exit code: 0 success, 1 bad data (problems printed as
``hlc: error: FILE:ROW:COLUMN: message``), 2 bad usage. Output is plain aligned text, sorted,
so it is deterministic. Also runnable alone: ``python -m hlc.kpd.cli kpd ...``.
"""

from __future__ import annotations

import argparse
import os
import sqlite3
import sys
from pathlib import Path
from typing import Callable, Sequence

from hlc.kpd import importers
from hlc.kpd.errors import KpdError, KpdUsageError
from hlc.kpd.repository import Repository, default_location, import_file, open_repository
from hlc.kpd.resolve import VALUE_TYPES, resolve
from hlc.kpd.schema import CLASS_OF_TYPE, CLASSES, definition
from hlc.kpd.validate import validate

EXIT_OK, EXIT_DATA, EXIT_USAGE = 0, 1, 2


def register(subparsers: argparse._SubParsersAction,
             common_parent: argparse.ArgumentParser | None = None) -> None:
    """Add the ``kpd`` command (with its sub-commands) to `subparsers`."""
    parents = [common_parent] if common_parent is not None else []
    kpd = subparsers.add_parser("kpd", parents=parents, help="the key performance data database",
                                description="The KPD database: import, export, show, diff, "
                                            "validate and list revisions.")
    db = argparse.ArgumentParser(add_help=False)
    db.add_argument("--db", metavar="PATH", default=None,
                    help="database file or URL (default: $HLC_KPD_DB or "
                         "$XDG_DATA_HOME/hlc/kpd.sqlite)")
    db.add_argument("--no-seed", action="store_true",
                    help="create a new database empty instead of seeding it with the "
                         "LRX-350 data set")
    sub = kpd.add_subparsers(dest="kpd_command", required=True, metavar="COMMAND")

    p = sub.add_parser("import", parents=[db], help="import a KPD file as a new revision")
    p.add_argument("file", type=Path, metavar="FILE",
                   help="flat .csv or .json, or a data-set .json (highlift_kpd.json format)")
    p.add_argument("--message", "-m", default="", help="revision message")
    p.add_argument("--source", default=None, help="source of the records (default: file name)")
    p.add_argument("--replace", action="store_true",
                   help="the file is the complete new state (records not in it are removed)")
    p.add_argument("--aircraft", default=None, help="aircraft of a data-set file")

    p = sub.add_parser("export", parents=[db], help="write the records in the flat format")
    p.add_argument("-o", "--output", type=Path, default=None, metavar="FILE",
                   help="output file (default: standard output)")
    p.add_argument("--revision", type=int, default=None, metavar="N")
    p.add_argument("--format", choices=("csv", "json"), default=None,
                   help="default: from the output extension, else csv")

    p = sub.add_parser("show", parents=[db], help="show the records of a class (and name)")
    p.add_argument("equipment_class", metavar="CLASS",
                   help="equipment class, e.g. GRA (or a data-set record name, e.g. GRA-I)")
    p.add_argument("name", nargs="?", default=None, metavar="NAME",
                   help="KPD record name, e.g. GRA-I")
    p.add_argument("--temperature", "-T", type=float, default=None, metavar="T",
                   help="resolve the SI values at T degC")
    p.add_argument("--value-type", choices=VALUE_TYPES, default="nominal")
    p.add_argument("--revision", type=int, default=None, metavar="N")
    p.add_argument("--aircraft", default=None,
                   help="only this aircraft (default: all)")
    p.add_argument("--extrapolate", action="store_true",
                   help="allow linear extrapolation outside the tabulated temperatures")

    p = sub.add_parser("diff", parents=[db], help="records added, removed, changed")
    p.add_argument("rev1", type=int, metavar="REV1")
    p.add_argument("rev2", type=int, metavar="REV2")

    p = sub.add_parser("validate", parents=[db], help="check the records (exit 1 on problems)")
    p.add_argument("--revision", type=int, default=None, metavar="N")
    p.add_argument("--strict", action="store_true",
                   help="also require every parameter defined for the class")

    sub.add_parser("revisions", parents=[db], help="list the revisions")


def run(args: argparse.Namespace) -> int:
    """Execute a parsed ``kpd`` command; the exit code."""
    command = _COMMANDS[args.kpd_command]
    try:
        repo = open_repository(args.db, seed=not args.no_seed)
        try:
            return command(repo, args)
        finally:
            repo.close()
    except KpdUsageError as exc:
        _errors(exc)
        return EXIT_USAGE
    except KpdError as exc:
        _errors(exc)
        return EXIT_DATA
    except sqlite3.Error as exc:
        print(f"hlc: error: {args.db or default_location()}: database error: {exc}",
              file=sys.stderr)
        return EXIT_DATA


def _errors(exc: KpdError) -> None:
    for problem in exc.problems:
        print(f"hlc: error: {problem}", file=sys.stderr)


# ------------------------------------------------------------------------------- commands

def _import(repo: Repository, args: argparse.Namespace) -> int:
    before = repo.head()
    rev = import_file(repo, args.file, message=args.message, source=args.source,
                      replace=args.replace, aircraft=args.aircraft)
    if before is None:
        n = len(repo.records(rev.number))
        print(f"revision {rev.number}: {n} records from {args.file}")
    else:
        d = repo.diff(before, rev.number)
        print(f"revision {rev.number}: {len(d.added)} added, {len(d.changed)} changed, "
              f"{len(d.removed)} removed from {args.file}")
    return EXIT_OK


def _export(repo: Repository, args: argparse.Namespace) -> int:
    fmt = args.format or ("json" if args.output and args.output.suffix.lower() == ".json"
                          else "csv")
    records = repo.records(args.revision)
    text = importers.to_json(records) if fmt == "json" else importers.to_csv(records)
    if args.output is None:
        sys.stdout.write(text)
    else:
        try:
            args.output.write_text(text)
        except OSError as exc:
            raise KpdError(f"{args.output}: cannot write: {exc.strerror}") from None
    return EXIT_OK


def _show(repo: Repository, args: argparse.Namespace) -> int:
    if args.name is None and args.equipment_class in CLASS_OF_TYPE:  # `show GRA-I`
        args.name = args.equipment_class
        args.equipment_class = CLASS_OF_TYPE[args.name]
    cls = _class(args.equipment_class)
    records = repo.records(args.revision, equipment_class=cls, aircraft=args.aircraft)
    if args.name is not None:
        records = [r for r in records if r.name == args.name]
    if not records:
        what = f"{cls} {args.name}" if args.name else cls
        raise KpdError(f"no records of {what} in revision {args.revision or repo.head()}")
    aircraft = sorted({r.aircraft for r in records})
    if args.temperature is None:
        rows = [[r.aircraft, r.name, r.parameter, _g(r.temperature), _g(r.nominal), _g(r.min),
                 _g(r.max), r.unit, str(r.revision)] for r in records]
        _table(["aircraft", "name", "parameter", "T [degC]", "nominal", "min", "max", "unit",
                "rev"], rows)
        return EXIT_OK
    rows = []
    for ac in aircraft:
        for name in sorted({r.name for r in records if r.aircraft == ac}):
            bounds = resolve(repo, ac, name, args.temperature, args.value_type, args.revision,
                             args.extrapolate, equipment_class=cls)
            for p, b in bounds.items():
                d = definition(cls, p)
                rows.append([ac, name, p, _g(b.value), b.unit, b.column,
                             "extrapolated" if b.extrapolated else
                             ", ".join(f"{k.temperature:g}" for k in b.records),
                             d.adverse if d else "?"])
    print(f"{cls} at {args.temperature:g} degC, {args.value_type} "
          f"(revision {args.revision or repo.head()}):")
    _table(["aircraft", "name", "parameter", "value", "unit", "column", "from T [degC]",
            "adverse"], rows)
    return EXIT_OK


def _diff(repo: Repository, args: argparse.Namespace) -> int:
    d = repo.diff(args.rev1, args.rev2)
    print(f"revision {d.rev1} -> {d.rev2}: {len(d.added)} added, {len(d.removed)} removed, "
          f"{len(d.changed)} changed")
    for r in d.added:
        print(f"+ {r.key}: {r.values_text()}")
    for r in d.removed:
        print(f"- {r.key}: {r.values_text()}")
    for old, new in d.changed:
        print(f"~ {old.key}: {old.values_text()} -> {new.values_text()}")
    return EXIT_OK


def _validate(repo: Repository, args: argparse.Namespace) -> int:
    problems = validate(repo, args.revision, strict=args.strict)
    for p in problems:
        print(f"hlc: error: {p}", file=sys.stderr)
    n = len(repo.records(args.revision))
    rev = args.revision or repo.head()
    what = "empty database" if rev is None else f"revision {rev}"
    print(f"{what}: {n} records, {len(problems)} problem(s)")
    return EXIT_DATA if problems else EXIT_OK


def _revisions(repo: Repository, args: argparse.Namespace) -> int:
    rows = [[str(r.number), r.created, r.source, r.sha256[:12], r.message]
            for r in repo.revisions()]
    _table(["rev", "created (UTC)", "source", "sha256", "message"], rows)
    return EXIT_OK


_COMMANDS: dict[str, Callable[[Repository, argparse.Namespace], int]] = {
    "import": _import, "export": _export, "show": _show, "diff": _diff,
    "validate": _validate, "revisions": _revisions,
}


# -------------------------------------------------------------------------------- helpers

def _class(text: str) -> str:
    for cls in CLASSES:
        if cls.lower() == text.lower():
            return cls
    raise KpdUsageError(f"unknown equipment class '{text}' (known: {', '.join(CLASSES)})")


def _g(v: float) -> str:
    return f"{v:.10g}"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> None:
    widths = [max(len(str(x)) for x in col) for col in zip(header, *rows)]
    for row in [header, ["-" * w for w in widths], *rows]:
        print("  ".join(str(x).ljust(w) for x, w in zip(row, widths)).rstrip())


def main(argv: Sequence[str] | None = None) -> int:
    """Stand-alone entry point: ``python -m hlc.kpd.cli kpd COMMAND ...``."""
    parser = argparse.ArgumentParser(prog="hlc")
    register(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    try:
        return run(args)
    except BrokenPipeError:  # `... | head`
        sys.stdout = open(os.devnull, "w")
        return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
