"""The parameters of library/HighLift/Equipment/<Class>.hlm read from the text: name -> (SI unit
or None, default value or None when it is not a plain expression), and the `kpd` default."""

from __future__ import annotations

import ast
import math
import re
from pathlib import Path

EQUIPMENT = Path(__file__).resolve().parents[2] / "library" / "HighLift" / "Equipment"

_PARAM = re.compile(r'^\s*(?:final\s+)?parameter\s+(?P<type>[\w.]+)\s+(?P<name>\w+)'
                    r'(?P<mods>\([^)]*\))?\s*=\s*(?P<expr>[^"]+?)\s*"')
_KPD = re.compile(r'^\s*parameter\s+String\s+kpd\s*=\s*"([^"]*)"')
_SI = {"SI.Torque": "N.m", "SI.AngularVelocity": "rad/s", "SI.Inertia": "kg.m2",
       "SI.Efficiency": "1", "SI.RotationalSpringConstant": "N.m/rad", "SI.Angle": "rad",
       "SI.Time": "s", "SI.Pressure": "Pa", "SI.VolumeFlowRate": "m3/s",
       "SI.Resistance": "Ohm", "SI.Inductance": "H", "SI.Length": "m",
       "SI.RotationalDampingConstant": "N.m.s/rad"}


def _value(expr: str) -> float | None:
    tree = ast.parse(expr.replace("Constants.pi", "pi"), mode="eval")
    for node in ast.walk(tree):
        if isinstance(node, ast.Name) and node.id != "pi":
            return None  # refers to another parameter or to Constants.inf
        if isinstance(node, ast.Attribute):
            return None
    return float(eval(compile(tree, "<hlm>", "eval"), {"__builtins__": {}}, {"pi": math.pi}))


def library_parameters(cls: str) -> tuple[str, dict[str, tuple[str | None, float | None]]]:
    kpd = ""
    params: dict[str, tuple[str | None, float | None]] = {}
    for line in (EQUIPMENT / f"{cls}.hlm").read_text().splitlines():
        if m := _KPD.match(line):
            kpd = m.group(1)
            continue
        m = _PARAM.match(line)
        if not m or m["type"] in ("String", "Boolean"):
            continue
        unit = _SI.get(m["type"])
        if mods := m["mods"]:
            if u := re.search(r'unit="([^"]*)"', mods):
                unit = u.group(1)
        params[m["name"]] = (unit, _value(m["expr"]))
    return kpd, params
