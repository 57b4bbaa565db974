"""Consistency checks of a stored revision (``hlc kpd validate``).

Checked: every record against its definition and the constraints (as on import: known class,
parameter and unit, the unit's dimension, min <= nominal <= max), one class per equipment name,
and completeness: every parameter of an equipment record is tabulated at every temperature at
which any parameter of that record is. With `strict`, also every parameter defined for the
class must be present (many KPD sets do not give reference speeds or unused KPD, so this is
opt-in).
"""

from __future__ import annotations

from hlc.kpd.errors import Problem
from hlc.kpd.importers import check_record
from hlc.kpd.model import Record
from hlc.kpd.repository import Repository
from hlc.kpd.schema import class_definitions


def validate(repo: Repository, revision: int | None = None, *,
             strict: bool = False) -> list[Problem]:
    """The problems of `revision` (default: head), sorted; empty when consistent."""
    records = repo.records(revision)
    problems: list[Problem] = []
    for rec in records:
        problems += [Problem(f"{rec.key}: {column}: {msg}") for column, msg in check_record(rec)]
    groups: dict[tuple[str, str], list[Record]] = {}
    for rec in records:
        groups.setdefault((rec.aircraft, rec.name), []).append(rec)
    for (aircraft, name), recs in sorted(groups.items()):
        classes = sorted({r.equipment_class for r in recs})
        if len(classes) > 1:
            problems.append(Problem(f"{aircraft} {name}: equipment name used by several "
                                    f"classes ({', '.join(classes)})"))
            continue
        temps = sorted({r.temperature for r in recs})
        have: dict[str, set[float]] = {}
        for r in recs:
            have.setdefault(r.parameter, set()).add(r.temperature)
        for param, ts in sorted(have.items()):
            missing = [t for t in temps if t not in ts]
            if missing:
                problems.append(Problem(
                    f"{aircraft} {classes[0]} {name} {param}: missing at "
                    f"{', '.join(f'{t:g}' for t in missing)} degC"))
        if strict:
            for d in class_definitions(classes[0]):
                if d.parameter not in have:
                    problems.append(Problem(f"{aircraft} {classes[0]} {name}: no records of "
                                            f"parameter {d.parameter}"))
    return problems
