"""Reading and writing KPD files: the data-set JSON and the flat CSV/JSON formats.

* Data set (``highlift_kpd.json``): ``type -> {"desc", "params": {label -> {temperature ->
  [nominal, min, max]}}}``; composite values ``"a / b"`` give two parameters, ``"=TL-I"``
  inherits every parameter the type does not define itself from another type.
* Flat CSV: header ``aircraft,class,name,parameter,temperature,nominal,min,max,unit,source``,
  one record per row. Flat JSON: a list of objects with those keys.

Reading checks every row (known class, parameter and unit, unit of the parameter's dimension,
numbers, min <= nominal <= max, no duplicate, one class per equipment name) and reports every
problem with its location; one bad row rejects the whole file, so imports are all or nothing.
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable, Mapping

from hlc.kpd import labels as lab
from hlc.kpd import units
from hlc.kpd.errors import KpdError, Problem
from hlc.kpd.model import FLAT_COLUMNS, Record, RecordKey
from hlc.kpd.schema import CLASS_OF_TYPE, CLASSES, definition

DEFAULT_AIRCRAFT = "LRX-350"
_REQUIRED = tuple(c for c in FLAT_COLUMNS if c != "source")
_FIELD_OF_COLUMN = {"class": "equipment_class"}
MAX_PROBLEMS = 50


@dataclass(frozen=True, slots=True)
class _Loc:
    """Where a record came from: a file, a row and how a column name maps to its location."""

    file: str
    row: int | str
    columns: Callable[[str | None], int | str | None]

    def problem(self, column: str | None, message: str) -> Problem:
        return Problem(message, self.file, self.row, self.columns(column))


def check_record(rec: Record) -> list[tuple[str, str]]:
    """Problems of one record against the definitions: (column, message) pairs."""
    out: list[tuple[str, str]] = []
    if not rec.aircraft:
        out.append(("aircraft", "empty aircraft"))
    if not rec.name:
        out.append(("name", "empty equipment name"))
    if rec.equipment_class not in CLASSES:
        out.append(("class", f"unknown equipment class '{rec.equipment_class}'"))
        return out
    d = definition(rec.equipment_class, rec.parameter)
    if d is None:
        out.append(("parameter",
                    f"unknown parameter '{rec.parameter}' of class {rec.equipment_class}"))
    if not units.is_known(rec.unit):
        out.append(("unit", f"unknown unit '{rec.unit}'"))
    elif d is not None and not units.same_dimension(rec.unit, d.si_unit):
        u = units.unit(rec.unit)
        out.append(("unit", f"unit mismatch: '{rec.unit}' is a {u.dimension} unit, "
                            f"{rec.equipment_class}.{rec.parameter} is in {d.si_unit} "
                            f"({units.unit(d.si_unit).dimension})"))
    for column in ("temperature", "nominal", "min", "max"):
        if not math.isfinite(getattr(rec, column)):
            out.append((column, f"{column} is not a finite number"))
    if rec.min > rec.nominal:
        out.append(("min", f"min {_g(rec.min)} is greater than nominal {_g(rec.nominal)}"))
    if rec.nominal > rec.max:
        out.append(("max", f"max {_g(rec.max)} is less than nominal {_g(rec.nominal)}"))
    return out


def check_located(rows: Iterable[tuple[Record, _Loc]],
                  existing: Mapping[tuple[str, str], str] | None = None) -> list[Record]:
    """Check every row, duplicates and one class per name (also against `existing`: (aircraft,
    name) -> class of the stored records); KpdError listing every problem."""
    existing = existing or {}
    problems: list[Problem] = []
    seen: dict[RecordKey, _Loc] = {}
    class_of: dict[tuple[str, str], tuple[str, _Loc]] = {}
    records: list[Record] = []
    for rec, loc in rows:
        problems += [loc.problem(col, msg) for col, msg in check_record(rec)]
        first = seen.setdefault(rec.key, loc)
        if first is not loc:
            problems.append(loc.problem(None, f"duplicate record {rec.key} (first in row "
                                              f"{first.row})"))
        stored = existing.get((rec.aircraft, rec.name))
        if stored is not None and stored != rec.equipment_class:
            problems.append(loc.problem("class", f"equipment name '{rec.name}' is class "
                                                 f"{stored} in the database"))
            continue
        cls, where = class_of.setdefault((rec.aircraft, rec.name), (rec.equipment_class, loc))
        if cls != rec.equipment_class:
            problems.append(loc.problem("class", f"equipment name '{rec.name}' is class {cls} "
                                                 f"in row {where.row}"))
        records.append(rec)
    if problems:
        if len(problems) > MAX_PROBLEMS:
            extra = len(problems) - MAX_PROBLEMS
            problems = problems[:MAX_PROBLEMS] + [Problem(f"... and {extra} more problems")]
        raise KpdError(problems)
    return records


# ---------------------------------------------------------------------------- reading files

def read_file(path: Path, *, source: str | None = None, aircraft: str | None = None,
              existing: Mapping[tuple[str, str], str] | None = None
              ) -> tuple[list[Record], bytes]:
    """The checked records of a KPD file (CSV, flat JSON or data-set JSON, by extension and
    content) and its raw bytes (for the revision's sha256). `existing`: see check_located."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise KpdError([Problem(f"cannot read: {exc.strerror}", str(path))]) from None
    return parse_bytes(data, str(path), source=source or path.name, aircraft=aircraft,
                       existing=existing), data


def parse_bytes(data: bytes, file: str, *, source: str, aircraft: str | None = None,
                existing: Mapping[tuple[str, str], str] | None = None) -> list[Record]:
    """The checked records of a file's content; `file` names it in messages."""
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise KpdError([Problem(f"not UTF-8 text ({exc.reason})", file)]) from None
    suffix = Path(file).suffix.lower()
    if suffix == ".csv":
        return check_located(_csv_rows(text, file, source), existing)
    if suffix == ".json":
        try:
            obj = json.loads(text)
        except json.JSONDecodeError as exc:
            raise KpdError([Problem(f"invalid JSON: {exc.msg}", file, exc.lineno, exc.colno)]
                           ) from None
        if isinstance(obj, list):
            return check_located(_json_rows(obj, file, source), existing)
        if isinstance(obj, dict):
            return check_located(dataset_rows(obj, file, source, aircraft), existing)
        raise KpdError([Problem("expected a list of records or a KPD data set object", file)])
    raise KpdError([Problem(f"unknown file type '{suffix}' (use .csv or .json)", file)])


def _number(value: object) -> float:
    if isinstance(value, bool):
        raise ValueError
    if isinstance(value, (int, float)):
        out = float(value)
    elif isinstance(value, str):
        out = float(value.strip())
    else:
        raise ValueError
    if not math.isfinite(out):
        raise ValueError
    return out


def _record_from(values: dict[str, object], loc: _Loc, default_source: str,
                 problems: list[Problem]) -> Record | None:
    nums: dict[str, float] = {}
    ok = True
    for column in ("temperature", "nominal", "min", "max"):
        raw = values[column]
        if isinstance(raw, str) and not raw.strip():
            problems.append(loc.problem(column, f"missing {column}"))
            ok = False
            continue
        try:
            nums[column] = _number(raw)
        except (ValueError, TypeError):
            problems.append(loc.problem(column, f"{column} is not a number: {raw!r}"))
            ok = False
    for column in ("aircraft", "class", "name", "parameter", "unit", "source"):
        raw = values.get(column, "")
        if not isinstance(raw, str):
            problems.append(loc.problem(column, f"{column} must be a string, not {raw!r}"))
            ok = False
        elif column != "source" and not raw.strip():
            problems.append(loc.problem(column, f"missing {column}"))
            ok = False
    if not ok:
        return None
    s = {c: str(values.get(c, "")).strip() for c in ("aircraft", "class", "name", "parameter",
                                                       "unit", "source")}
    return Record(s["aircraft"], s["class"], s["name"], s["parameter"], nums["temperature"],
                  nums["nominal"], nums["min"], nums["max"], s["unit"],
                  s["source"] or default_source)


def _csv_rows(text: str, file: str, source: str) -> list[tuple[Record, _Loc]]:
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        header = [h.strip() for h in next(reader)]
    except StopIteration:
        raise KpdError([Problem("empty file (expected a header row)", file)]) from None
    except csv.Error as exc:
        raise KpdError([Problem(f"bad CSV: {exc}", file, 1)]) from None
    problems = [Problem(f"missing column '{c}'", file, 1) for c in _REQUIRED if c not in header]
    problems += [Problem(f"unknown column '{h}'", file, 1, i + 1)
                 for i, h in enumerate(header) if h not in FLAT_COLUMNS]
    problems += [Problem(f"duplicate column '{h}'", file, 1, i + 1)
                 for i, h in enumerate(header) if h in header[:i]]
    if problems:
        raise KpdError(problems)
    index = {h: i + 1 for i, h in enumerate(header)}
    columns: Callable[[str | None], int | None] = lambda c: index.get(c, 1) if c else 1
    rows: list[tuple[Record, _Loc]] = []
    line = 1
    try:
        for fields in reader:
            line = reader.line_num
            if not any(f.strip() for f in fields):
                continue
            loc = _Loc(file, line, columns)
            if len(fields) != len(header):
                problems.append(loc.problem(None, f"expected {len(header)} fields, "
                                                  f"found {len(fields)}"))
                continue
            rec = _record_from(dict(zip(header, fields)), loc, source, problems)
            if rec is not None:
                rows.append((rec, loc))
    except csv.Error as exc:
        problems.append(Problem(f"bad CSV: {exc}", file, line + 1))
    if problems:
        raise KpdError(problems[:MAX_PROBLEMS])
    return rows


def _json_rows(items: list, file: str, source: str) -> list[tuple[Record, _Loc]]:
    problems: list[Problem] = []
    rows: list[tuple[Record, _Loc]] = []
    for i, item in enumerate(items):
        loc = _Loc(file, f"[{i}]", lambda c: c)
        if not isinstance(item, dict):
            problems.append(loc.problem(None, "expected an object"))
            continue
        missing = [c for c in _REQUIRED if c not in item]
        unknown = sorted(k for k in item if k not in FLAT_COLUMNS)
        problems += [loc.problem(c, f"missing key '{c}'") for c in missing]
        problems += [loc.problem(k, f"unknown key '{k}'") for k in unknown]
        if missing or unknown:
            continue
        rec = _record_from(item, loc, source, problems)
        if rec is not None:
            rows.append((rec, loc))
    if problems:
        raise KpdError(problems[:MAX_PROBLEMS])
    return rows


# ---------------------------------------------------------------------- the data-set format

def dataset_rows(obj: dict, file: str, source: str,
                 aircraft: str | None = None) -> list[tuple[Record, _Loc]]:
    """The records of a data-set JSON object, located by JSON path; inheritance (``=TL-I``)
    expanded into concrete records of the inheriting type."""
    if aircraft is None:
        meta = obj.get("_meta", {})
        name = meta.get("aircraft", "") if isinstance(meta, dict) else ""
        aircraft = name.split(" (")[0].strip() if isinstance(name, str) and name else (
            DEFAULT_AIRCRAFT)
    problems: list[Problem] = []
    own: dict[str, list[tuple[Record, _Loc]]] = {}
    inherits: dict[str, tuple[str, _Loc]] = {}
    for type_name, entry in obj.items():
        if type_name.startswith("_"):
            continue
        tloc = _Loc(file, type_name, lambda c: c)
        cls = CLASS_OF_TYPE.get(type_name)
        if cls is None:
            problems.append(tloc.problem(None, f"unknown KPD type '{type_name}' (known: "
                                               f"{', '.join(CLASS_OF_TYPE)})"))
            continue
        params = entry.get("params") if isinstance(entry, dict) else None
        if not isinstance(params, dict):
            problems.append(tloc.problem("params", "expected an object 'params'"))
            continue
        rows = own.setdefault(type_name, [])
        for label, temps in params.items():
            _label_rows(aircraft, cls, type_name, label, temps, file, source, rows, inherits,
                        problems)
    for type_name in list(inherits):
        _inherit(type_name, own, inherits, problems, ())
    if problems:
        raise KpdError(problems[:MAX_PROBLEMS])
    return [row for rows in own.values() for row in rows]


def _label_rows(aircraft: str, cls: str, type_name: str, label: str, temps: object,
                file: str, source: str, rows: list, inherits: dict, problems: list) -> None:
    path = f'{type_name}."{label}"'
    lloc = _Loc(file, path, lambda c: c)
    if not isinstance(temps, dict) or not temps:
        problems.append(lloc.problem(None, "expected an object temperature -> "
                                           "[nominal, min, max]"))
        return
    flat = [v for vals in temps.values() if isinstance(vals, list) for v in vals]
    if flat and all(isinstance(v, str) and v.startswith("=") for v in flat):
        refs = {v[1:].strip() for v in flat}
        if len(refs) != 1:
            problems.append(lloc.problem(None, f"inconsistent inheritance {sorted(refs)}"))
        else:
            inherits[type_name] = (refs.pop(), lloc)
        return
    names = lab.LABELS[cls].get(lab.stem(label))
    if names is None:
        problems.append(lloc.problem(None, f"unknown KPD label '{lab.stem(label)}' of class "
                                           f"{cls}"))
        return
    text = lab.unit_text(label)
    unit = units.label_unit(text) if text is not None else None
    if unit is None:
        problems.append(lloc.problem(None, f"unknown unit '{text}' in label" if text
                                     else "no [unit] in label"))
        return
    speed = lab.reference_speed_rpm(label)
    src = f'{source}: {type_name} "{label}"'
    for temp_text, values in temps.items():
        loc = _Loc(file, f'{path}."{temp_text}"', lambda c: c)
        try:
            temperature = _number(temp_text)
        except ValueError:
            problems.append(loc.problem(None, f"temperature is not a number: {temp_text!r}"))
            continue
        if not isinstance(values, list) or len(values) != 3:
            problems.append(loc.problem(None, "expected [nominal, min, max]"))
            continue
        parts: list[list[float]] = []
        for column, v in zip(("nominal", "min", "max"), values):
            try:
                split = v.split("/") if isinstance(v, str) else [v]
                nums = [_number(p) for p in split]
            except (ValueError, TypeError):
                problems.append(loc.problem(column, f"not a number: {v!r}"))
                break
            if len(nums) != len(names):
                problems.append(loc.problem(column, f"expected {len(names)} value(s) "
                                                    f"({' / '.join(names)}), found {v!r}"))
                break
            parts.append(nums)
        else:
            for k, name in enumerate(names):
                rows.append((Record(aircraft, cls, type_name, name, temperature,
                                    parts[0][k], parts[1][k], parts[2][k], unit, src), loc))
            if speed is not None and len(names) == 1 and names[0] in lab.SPEED_OF:
                rows.append((Record(aircraft, cls, type_name, lab.SPEED_OF[names[0]],
                                    temperature, speed, speed, speed, "rpm", src), loc))


def _inherit(type_name: str, own: dict, inherits: dict, problems: list,
             chain: tuple[str, ...]) -> None:
    if type_name not in inherits:
        return
    ref, loc = inherits[type_name]
    if ref in chain or ref == type_name:
        problems.append(loc.problem(None, f"inheritance cycle {' -> '.join(chain + (ref,))}"))
        del inherits[type_name]
        return
    if ref not in own:
        problems.append(loc.problem(None, f"inherits from unknown type '{ref}'"))
        del inherits[type_name]
        return
    if CLASS_OF_TYPE[ref] != CLASS_OF_TYPE[type_name]:
        problems.append(loc.problem(None, f"inherits from '{ref}' of another class "
                                          f"({CLASS_OF_TYPE[ref]})"))
        del inherits[type_name]
        return
    _inherit(ref, own, inherits, problems, chain + (type_name,))
    del inherits[type_name]
    mine = {rec.parameter for rec, _ in own[type_name]}
    for rec, rloc in list(own[ref]):
        if rec.parameter not in mine:
            own[type_name].append((_renamed(rec, type_name), rloc))


def _renamed(rec: Record, name: str) -> Record:
    return Record(rec.aircraft, rec.equipment_class, name, rec.parameter, rec.temperature,
                  rec.nominal, rec.min, rec.max, rec.unit,
                  f"{rec.source} (inherited by {name})")


# ---------------------------------------------------------------------------- writing files

def to_csv(records: Iterable[Record]) -> str:
    """The flat CSV text of `records` (sorted by key; floats written to round-trip exactly)."""
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(FLAT_COLUMNS)
    for rec in sorted(records, key=lambda r: r.key):
        row = rec.flat()
        w.writerow([repr(v) if isinstance(v, float) else v for v in row.values()])
    return out.getvalue()


def to_json(records: Iterable[Record]) -> str:
    """The flat JSON text of `records` (sorted by key)."""
    items = [rec.flat() for rec in sorted(records, key=lambda r: r.key)]
    return json.dumps(items, indent=1, ensure_ascii=False) + "\n"


def _g(v: float) -> str:
    return f"{v:.12g}"
