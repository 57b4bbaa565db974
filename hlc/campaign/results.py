"""Read what a campaign run left in its folder: manifest, expanded campaign, per-case summaries and
result CSVs (DESIGN.md §5-6).

The report only reads; it never re-runs anything. Everything it needs is loaded here into plain
dataclasses, and every file that is missing or malformed raises a `ReportError` naming the file and
what is wrong, so the CLI can print one line instead of a traceback.

Folder contract (written by `hlc.campaign.run`):

- ``manifest.json``: ``format`` == ``"hlc-campaign/1"``, ``complete`` (bool), ``cases``
  ({case: {"status": "ok" | "failed" | "pending", ...}}); ``campaign``, ``hlc``, ``compiler``,
  ``sundials``, ``created``, ``timings``, ``inputs`` are shown when present.
- ``campaign.json``: ``cases`` (list of case objects with at least ``name``) and optionally
  ``report.plots``. It is the source of the case order and of the case fields (temperature,
  value type, description) used in tables and legend labels.
- ``cases/<case>/summary.json``: required for every case the manifest marks ok or failed, optional
  for pending ones (and for cases the manifest does not list yet: an interrupted campaign).
- ``cases/<case>/result.csv``: read only when a plot needs it.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

FORMAT = "hlc-campaign/1"
STATUSES = ("ok", "failed", "pending")


class ReportError(Exception):
    """A campaign folder file that is missing or malformed: ``str(err)`` is ``"PATH: what"``."""

    def __init__(self, path: Path | str, message: str):
        self.path = Path(path)
        self.message = message
        super().__init__(f"{path}: {message}")


@dataclass(frozen=True)
class Check:
    """One pass/fail criterion evaluated on a case's result (from summary.json)."""

    name: str
    passed: bool
    value: float | None = None
    limit: float | None = None
    op: str = ""
    unit: str = ""


@dataclass
class CaseResult:
    """A case as the report sees it: its definition, its status and what its run summarised."""

    name: str
    spec: dict[str, Any]  # the case object from campaign.json
    status: str  # "ok" | "failed" | "pending"
    exit_code: int | None = None
    wall_time: float | None = None
    figures: dict[str, float | None] = field(default_factory=dict)
    checks: list[Check] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        """A case passes when it ran to the end and every one of its checks passed."""
        return self.status == "ok" and all(c.passed for c in self.checks)


@dataclass
class Campaign:
    """Everything the report shows, loaded and validated from one campaign folder."""

    root: Path
    manifest: dict[str, Any]
    spec: dict[str, Any]  # campaign.json
    cases: list[CaseResult]

    @property
    def name(self) -> str:
        return str(self.manifest.get("campaign") or self.spec.get("name") or self.root.name)

    @property
    def complete(self) -> bool:
        """Complete only if the manifest says so and no case is still pending."""
        return self.manifest["complete"] is True and all(c.status != "pending" for c in self.cases)

    def case_dir(self, name: str) -> Path:
        return self.root / "cases" / name


# ---------------------------------------------------------------------------------------------
# JSON files


def read_json(path: Path, what: str) -> dict[str, Any]:
    """Parse a JSON object file, turning every way it can be wrong into a `ReportError`."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ReportError(path, f"missing {what}") from None
    except OSError as exc:
        raise ReportError(path, f"cannot read {what}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise ReportError(path, f"{what} is not UTF-8 text") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ReportError(path, f"malformed {what}: {exc.msg} at line {exc.lineno} "
                                f"column {exc.colno}") from None
    if not isinstance(data, dict):
        raise ReportError(path, f"malformed {what}: expected a JSON object, "
                                f"got {type(data).__name__}")
    return data


def _require(data: dict[str, Any], key: str, kind: type | tuple[type, ...], path: Path,
             where: str = "") -> Any:
    """Fetch ``data[key]`` and check its JSON type, or say exactly which key is wrong."""
    label = repr(f"{where}{key}")
    if key not in data:
        raise ReportError(path, f"missing key {label}")
    value = data[key]
    kinds = kind if isinstance(kind, tuple) else (kind,)
    bool_ok = bool in kinds  # Python's bool is an int; JSON's true is not a number
    if not isinstance(value, kinds) or (isinstance(value, bool) and not bool_ok):
        names = " or ".join(k.__name__ for k in kinds)
        raise ReportError(path, f"key {label} must be {names}, got {type(value).__name__}")
    return value


def _number(value: Any) -> bool:
    """JSON numbers only: bools are ints in Python but not numbers in a summary."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def load_manifest(root: Path) -> dict[str, Any]:
    """manifest.json, with the keys the report relies on checked."""
    path = root / "manifest.json"
    manifest = read_json(path, "campaign manifest")
    fmt = _require(manifest, "format", str, path)
    if fmt != FORMAT:
        raise ReportError(path, f"unsupported manifest format {fmt!r} (expected {FORMAT!r})")
    _require(manifest, "complete", bool, path)
    cases = _require(manifest, "cases", dict, path)
    for name, entry in cases.items():
        if not isinstance(entry, dict):
            raise ReportError(path, f"cases[{name!r}] must be an object")
        status = _require(entry, "status", str, path, f"cases[{name!r}].")
        if status not in STATUSES:
            raise ReportError(path, f"cases[{name!r}].status is {status!r}, expected one of "
                                    f"{', '.join(STATUSES)}")
    return manifest


def load_spec(root: Path) -> dict[str, Any]:
    """campaign.json: the expanded campaign (case objects in run order, report settings)."""
    path = root / "campaign.json"
    spec = read_json(path, "expanded campaign")
    cases = _require(spec, "cases", list, path)
    seen: set[str] = set()
    for i, case in enumerate(cases):
        if not isinstance(case, dict):
            raise ReportError(path, f"cases[{i}] must be an object")
        name = _require(case, "name", str, path, f"cases[{i}].")
        if not name or "/" in name or "\\" in name or name in (".", ".."):
            raise ReportError(path, f"cases[{i}].name {name!r} is not a valid folder name")
        if name in seen:
            raise ReportError(path, f"case {name!r} is defined twice")
        seen.add(name)
    report = spec.get("report", {})
    if not isinstance(report, dict):
        raise ReportError(path, "key 'report' must be an object")
    return spec


def load_summary(path: Path) -> dict[str, Any]:
    """One case's summary.json, with figure values and checks type-checked."""
    summary = read_json(path, "case summary")
    status = _require(summary, "status", str, path)
    if status not in ("ok", "failed"):
        raise ReportError(path, f"status is {status!r}, expected 'ok' or 'failed'")
    if summary.get("exit_code") is not None and not _number(summary["exit_code"]):
        raise ReportError(path, "key 'exit_code' must be an integer")
    if summary.get("wall_time") is not None and not _number(summary["wall_time"]):
        raise ReportError(path, "key 'wall_time' must be a number")
    figures = summary.get("figures", {})
    if not isinstance(figures, dict):
        raise ReportError(path, "key 'figures' must be an object")
    for key, value in figures.items():
        if value is not None and not _number(value):
            raise ReportError(path, f"figures[{key!r}] must be a number or null")
    checks = summary.get("checks", [])
    if not isinstance(checks, list):
        raise ReportError(path, "key 'checks' must be a list")
    for i, check in enumerate(checks):
        if not isinstance(check, dict):
            raise ReportError(path, f"checks[{i}] must be an object")
        _require(check, "name", str, path, f"checks[{i}].")
        _require(check, "passed", bool, path, f"checks[{i}].")
    return summary


def _check(data: dict[str, Any]) -> Check:
    def num(key: str) -> float | None:
        value = data.get(key)
        return value if _number(value) else None
    return Check(name=data["name"], passed=data["passed"], value=num("value"),
                 limit=num("limit"), op=str(data.get("op") or ""), unit=str(data.get("unit") or ""))


def _case_result(root: Path, spec: dict[str, Any], status: str) -> CaseResult:
    """Combine a case object with its summary; a pending case need not have one yet."""
    name = spec["name"]
    path = root / "cases" / name / "summary.json"
    if status == "pending" and not path.exists():
        return CaseResult(name, spec, "pending")
    summary = load_summary(path)
    return CaseResult(
        name=name, spec=spec, status=summary["status"],
        exit_code=summary.get("exit_code"), wall_time=summary.get("wall_time"),
        figures=dict(summary.get("figures", {})),
        checks=[_check(c) for c in summary.get("checks", [])])


def load_campaign(root: Path) -> Campaign:
    """Load and cross-check manifest.json, campaign.json and every case's summary.json."""
    root = Path(root)
    if not root.is_dir():
        raise ReportError(root, "not a campaign folder (no such directory)")
    manifest = load_manifest(root)
    spec = load_spec(root)
    defined = {c["name"] for c in spec["cases"]}
    for name in manifest["cases"]:
        if name not in defined:
            raise ReportError(root / "manifest.json",
                              f"case {name!r} is not defined in campaign.json")
    cases = [_case_result(root, c, manifest["cases"].get(c["name"], {}).get("status", "pending"))
             for c in spec["cases"]]
    return Campaign(root=root, manifest=manifest, spec=spec, cases=cases)


# ---------------------------------------------------------------------------------------------
# Result CSV


def read_result_csv(path: Path) -> tuple[list[str], np.ndarray]:
    """Read a Dymola/OpenModelica-style result CSV into (column names, rows × columns floats).

    Names may be quoted (``"time","der(x)"``) or not, and a trailing empty column (a trailing
    comma) is ignored. Events are duplicate time rows: they are kept in file order so a plot
    draws the jump. A truncated last row, as a solver failure or a killed run can leave, is
    dropped; any other bad row is a `ReportError` with its line number.
    """
    path = Path(path)
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except FileNotFoundError:
        raise ReportError(path, "missing result file") from None
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise ReportError(path, f"cannot read result CSV: {exc}") from None
    names = _header(path, rows)
    data = _rows(path, rows[1:], len(names))
    return names, data


def _header(path: Path, rows: list[list[str]]) -> list[str]:
    """Column names, checked: first column is ``time``, no empty or duplicate names."""
    if not rows:
        raise ReportError(path, "empty result CSV (no header row)")
    names = [n.strip() for n in rows[0]]
    if names and names[-1] == "":
        names.pop()
    if not names or names[0] != "time":
        raise ReportError(path, f"first column must be 'time', got {names[0] if names else ''!r}")
    for i, name in enumerate(names):
        if not name:
            raise ReportError(path, f"column {i + 1} has an empty name")
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise ReportError(path, f"duplicate column names: {', '.join(dupes)}")
    return names


def _rows(path: Path, rows: list[list[str]], width: int) -> np.ndarray:
    """Parse data rows as floats; blank lines are skipped, a bad last row is dropped."""
    numbered = [(i + 2, r) for i, r in enumerate(rows) if any(f.strip() for f in r)]
    values: list[list[float]] = []
    for k, (line, row) in enumerate(numbered):
        if len(row) == width + 1 and row[-1].strip() == "":
            row = row[:-1]
        parsed = _floats(row) if len(row) == width else None
        if parsed is None:
            if k == len(numbered) - 1:
                break  # truncated final row of an interrupted run
            raise ReportError(path, f"line {line}: expected {width} numbers, got {row!r}")
        values.append(parsed)
    return np.array(values, dtype=float).reshape(len(values), width)


def _floats(row: list[str]) -> list[float] | None:
    try:
        return [float(f) for f in row]
    except ValueError:
        return None


def column(names: list[str], data: np.ndarray, name: str) -> np.ndarray | None:
    """One named column of a result, or None when the result has no such signal."""
    try:
        return data[:, names.index(name)]
    except ValueError:
        return None


def is_finite_number(value: Any) -> bool:
    """True for a number that can be printed as one (not None, NaN or infinite)."""
    return _number(value) and math.isfinite(value)
