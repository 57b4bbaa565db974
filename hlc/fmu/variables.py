"""The FMU's variables: every quantity of a plan with its value reference, FMI causality,
variability and initial, in the numbering the C wrapper uses (runtime/fmi/fmu_core.h).

Value references: 0 is time; then the states, their derivatives, the reals, the parameters
(top-level inputs included), the discrete values, the aliases and the event indicators (the
zero-crossing functions of the state-event relations), each in descriptor order --
exactly the order `hlc.codegen.context` writes the descriptor tables in.  Internal quantities
(not written to result files) keep their reference but are not listed in modelDescription.xml.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from hlc.ir.flat import FlatModel
from hlc.ir.plan import TIME, SimPlan, Slot


@dataclass(frozen=True)
class FmuVar:
    """One model variable of modelDescription.xml."""

    name: str
    vr: int
    type: str               # Real | Integer | Boolean
    causality: str          # parameter | calculatedParameter | input | output | local | independent
    variability: str        # constant | fixed | continuous | discrete
    initial: str | None     # exact | calculated | None (time)
    start: float | None     # for initial="exact"
    unit: str = ""
    description: str = ""
    derivative_of: int | None = None  # the state's vr, for a derivative
    listed: bool = True     # False: internal (no result-file output), not in the XML
    indicator: bool = False # an event indicator (a variable in FMI 3 model exchange only)


@dataclass(frozen=True)
class Interface:
    """What the flat model says beyond the plan: the model's own inputs, outputs, constants."""

    inputs: frozenset[str]
    outputs: frozenset[str]
    constants: frozenset[str]

    @staticmethod
    def of(flat: FlatModel) -> "Interface":
        """Top-level `input`/`output` variables (no dot outside subscripts) and constants."""
        def top(name: str) -> bool:
            return "." not in re.sub(r"\[[^\]]*\]", "", name)
        return Interface(
            frozenset(v.name for v in flat.variables if v.top_level_input),
            frozenset(v.name for v in flat.variables if v.causality == "output" and top(v.name)
                      and v.variability not in ("parameter", "constant")),
            frozenset(v.name for v in flat.variables if v.variability == "constant"))


def _ordered(slots: tuple[Slot, ...]) -> list[Slot]:
    return sorted(slots, key=lambda s: s.index)


def fmu_variables(plan: SimPlan, iface: Interface) -> list[FmuVar]:
    """Every variable of the plan, by value reference (index k holds vr k)."""
    out: list[FmuVar] = [FmuVar("time", 0, "Real", "independent", "continuous", None, None)]

    def causal(name: str) -> str:
        return "output" if name in iface.outputs else "local"

    states = _ordered(plan.states)
    state_vr = {s.index: 1 + s.index for s in states}
    for s in states:
        out.append(FmuVar(s.name, len(out), "Real", causal(s.name), "continuous", "calculated",
                          None, s.unit, s.description, listed=s.output))
    for s in _ordered(plan.derivatives):
        out.append(FmuVar(s.name, len(out), "Real", causal(s.name), "continuous", "calculated",
                          None, s.unit, s.description, state_vr[s.index], listed=s.output))
    for s in _ordered(plan.reals):
        out.append(FmuVar(s.name, len(out), "Real", causal(s.name), "continuous", "calculated",
                          None, s.unit, s.description, listed=s.output))
    params = sorted(plan.parameters, key=lambda q: q.slot.index)
    for q in params:
        s = q.slot
        if s.name in iface.inputs:
            kind = ("input", "continuous" if s.type == "Real" else "discrete", "exact")
        elif q.dependent is not None:
            kind = ("calculatedParameter", "fixed", "calculated")
        elif s.name in iface.constants:
            kind = ("local", "constant", "exact")
        else:
            kind = ("parameter", "fixed", "exact")
        out.append(FmuVar(s.name, len(out), s.type, *kind,
                          float(q.default) if kind[2] == "exact" else None, s.unit,
                          s.description, listed=s.output))
    for s in _ordered(plan.discrete):
        out.append(FmuVar(s.name, len(out), s.type, causal(s.name), "discrete", "calculated",
                          None, s.unit, s.description, listed=s.output))
    targets = {v.name: v for v in out}
    for a in plan.aliases:
        target = targets["time"] if a.target == TIME else targets[a.target]
        if target.causality in ("parameter", "calculatedParameter") or \
                target.variability == "constant":
            kind = ("local", "fixed", "calculated")   # read-only view of a parameter
        else:
            kind = (causal(a.name), target.variability, "calculated")
        out.append(FmuVar(a.name, len(out), target.type, *kind, None, a.unit or target.unit,
                          a.description))
    names = {v.name for v in out}
    prefix = "_zc"
    while any(n.startswith(prefix + "[") for n in names):
        prefix = "_" + prefix
    for k, rel in enumerate(r for r in plan.relations if r.kind == "state"):
        out.append(FmuVar(f"{prefix}[{k + 1}]", len(out), "Real", "local", "continuous",
                          "calculated", None, description=f"zero crossing of `{rel.label}`",
                          indicator=True))
    return out


def input_indices(plan: SimPlan, iface: Interface) -> list[int]:
    """Parameter indices of the top-level inputs (for the generated fmu_info.c)."""
    return sorted(q.slot.index for q in plan.parameters if q.slot.name in iface.inputs)


def constant_indices(plan: SimPlan, iface: Interface) -> list[int]:
    return sorted(q.slot.index for q in plan.parameters if q.slot.name in iface.constants)


_IDENT = r"[A-Za-z_][A-Za-z0-9_]*(\[[0-9]+(,[0-9]+)*\])?"
_STRUCTURED = re.compile(rf"({_IDENT}(\.{_IDENT})*|der\({_IDENT}(\.{_IDENT})*(,[0-9]+)?\))")


def naming_convention(variables: list[FmuVar]) -> str:
    """"structured" when every listed name follows FMI's structured grammar, else "flat"."""
    ok = all(_STRUCTURED.fullmatch(v.name) for v in variables if v.listed)
    return "structured" if ok else "flat"


