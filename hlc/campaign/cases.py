"""Test cases of a campaign: procedures expanded over their sweeps, with resolved parameters.

A procedure with several temperatures, value types or fault locations is a sweep; `expand`
turns it into one `Case` per combination, in a stable order, named
`<procedure>_<temperature>C_<value type>[_<fault equipment>]` (a minus sign is written `m`).
Each case's parameter set is resolved here, by name, against the built model: the KPD of
every equipment instance at the case's temperature and value type, then the procedure's
command, air loads, faults, monitoring thresholds and overrides, in that order (later wins).
Every value records where it came from (`Case.provenance`).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Any

from hlc.campaign.model_input import CampaignError, Fault, Measure, ModelInput, Procedure
from hlc.kpd import Bound, KpdError, Repository, resolve


@dataclass(frozen=True)
class ModelInfo:
    """What a case may set and record: the built model's free and computed parameters (with
    defaults) and its variables."""
    parameters: dict[str, float]
    dependent: frozenset[str]
    variables: frozenset[str]


@dataclass
class Case:
    name: str
    procedure: Procedure
    temperature: float
    value_type: str
    faults: tuple[tuple[Fault, str], ...]  # (fault, the one equipment of this case)
    params: dict[str, float] = field(default_factory=dict)
    provenance: dict[str, str] = field(default_factory=dict)
    kpd: dict[str, dict[str, Bound]] = field(default_factory=dict)  # instance -> bound set

    def describe(self) -> dict[str, Any]:
        """The case object of campaign.json / case.json."""
        p = self.procedure
        return {
            "name": self.name, "procedure": p.name, "description": p.description,
            "temperature": self.temperature, "value_type": self.value_type,
            "stop_time": p.stop_time, "interval": p.interval, "tolerance": p.tolerance,
            "faults": [{"type": f.kind, "equipment": eq, "time": f.time,
                        "time_constant": f.time_constant, "max_torque": f.max_torque}
                       for f, eq in self.faults],
            "signals": list(p.signals),
            "figures": [_measure(m) for m in p.figures],
            "checks": [_measure(m) for m in p.checks],
        }


def _measure(m: Measure) -> dict[str, Any]:
    return {k: v for k, v in vars(m).items() if v is not None}


def case_name(proc: str, temperature: float, value_type: str, equipment: str | None) -> str:
    t = f"{temperature:g}".replace("-", "m")
    return "_".join([proc, f"{t}C", value_type] + ([equipment] if equipment else []))


def expand(mi: ModelInput) -> list[Case]:
    """Every case of the campaign, in file order, sweeps expanded."""
    cases: list[Case] = []
    for proc in mi.procedures:
        sweep = next((f for f in proc.faults if len(f.equipment) > 1), None)
        locations: list[str | None] = list(sweep.equipment) if sweep else [None]
        for t, vt, loc in itertools.product(proc.temperatures, proc.value_types, locations):
            faults = tuple((f, loc if f is sweep else f.equipment[0]) for f in proc.faults)
            cases.append(Case(case_name(proc.name, t, vt, loc), proc, t, vt, faults))
    return cases


def bind(case: Case, mi: ModelInput, repo: Repository, revision: int, model: ModelInfo) -> None:
    """Resolve the parameter set of `case` (see the module docstring)."""
    proc = case.procedure
    where = f"procedure '{proc.name}'"

    def put(name: str, value: float, source: str, ctx: str) -> None:
        if name in model.dependent:
            raise CampaignError(f"{ctx}: parameter '{name}' is computed from other parameters "
                                "in the model and cannot be set", mi.path)
        if name not in model.parameters:
            raise CampaignError(f"{ctx}: the model has no parameter '{name}'", mi.path)
        case.params[name] = value
        case.provenance[name] = source

    for inst, eq in sorted(mi.equipment.items()):
        try:
            bound = resolve(repo, mi.aircraft, eq.kpd, case.temperature, case.value_type,
                            revision, mi.allow_extrapolation, equipment_class=eq.equipment_class)
        except KpdError as exc:
            raise CampaignError(f"equipment '{inst}' (KPD '{eq.kpd}') at "
                                f"{case.temperature:g} degC: {exc}", mi.path) from None
        case.kpd[inst] = bound
        for param, b in bound.items():
            name = f"{inst}.{param}"
            if name in model.parameters:  # KPD the model does not use are recorded, not set
                case.params[name] = b.value
                case.provenance[name] = (f"kpd {eq.kpd}.{param} {b.column} at "
                                         f"{case.temperature:g} degC, revision {b.revision}")
    for role, values in (("command", proc.command), ("monitor", proc.monitoring)):
        instance = mi.interface.get(role)
        if values and not instance:
            raise CampaignError(f"{where}: its {role} parameters need [interface] {role} = "
                                "\"<instance>\"", mi.path)
        for key, v in values.items():
            put(f"{instance}.{key}", v, f"procedure {proc.name}: {role}", where)
    loads = mi.interface.get("air_loads", {})
    for gra, spec in proc.air_loads.items():
        targets = sorted(set(loads.values())) if gra == "*" else [loads.get(gra)]
        if targets == [None]:
            raise CampaignError(f"{where}: air load of '{gra}': no [interface.air_loads] entry "
                                f"maps '{gra}' to an AirLoad instance", mi.path)
        for air in targets:
            _air_load(put, air, spec, model, f"{where}: air load of '{gra}'", proc.name)
    for fault, eq in case.faults:
        if eq not in mi.equipment:
            raise CampaignError(f"{where}: fault on unknown equipment '{eq}' (not in "
                                "[equipment])", mi.path)
        src = f"procedure {proc.name}: {fault.kind} of {eq}"
        put(f"{eq}.t_fail", fault.time, src, where)
        if fault.time_constant is not None:
            put(f"{eq}.T_fail", fault.time_constant, src, where)
        if fault.max_torque is not None:
            put(f"{eq}.T_jam", fault.max_torque, src, where)
    for name, v in proc.parameters.items():
        put(name, v, f"procedure {proc.name}: override", where)
    for s in proc.signals:
        if s not in model.variables and s != "time":
            raise CampaignError(f"{where}: signal '{s}' is not a variable of the model", mi.path)
    for m in proc.figures + proc.checks:
        if m.signal not in proc.signals:
            raise CampaignError(f"{where}: '{m.name}' uses signal '{m.signal}', which is not "
                                "in the procedure's signals", mi.path)


def _air_load(put, air: str, spec: dict[str, Any], model: ModelInfo, ctx: str,
              proc: str) -> None:
    """The parameters of one AirLoad instance from a procedure's air-load spec."""
    src = f"procedure {proc}: air load"
    if "factor" in spec:
        put(f"{air}.gain", spec["factor"], src, ctx)
        return
    rows = 0
    while f"{air}.table[{rows + 1},1]" in model.parameters or \
            f"{air}.table[{rows + 1},1]" in model.dependent:
        rows += 1
    if rows == 0:
        raise CampaignError(f"{ctx}: '{air}' has no table parameter (is it an AirLoad?)")
    put(f"{air}.gain", 1.0, src, ctx)
    if "constant" in spec:  # the same torque at every break point
        for r in range(1, rows + 1):
            put(f"{air}.table[{r},2]", spec["constant"], src, ctx)
        return
    table = spec["table"]
    if len(table) != rows:
        raise CampaignError(f"{ctx}: the table has {len(table)} rows, {air}.table has "
                            f"{rows} (array sizes are fixed when the model is built)")
    if "over" in spec:
        put(f"{air}.useAngle", 1.0 if spec["over"] == "angle" else 0.0, src, ctx)
    for r, (x, y) in enumerate(table, start=1):
        put(f"{air}.table[{r},1]", x, src, ctx)
        put(f"{air}.table[{r},2]", y, src, ctx)
