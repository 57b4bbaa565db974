"""The model input file (TOML): aircraft, topology, KPD source and test procedures of a campaign.

`load(path)` reads and checks one file into a `ModelInput`; every problem is a `CampaignError`
naming the file, the key path (`procedure[2].faults[0].equipment`) and, where the text shows
it, the line. `write_init` writes the file `hlc campaign init` starts a campaign with: the
equipment instances of the topology with their class, KPD name and bound parameter set. The
format is documented in docs/campaigns.md.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import tomli_w

FORMAT = "hlc-model-input/1"
VALUE_TYPES = ("nominal", "min", "max", "worst")
STATS = ("max", "min", "max_abs", "mean", "mean_abs", "final", "initial", "std", "range",
         "ripple", "first_time", "last_time")
OPS = ("<=", "<", ">=", ">", "==")
FAULT_KINDS = ("disconnection", "jam")
ARTIFACTS = ("executable", "fmu")  # [build] artifact: run the cases, or write an FMU of each


class CampaignError(Exception):
    """A problem with a campaign's input, located (file, key path, line) where possible."""

    def __init__(self, message: str, file: Path | str | None = None, where: str | None = None,
                 line: int | None = None):
        self.message, self.file, self.where, self.line = message, file, where, line
        loc = ":".join(str(p) for p in (file, line) if p is not None)
        text = f"{where}: {message}" if where else message
        super().__init__(f"{loc}: {text}" if loc else text)


@dataclass(frozen=True)
class Equipment:
    instance: str
    equipment_class: str
    kpd: str


@dataclass(frozen=True)
class Fault:
    kind: str  # disconnection | jam
    equipment: tuple[str, ...]  # several: a sweep over fault locations
    time: float
    time_constant: float | None
    max_torque: float | None  # jam: the equipment's T_jam (its own reference side)


@dataclass(frozen=True)
class Measure:
    """A figure (no limit) or a check (op and limit) computed from one recorded signal."""
    name: str
    signal: str
    stat: str
    op: str | None = None
    limit: float | None = None
    unit: str = ""
    after: float | None = None
    before: float | None = None


@dataclass(frozen=True)
class Procedure:
    name: str
    description: str
    stop_time: float
    interval: float
    tolerance: float
    temperatures: tuple[float, ...]
    value_types: tuple[str, ...]
    command: dict[str, float]
    air_loads: dict[str, dict[str, Any]]
    faults: tuple[Fault, ...]
    monitoring: dict[str, float]
    parameters: dict[str, float]
    signals: tuple[str, ...]
    figures: tuple[Measure, ...]
    checks: tuple[Measure, ...]


@dataclass
class ModelInput:
    path: Path
    text: str
    name: str
    aircraft: str
    topology: Path
    model: str | None
    kpd_source: str | None
    kpd_revision: int | None
    allow_extrapolation: bool
    equipment: dict[str, Equipment]
    interface: dict[str, Any]
    procedures: list[Procedure]
    plots: list[dict[str, Any]] = field(default_factory=list)
    # [build]: {"artifact": "executable"} or {"artifact": "fmu", "fmi": 2|3, "kind": ...}
    build: dict[str, Any] = field(default_factory=lambda: {"artifact": "executable"})


# ---- reading ---------------------------------------------------------------------------------

def load(path: Path) -> ModelInput:
    """Read and check a model input file."""
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise CampaignError(f"cannot read the model input file: {exc.strerror}", path) from None
    try:
        text = raw.decode("utf-8")
        data = tomllib.loads(text)
    except UnicodeDecodeError:
        raise CampaignError("not UTF-8 text", path) from None
    except tomllib.TOMLDecodeError as exc:
        found = re.search(r"\(at line (\d+)", str(exc))
        line = int(found.group(1)) if found else None
        msg = str(exc).split(" (at line")[0]
        raise CampaignError(f"malformed TOML: {msg}", path, line=line) from None
    return _Reader(path, text).model_input(data)


class _Reader:
    """Typed access to the parsed TOML with located errors."""

    def __init__(self, path: Path, text: str):
        self.path, self.text = path, text

    def fail(self, where: str, message: str, needle: str | None = None) -> CampaignError:
        return CampaignError(message, self.path, where, self._line(where, needle))

    def _line(self, where: str, needle: str | None) -> int | None:
        """The line of the key (or of `needle`) the key path points at, if it can be found."""
        lines = self.text.splitlines()
        start = 0
        m = re.match(r"procedure\[(\d+)\]", where)
        if m:
            seen = -1
            for k, line in enumerate(lines):
                if re.match(r"\s*\[\[\s*procedure\s*\]\]", line):
                    seen += 1
                    if seen == int(m.group(1)):
                        start = k
                        break
        key = needle or re.split(r"[.\[]", where.split(".")[-1])[0]
        pattern = re.compile(rf"(^|[\s{{,\[])\"?{re.escape(key)}\"?\s*=" if needle is None
                             else re.escape(key))
        for k in range(start, len(lines)):
            if pattern.search(lines[k]):
                return k + 1
        return None

    def table(self, data: Any, where: str) -> dict[str, Any]:
        if not isinstance(data, dict):
            raise self.fail(where, f"expected a table, got {_kind(data)}")
        return data

    def string(self, data: dict[str, Any], key: str, where: str, default: str | None = None,
               required: bool = True) -> str | None:
        if key not in data:
            if required and default is None:
                raise self.fail(where, f"missing key '{key}'")
            return default
        v = data[key]
        if not isinstance(v, str) or not v:
            raise self.fail(f"{where}.{key}" if where else key,
                            f"expected a non-empty string, got {_kind(v)}")
        return v

    def number(self, data: dict[str, Any], key: str, where: str, default: float | None = None,
               positive: bool = False, required: bool = True) -> float | None:
        loc = f"{where}.{key}" if where else key
        if key not in data:
            if required and default is None:
                raise self.fail(where, f"missing key '{key}'")
            return default
        v = data[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise self.fail(loc, f"expected a number, got {_kind(v)}")
        if positive and not v > 0:
            raise self.fail(loc, f"must be positive, got {v}")
        return float(v)

    def numbers(self, data: dict[str, Any], where: str) -> dict[str, float]:
        out = {}
        for k, v in self.table(data, where).items():
            if isinstance(v, bool):
                v = 1.0 if v else 0.0
            if not isinstance(v, (int, float)) or not math.isfinite(v):
                raise self.fail(f"{where}.{k}", f"expected a number, got {_kind(v)}", k)
            out[k] = float(v)
        return out

    def one_or_many(self, data: dict[str, Any], key: str, where: str, kind: type,
                    default: Any) -> tuple[Any, ...]:
        v = data.get(key, default)
        items = v if isinstance(v, list) else [v]
        loc = f"{where}.{key}"
        if not items:
            raise self.fail(loc, "empty list")
        for x in items:
            ok = (isinstance(x, (int, float)) and not isinstance(x, bool)) if kind is float \
                else isinstance(x, kind)
            if not ok:
                raise self.fail(loc, f"expected {'a number' if kind is float else 'a string'} "
                                f"or a list of them, got {_kind(x)}")
        if len(set(items)) != len(items):
            raise self.fail(loc, "repeated entries")
        return tuple(float(x) if kind is float else x for x in items)

    # ---- the sections ------------------------------------------------------------------------

    def model_input(self, data: dict[str, Any]) -> ModelInput:
        camp = self.table(data.get("campaign"), "campaign") if "campaign" in data else None
        if camp is None:
            raise self.fail("", "missing table [campaign]")
        fmt = camp.get("format", FORMAT)
        if fmt != FORMAT:
            raise self.fail("campaign.format", f"unknown format '{fmt}' (expected '{FORMAT}')")
        name = self.string(camp, "name", "campaign")
        if not re.fullmatch(r"[A-Za-z0-9_][A-Za-z0-9_.-]*", name):
            raise self.fail("campaign.name", f"'{name}' is not a plain name (letters, digits, "
                            "'_', '.', '-')")
        topology = self.path.parent / self.string(camp, "topology", "campaign")
        kpd = self.table(camp.get("kpd", {}), "campaign.kpd")
        revision = kpd.get("revision")
        if revision is not None and (isinstance(revision, bool) or not isinstance(revision, int)
                                     or revision < 1):
            raise self.fail("campaign.kpd.revision", f"expected a revision number, got "
                            f"{_kind(revision)}")
        source = self.string(kpd, "source", "campaign.kpd", required=False)
        if source is not None and source != "default" and "://" not in source:
            source = str((self.path.parent / source))
        extrapolate = kpd.get("allow_extrapolation", False)
        if not isinstance(extrapolate, bool):
            raise self.fail("campaign.kpd.allow_extrapolation", "expected true or false")
        equipment = {}
        for inst, spec in self.table(data.get("equipment", {}), "equipment").items():
            where = f"equipment.{inst}"
            spec = self.table(spec, where)
            equipment[inst] = Equipment(inst, self.string(spec, "class", where),
                                        self.string(spec, "kpd", where))
        interface = self.table(data.get("interface", {}), "interface")
        defaults = self.table(data.get("defaults", {}), "defaults")
        procs = data.get("procedure", [])
        if not isinstance(procs, list) or not procs:
            raise self.fail("procedure", "no [[procedure]] defined (a campaign needs at least "
                            "one test procedure)")
        procedures = [self.procedure(self.table(p, f"procedure[{k}]"), defaults, k)
                      for k, p in enumerate(procs)]
        names = [p.name for p in procedures]
        for k, n in enumerate(names):
            if n in names[:k]:
                raise self.fail(f"procedure[{k}].name", f"procedure '{n}' is defined twice",
                                f'"{n}"')
        report = self.table(data.get("report", {}), "report")
        plots = report.get("plot", [])
        if not isinstance(plots, list):
            raise self.fail("report.plot", "expected [[report.plot]] tables")
        return ModelInput(
            path=self.path, text=self.text, name=name,
            aircraft=self.string(camp, "aircraft", "campaign"), topology=topology,
            model=self.string(camp, "model", "campaign", required=False),
            kpd_source=source, kpd_revision=revision, allow_extrapolation=extrapolate,
            equipment=equipment, interface=interface, procedures=procedures,
            plots=[self.table(p, f"report.plot[{k}]") for k, p in enumerate(plots)],
            build=self.build(self.table(data.get("build", {}), "build")))

    def build(self, b: dict[str, Any]) -> dict[str, Any]:
        """[build] artifact = "executable" (run the cases) or "fmu" (with fmi = 2|3 and
        kind = "cs"|"me"|"both": write an FMU of each case instead, docs/fmu.md)."""
        extra = set(b) - {"artifact", "fmi", "kind"}
        if extra:
            raise self.fail(f"build.{sorted(extra)[0]}", "unknown key")
        artifact = self.string(b, "artifact", "build", "executable")
        if artifact not in ARTIFACTS:
            raise self.fail("build.artifact", f"unknown artifact '{artifact}' (use "
                            f"{' or '.join(ARTIFACTS)})", f'"{artifact}"')
        if artifact == "executable":
            if "fmi" in b or "kind" in b:
                raise self.fail("build.fmi" if "fmi" in b else "build.kind",
                                'goes with artifact = "fmu"')
            return {"artifact": artifact}
        fmi = b.get("fmi", 2)
        if isinstance(fmi, bool) or fmi not in (2, 3):
            raise self.fail("build.fmi", f"expected 2 or 3, got {_kind(fmi)}")
        kind = self.string(b, "kind", "build", "cs")
        if kind not in ("cs", "me", "both"):
            raise self.fail("build.kind", f"'{kind}' is not cs, me or both", f'"{kind}"')
        return {"artifact": artifact, "fmi": int(fmi), "kind": kind}

    def procedure(self, p: dict[str, Any], defaults: dict[str, Any], k: int) -> Procedure:
        where = f"procedure[{k}]"
        merged = {**defaults, **p}
        name = self.string(p, "name", where)
        if not re.fullmatch(r"[A-Za-z0-9_][A-Za-z0-9_.-]*", name):
            raise self.fail(f"{where}.name", f"'{name}' is not a plain name")
        vts = self.one_or_many(merged, "value_type", where, str, "nominal")
        for vt in vts:
            if vt not in VALUE_TYPES:
                raise self.fail(f"{where}.value_type", f"unknown value type '{vt}' (use "
                                f"{', '.join(VALUE_TYPES)})", f'"{vt}"')
        air_loads = {}
        for gra, spec in self.table(merged.get("air_loads", {}), f"{where}.air_loads").items():
            air_loads[gra] = self.air_load(self.table(spec, f"{where}.air_loads.{gra}"),
                                           f"{where}.air_loads.{gra}")
        faults = tuple(self.fault(self.table(f, f"{where}.faults[{j}]"), f"{where}.faults[{j}]")
                       for j, f in enumerate(merged.get("faults", [])))
        if sum(len(f.equipment) > 1 for f in faults) > 1:
            raise self.fail(f"{where}.faults", "only one fault may sweep over several equipment")
        signals = self.one_or_many(merged, "signals", where, str, []) if merged.get("signals") \
            else ()
        return Procedure(
            name=name, description=self.string(p, "description", where, "", required=False)
            or "", stop_time=self.number(merged, "stop_time", where, positive=True),
            interval=self.number(merged, "interval", where, positive=True),
            tolerance=self.number(merged, "tolerance", where, 1e-6, positive=True),
            temperatures=self.one_or_many(merged, "temperature", where, float, 20.0),
            value_types=vts,
            command=self.numbers(merged.get("command", {}), f"{where}.command"),
            air_loads=air_loads, faults=faults,
            monitoring=self.numbers(merged.get("monitoring", {}), f"{where}.monitoring"),
            parameters=self.numbers(merged.get("parameters", {}), f"{where}.parameters"),
            signals=signals,
            figures=tuple(self.measure(self.table(m, f"{where}.figures[{j}]"),
                                       f"{where}.figures[{j}]", False)
                          for j, m in enumerate(merged.get("figures", []))),
            checks=tuple(self.measure(self.table(m, f"{where}.checks[{j}]"),
                                      f"{where}.checks[{j}]", True)
                         for j, m in enumerate(merged.get("checks", []))))

    def air_load(self, spec: dict[str, Any], where: str) -> dict[str, Any]:
        kinds = [k for k in ("factor", "constant", "table") if k in spec]
        if len(kinds) != 1:
            raise self.fail(where, "give exactly one of factor (T/T_ref on the model's table), "
                            "constant (N.m) or table ([[x, N.m], ...])")
        extra = set(spec) - {"factor", "constant", "table", "over"}
        if extra:
            raise self.fail(f"{where}.{sorted(extra)[0]}", "unknown key")
        if "over" in spec and (kinds[0] != "table" or spec["over"] not in ("angle", "time")):
            raise self.fail(f"{where}.over", "`over` goes with a table: \"angle\" (the GRA "
                            "output angle, rad) or \"time\" (s)")
        if kinds[0] == "table":
            rows = spec["table"]
            if (not isinstance(rows, list) or not rows or
                    not all(isinstance(r, list) and len(r) == 2 and
                            all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                for x in r) for r in rows)):
                raise self.fail(f"{where}.table", "expected a list of [x, torque] pairs")
            return {"table": [[float(a), float(b)] for a, b in rows],
                    **({"over": spec["over"]} if "over" in spec else {})}
        return {kinds[0]: self.number(spec, kinds[0], where)}

    def fault(self, f: dict[str, Any], where: str) -> Fault:
        kind = self.string(f, "type", where)
        if kind not in FAULT_KINDS:
            raise self.fail(f"{where}.type", f"unknown fault type '{kind}' (use "
                            f"{' or '.join(FAULT_KINDS)})", f'"{kind}"')
        equipment = self.one_or_many(f, "equipment", where, str, None) if "equipment" in f \
            else None
        if equipment is None:
            raise self.fail(where, "missing key 'equipment'")
        return Fault(kind, equipment, self.number(f, "time", where),
                     self.number(f, "time_constant", where, positive=True, required=False),
                     self.number(f, "max_torque", where, required=False)
                     if kind == "jam" else None)

    def measure(self, m: dict[str, Any], where: str, check: bool) -> Measure:
        stat = self.string(m, "stat", where, "max")
        if stat not in STATS:
            raise self.fail(f"{where}.stat", f"unknown statistic '{stat}' (use "
                            f"{', '.join(STATS)})", f'"{stat}"')
        op = limit = None
        if check:
            op = self.string(m, "op", where, "<=")
            if op not in OPS:
                raise self.fail(f"{where}.op", f"unknown comparison '{op}' (use "
                                f"{' '.join(OPS)})", f'"{op}"')
            limit = self.number(m, "limit", where)
        return Measure(self.string(m, "name", where), self.string(m, "signal", where), stat,
                       op, limit, self.string(m, "unit", where, "", required=False) or "",
                       self.number(m, "after", where, required=False),
                       self.number(m, "before", where, required=False))


def _kind(v: Any) -> str:
    if isinstance(v, bool):
        return "a boolean"
    return {str: "a string", int: "an integer", float: "a number", list: "a list",
            dict: "a table"}.get(type(v), type(v).__name__)


# ---- writing (hlc campaign init) ---------------------------------------------------------------

def write_init(path: Path, *, name: str, aircraft: str, topology: Path, model: str | None,
               kpd_source: str, kpd_revision: int, temperature: float,
               equipment: dict[str, tuple[str, str, dict[str, float]]]) -> None:
    """Write a new model input file: the campaign, its equipment with the parameter sets bound
    at `temperature` (nominal; for reading, a test case binds its own), and one example
    procedure to edit."""
    try:
        rel = topology.resolve().relative_to(path.parent.resolve())
    except ValueError:
        rel = topology.resolve()
    doc: dict[str, Any] = {
        "campaign": {"format": FORMAT, "name": name, "aircraft": aircraft,
                     "topology": str(rel), **({"model": model} if model else {}),
                     "kpd": {"source": kpd_source, "revision": kpd_revision}},
        "equipment": {inst: {"class": cls, "kpd": kpd,
                             f"parameters_at_{_temp_label(temperature)}": params}
                      for inst, (cls, kpd, params) in sorted(equipment.items())},
        "defaults": {"interval": 0.01, "tolerance": 1e-6},
        "procedure": [{"name": "nominal", "description": "edit me: one test procedure",
                       "stop_time": 10.0, "temperature": temperature,
                       "value_type": "nominal"}],
    }
    header = (f"# Model input file of campaign '{name}' (written by `hlc campaign init`).\n"
              "# The equipment tables list every instance with its KPD record; the bound\n"
              "# parameter sets are for reading: each test case binds its own temperature and\n"
              "# value type. Add test procedures as [[procedure]] tables (docs/campaigns.md).\n")
    path.write_text(header + tomli_w.dumps(doc))


def _temp_label(t: float) -> str:
    s = f"{t:g}".replace("-", "m").replace(".", "p")
    return f"{s}C"
