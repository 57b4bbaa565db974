"""Resolution: the SI parameter values of one equipment record at one temperature.

For each parameter of the record (aircraft, name) the tabulated points are converted to the
definition's SI unit and interpolated linearly in temperature; outside the tabulated range the
request fails with the range in the message, unless extrapolation is allowed (then linear from
the two nearest points, or constant if only one point exists). The value type picks the
column: ``nominal``, ``min``, ``max``, or ``worst`` (the definition's adverse direction:
``max`` -> max, ``min`` -> min, ``none`` -> nominal). Every `Bound` names the records it was
computed from and the revision, so a campaign can copy exactly those records.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Mapping

from hlc.kpd import units
from hlc.kpd.errors import KpdError, KpdUsageError
from hlc.kpd.model import Record, RecordKey
from hlc.kpd.repository import Repository
from hlc.kpd.schema import definition

VALUE_TYPES = ("nominal", "min", "max", "worst")


@dataclass(frozen=True, slots=True)
class Bound:
    """A resolved parameter value in SI, with where it came from."""

    parameter: str
    value: float
    unit: str  # the definition's SI unit
    column: str  # the column interpolated: nominal | min | max
    records: tuple[RecordKey, ...]  # the tabulated points used (one or two)
    revision: int
    extrapolated: bool = False


def resolve(repo: Repository, aircraft: str, name: str, temperature: float,
            value_type: str = "nominal", revision: int | None = None,
            allow_extrapolation: bool = False, *,
            equipment_class: str | None = None) -> dict[str, Bound]:
    """The parameters of KPD record `name` of `aircraft` at `temperature` [degC], in SI."""
    if value_type not in VALUE_TYPES:
        raise KpdUsageError(f"unknown value type '{value_type}' (use one of "
                            f"{', '.join(VALUE_TYPES)})")
    rev = revision if revision is not None else repo.head()
    if rev is None:
        raise KpdError("the KPD database is empty")
    recs = repo.records(rev, aircraft=aircraft, name=name, equipment_class=equipment_class)
    if not recs:
        raise KpdError(f"no KPD record '{name}' for aircraft '{aircraft}' in revision {rev}")
    classes = sorted({r.equipment_class for r in recs})
    if len(classes) > 1:
        raise KpdError(f"KPD record '{name}' of '{aircraft}' exists for several classes "
                       f"({', '.join(classes)}); name the class")
    by_param: dict[str, list[Record]] = {}
    for r in recs:
        by_param.setdefault(r.parameter, []).append(r)
    return {p: _bound(points, temperature, value_type, rev, allow_extrapolation)
            for p, points in sorted(by_param.items())}


def _bound(points: list[Record], temperature: float, value_type: str, rev: int,
           extrapolate: bool) -> Bound:
    first = points[0]
    d = definition(first.equipment_class, first.parameter)
    if d is None:
        raise KpdError(f"{first.key}: no definition of {first.equipment_class}."
                       f"{first.parameter}")
    column = value_type
    if value_type == "worst":
        column = {"max": "max", "min": "min"}.get(d.adverse, "nominal")
    pts = sorted(points, key=lambda r: r.temperature)
    for r in pts:
        if not units.same_dimension(r.unit, d.si_unit):
            raise KpdError(f"{r.key}: unit mismatch: '{r.unit}' for {d.si_unit}")
    xs = [r.temperature for r in pts]
    ys = [units.to_si(getattr(r, column), r.unit) for r in pts]
    what = f"{first.name} {first.parameter}"

    def bound(value: float, used: list[Record], extrapolated: bool = False) -> Bound:
        return Bound(first.parameter, value, d.si_unit, column,
                     tuple(r.key for r in used), rev, extrapolated)

    for k, x in enumerate(xs):
        if x == temperature:
            return bound(ys[k], [pts[k]])
    lo, hi = xs[0], xs[-1]
    if lo < temperature < hi:
        k = next(i for i in range(1, len(xs)) if xs[i] > temperature)
        return bound(_lerp(xs[k - 1], ys[k - 1], xs[k], ys[k], temperature), pts[k - 1:k + 1])
    if not extrapolate:
        raise KpdError(f"{what}: temperature {temperature:g} degC is outside the tabulated "
                       f"range {lo:g} .. {hi:g} degC (extrapolation not allowed)")
    if len(xs) == 1:
        return bound(ys[0], pts, True)
    k = 1 if temperature < lo else len(xs) - 1
    return bound(_lerp(xs[k - 1], ys[k - 1], xs[k], ys[k], temperature), pts[k - 1:k + 1], True)


def _lerp(x0: float, y0: float, x1: float, y1: float, x: float) -> float:
    return y0 + (y1 - y0) * (x - x0) / (x1 - x0)


def records_used(repo: Repository, resolved: Iterable[Mapping[str, Bound]]) -> list[Record]:
    """The stored records behind one or more resolutions (for the campaign folder copy),
    sorted by key and without repetitions."""
    wanted: dict[int, set[RecordKey]] = {}
    for result in resolved:
        for b in result.values():
            wanted.setdefault(b.revision, set()).update(b.records)
    out: dict[RecordKey, Record] = {}
    for rev, keys in wanted.items():
        for rec in repo.records(rev):
            if rec.key in keys:
                out.setdefault(rec.key, rec)
    return [out[k] for k in sorted(out)]
