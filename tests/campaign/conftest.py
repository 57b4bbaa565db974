"""A synthetic campaign folder, laid out as `hlc campaign run` writes it, for the report tests.

Four cases with small result CSVs made from known functions:

- ``ext_m55_nominal``: ok, every check passes; its description holds a ``<script>`` tag (escaping);
  its CSV has an event (duplicate time row);
- ``ext_p20_nominal``: ok, the torque check fails;
- ``ext_p20_max``: the run failed (exit code 3), quoted CSV names, a truncated last row;
- ``ret_p20_nominal``: ok, but its CSV lacks ``pcu.tau_out``, which the ``retraction`` plot asks
  for: one missing-signal warning.

``make_campaign(root, complete=False)`` adds a pending case without any results.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

EVIL = '<script>alert("pwned")</script> & cold soak'


def _case(name: str, temperature: int, value_type: str, procedure: str,
          description: str) -> dict[str, Any]:
    return {"name": name, "description": description, "temperature": temperature,
            "value_type": value_type, "stop_time": 4, "procedure": procedure,
            "checks": [], "signals": ["pcu.tau_out", "pcu.w"]}


CASES = [
    _case("ext_m55_nominal", -55, "nominal", "extension", EVIL),
    _case("ext_p20_nominal", 20, "nominal", "extension", "warm extension"),
    _case("ext_p20_max", 20, "max", "extension", "warm extension, max drag"),
    _case("ret_p20_nominal", 20, "nominal", "retraction", "warm retraction"),
]
PENDING = _case("ret_m55_nominal", -55, "nominal", "retraction", "not run yet")

PLOTS = [
    {"name": "drive_torque", "title": "Normalized drive torque", "y": ["pcu.tau_out"],
     "cases": ["ext_*"], "normalize": 500.0, "ylabel": "tau / 500 N.m", "xlabel": "time [s]",
     "label": "{temperature} °C {value_type}"},
    {"name": "retraction", "title": "Retraction speed and torque", "y": ["pcu.w", "pcu.tau_out"],
     "cases": ["ret_*"], "normalize": None, "ylabel": "rad/s, N.m", "xlabel": "time [s]",
     "label": "{name}"},
]


def _check(name: str, passed: bool, value: float, limit: float, unit: str) -> dict[str, Any]:
    return {"name": name, "passed": passed, "value": value, "limit": limit, "op": "<=",
            "unit": unit}


SUMMARIES = {
    "ext_m55_nominal": {"status": "ok", "exit_code": 0, "wall_time": 1.25,
                        "figures": {"max_drive_torque": 341.2, "extension_time": 27.5},
                        "checks": [_check("max drive torque", True, 341.2, 400, "N.m"),
                                   _check("asymmetry", True, 0.01, 0.05, "deg")]},
    "ext_p20_nominal": {"status": "ok", "exit_code": 0, "wall_time": 1.0,
                        "figures": {"max_drive_torque": 450.0, "extension_time": 26.0},
                        "checks": [_check("max drive torque", False, 450.0, 400, "N.m"),
                                   _check("asymmetry", True, 0.02, 0.05, "deg")]},
    "ext_p20_max": {"status": "failed", "exit_code": 3, "wall_time": 0.5,
                    "figures": {"max_drive_torque": 120.5}, "checks": []},
    "ret_p20_nominal": {"status": "ok", "exit_code": 0, "wall_time": 0.75,
                        "figures": {"max_drive_torque": 30, "extension_time": None},
                        "checks": [_check("asymmetry", True, 0.0, 0.05, "deg")]},
}


def _num(x: float) -> str:
    return repr(float(x))


def _torque_csv(gain: float, t_end: float = 4.0) -> str:
    """tau = gain * (1 + t), w = 10 t, with an event (duplicate time row) at t = 2."""
    lines = ["time,pcu.tau_out,pcu.w"]
    times = [i * 0.5 for i in range(int(t_end / 0.5) + 1)]
    for t in times:
        lines.append(f"{_num(t)},{_num(gain * (1 + t))},{_num(10 * t)}")
        if t == 2.0:
            lines.append(f"{_num(t)},{_num(gain * (1 + t) + 5)},{_num(10 * t)}")
    return "\n".join(lines) + "\n"


def _failed_csv() -> str:
    """Quoted names, partial results up to t = 1.5, and a truncated row where the run died."""
    rows = [f"{_num(t)},{_num(80 * (1 + t))},{_num(10 * t)}" for t in (0.0, 0.5, 1.0, 1.5)]
    return '"time","pcu.tau_out","pcu.w"\n' + "\n".join(rows) + "\n2.0,24\n"


def _retraction_csv() -> str:
    """No pcu.tau_out column: the retraction plot must skip that line with a warning."""
    rows = [f"{_num(t)},{_num(-10 * t)}" for t in (0.0, 1.0, 2.0, 3.0, 4.0)]
    return "time,pcu.w\n" + "\n".join(rows) + "\n"


RESULTS = {
    "ext_m55_nominal": _torque_csv(100.0),
    "ext_p20_nominal": _torque_csv(25.0),
    "ext_p20_max": _failed_csv(),
    "ret_p20_nominal": _retraction_csv(),
}


def _write_json(path: Path, data: dict[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2, ensure_ascii=False) + "\n", encoding="utf-8")


def make_campaign(root: Path, complete: bool = True) -> Path:
    """Write the synthetic campaign folder under ``root`` and return it."""
    cases = CASES + ([] if complete else [PENDING])
    manifest_cases: dict[str, Any] = {}
    for case in CASES:
        case_dir = root / "cases" / case["name"]
        _write_json(case_dir / "case.json", case)
        _write_json(case_dir / "summary.json", SUMMARIES[case["name"]])
        (case_dir / "result.csv").write_text(RESULTS[case["name"]])
        (case_dir / "log.txt").write_text("log\n")
        manifest_cases[case["name"]] = {"status": SUMMARIES[case["name"]]["status"],
                                        "files": {}}
    if not complete:
        _write_json(root / "cases" / PENDING["name"] / "case.json", PENDING)
        manifest_cases[PENDING["name"]] = {"status": "pending", "files": {}}
    (root / "inputs").mkdir(parents=True, exist_ok=True)
    (root / "inputs" / "campaign.toml").write_text("# input\n")
    _write_json(root / "manifest.json", {
        "format": "hlc-campaign/1", "campaign": "lrx350_tp01", "complete": complete,
        "hlc": "0.1.0", "compiler": "gcc 12.2.0", "sundials": "6.4.1",
        "created": "2026-12-14T23:00:00Z", "timings": {"build": 12.5, "run": 4.0},
        "inputs": {"inputs/campaign.toml": "ab" * 32}, "cases": manifest_cases})
    _write_json(root / "campaign.json", {"name": "lrx350_tp01", "cases": cases,
                                         "report": {"plots": PLOTS}})
    return root


@pytest.fixture
def campaign_dir(tmp_path: Path) -> Path:
    """A complete synthetic campaign folder (see the module docstring)."""
    return make_campaign(tmp_path / "camp")


@pytest.fixture
def incomplete_campaign_dir(tmp_path: Path) -> Path:
    """The same campaign interrupted: the manifest says incomplete and one case is pending."""
    return make_campaign(tmp_path / "camp", complete=False)
