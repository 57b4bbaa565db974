"""Figures and requirement checks of a case, computed from its result CSV.

A measure takes one recorded signal over an optional time window [after, before] and reduces
it with a statistic (max, min, max_abs, mean, mean_abs, final, initial, std, range, ripple:
the RMS deviation from the signal's straight-line trend over the window, i.e. how much it
oscillates about a slowly varying level, first_time: the first time the signal is nonzero,
e.g. a monitor's trip, or last_time: the last time it is nonzero, e.g. when the drive stopped).
A check compares that value with its limit (`op` one of <= < >= > ==); a check whose value
cannot be computed (a missing signal, an empty window, a signal that never becomes nonzero)
fails.
"""

from __future__ import annotations

import math
import operator
from pathlib import Path
from typing import Any

import numpy as np

from hlc.campaign.results import ReportError, column, read_result_csv

_OPS = {"<=": operator.le, "<": operator.lt, ">=": operator.ge, ">": operator.gt,
        "==": operator.eq}


def statistic(t: np.ndarray, y: np.ndarray, stat: str) -> float | None:
    if len(y) == 0:
        return None
    if stat in ("first_time", "last_time"):
        hits = np.nonzero(y != 0)[0]
        return float(t[hits[0 if stat == "first_time" else -1]]) if len(hits) else None
    if stat == "ripple":
        return _ripple(t, y)
    if stat in ("mean", "mean_abs"):  # time-weighted (trapezoid): event rows do not count twice
        v = np.abs(y) if stat == "mean_abs" else y
        span = t[-1] - t[0]
        return float(np.trapezoid(v, t) / span) if span > 0 else float(v[0])
    fn = {"max": np.max, "min": np.min, "max_abs": lambda v: np.max(np.abs(v)),
          "final": lambda v: v[-1], "initial": lambda v: v[0], "std": np.std,
          "range": np.ptp}[stat]
    return float(fn(y))


def _ripple(t: np.ndarray, y: np.ndarray) -> float | None:
    """RMS of y minus its least-squares line in t, time-weighted (event rows count once)."""
    t_unique, first = np.unique(t, return_index=True)  # an event's left limit
    if len(t_unique) < 3:
        return None
    y_unique = y[first]
    slope, offset = np.polyfit(t_unique, y_unique, 1)
    residual = y_unique - (slope * t_unique + offset)
    return float(np.sqrt(np.trapezoid(residual**2, t_unique) / (t_unique[-1] - t_unique[0])))


def measure(names: list[str], data: np.ndarray, m: dict[str, Any]) -> float | None:
    y = column(names, data, m["signal"])
    if y is None:
        return None
    t = data[:, 0]
    keep = np.ones(len(t), dtype=bool)
    if m.get("after") is not None:
        keep &= t >= m["after"]
    if m.get("before") is not None:
        keep &= t <= m["before"]
    value = statistic(t[keep], y[keep], m["stat"])
    return value if value is None or math.isfinite(value) else None


def evaluate(result_csv: Path, case: dict[str, Any]) -> dict[str, Any]:
    """{"figures": {name: value}, "checks": [{name, passed, value, limit, op, unit}]}."""
    try:
        names, data = read_result_csv(result_csv)
    except ReportError:
        names, data = [], np.zeros((0, 1))
    figures = {m["name"]: measure(names, data, m) for m in case.get("figures", [])}
    checks = []
    for m in case.get("checks", []):
        value = measure(names, data, m)
        passed = value is not None and bool(_OPS[m["op"]](value, m["limit"]))
        checks.append({"name": m["name"], "passed": passed, "value": value,
                       "limit": m["limit"], "op": m["op"], "unit": m.get("unit", "")})
    return {"figures": figures, "checks": checks}
