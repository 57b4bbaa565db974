"""modelDescription.xml for FMI 2.0 and FMI 3.0 from the FMU's variables (hlc.fmu.variables).

Written with xml.etree.ElementTree, which escapes every attribute value (``&``, ``<``, ``"``,
newlines); characters that XML 1.0 cannot carry at all (control characters) are replaced by
U+FFFD first, so no model name, description or unit can break the document.  No date is
written: the same model gives a byte-identical file (and FMU).
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass

from hlc import __version__
from hlc.fmu.variables import FmuVar, naming_convention

# Characters outside the XML 1.0 Char production.
_INVALID_XML = re.compile("[^\u0009\u000a\u000d\u0020-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")

LOG_CATEGORIES = (("logEvents", "events (model exchange and co-simulation)"),
                  ("logStatusWarning", "warnings"),
                  ("logStatusError", "errors (always logged)"),
                  ("logAll", "everything else (initialization, solver notes)"))


def xml_text(text: str) -> str:
    """`text` with the characters XML 1.0 forbids replaced (the rest ElementTree escapes)."""
    return _INVALID_XML.sub("\ufffd", text)


@dataclass(frozen=True)
class Experiment:
    start: float
    stop: float
    tolerance: float
    step: float

    @staticmethod
    def of(experiment: tuple[tuple[str, float], ...]) -> "Experiment":
        """The model's experiment annotation with the executable's defaults."""
        exp = dict(experiment)
        start = float(exp.get("StartTime", 0.0))
        stop = float(exp.get("StopTime", 1.0))
        step = float(exp.get("Interval", (stop - start) / 500 if stop > start else 0.002))
        return Experiment(start, stop, float(exp.get("Tolerance", 1e-6)), step)


@dataclass(frozen=True)
class Header:
    """What modelDescription.xml says about the FMU as a whole."""

    model_name: str
    description: str
    identifier: str          # modelIdentifier: the binary's and the wrapper's name
    token: str               # guid / instantiationToken
    cs: bool
    me: bool
    n_event_indicators: int
    experiment: Experiment


def _num(value: float, type_: str) -> str:
    if type_ == "Boolean":
        return "true" if value else "false"
    if type_ == "Integer":
        return str(int(value))
    return repr(float(value))


def _initial(v: FmuVar) -> str | None:
    """The initial attribute (FMI forbids it on inputs: exact is implied)."""
    return None if v.causality == "input" else v.initial


def _el(parent: ET.Element, tag: str, **attrs: object) -> ET.Element:
    clean = {k: xml_text(str(v)) for k, v in attrs.items() if v is not None and v != ""}
    return ET.SubElement(parent, tag, clean)


def _root(version: int, h: Header, variables: list[FmuVar]) -> ET.Element:
    attrs = {"fmiVersion": "2.0" if version == 2 else "3.0", "modelName": h.model_name}
    if version == 2:
        attrs["guid"] = h.token
    else:
        attrs["instantiationToken"] = h.token
    attrs.update(description=h.description, generationTool=f"hlc {__version__}",
                 variableNamingConvention=naming_convention(variables))
    if version == 2:
        attrs["numberOfEventIndicators"] = str(h.n_event_indicators if h.me else 0)
    root = ET.Element("fmiModelDescription")
    for k, v in attrs.items():
        if v:
            root.set(k, xml_text(v))
    return root


def _interfaces(root: ET.Element, version: int, h: Header) -> None:
    no = "false"
    if version == 2:
        common = dict(modelIdentifier=h.identifier, canNotUseMemoryManagementFunctions="true",
                      canGetAndSetFMUstate=no, canSerializeFMUstate=no,
                      providesDirectionalDerivative=no)
        if h.me:
            _el(root, "ModelExchange", **common)
        if h.cs:
            _el(root, "CoSimulation", **common, canHandleVariableCommunicationStepSize="true",
                canInterpolateInputs=no, maxOutputDerivativeOrder="0")
    else:
        common = dict(modelIdentifier=h.identifier, canGetAndSetFMUState=no,
                      canSerializeFMUState=no, providesDirectionalDerivatives=no,
                      providesAdjointDerivatives=no)
        if h.me:
            _el(root, "ModelExchange", **common)
        if h.cs:
            _el(root, "CoSimulation", **common, canHandleVariableCommunicationStepSize="true",
                hasEventMode=no, providesIntermediateUpdate=no)


def _units(root: ET.Element, listed: list[FmuVar]) -> None:
    units = sorted({v.unit for v in listed if v.unit and v.type == "Real"})
    if units:
        defs = _el(root, "UnitDefinitions")
        for u in units:
            _el(defs, "Unit", name=u)


def _common(root: ET.Element, version: int, h: Header, listed: list[FmuVar]) -> None:
    _interfaces(root, version, h)
    _units(root, listed)
    cats = _el(root, "LogCategories")
    for name, desc in LOG_CATEGORIES:
        _el(cats, "Category", name=name, description=desc)
    e = h.experiment
    _el(root, "DefaultExperiment", startTime=repr(e.start), stopTime=repr(e.stop),
        tolerance=repr(e.tolerance), stepSize=repr(e.step))


def fmi2_xml(h: Header, variables: list[FmuVar]) -> bytes:
    """The FMI 2.0 modelDescription.xml (time is not a variable in FMI 2)."""
    listed = [v for v in variables if v.listed and v.causality != "independent"
              and not v.indicator]
    root = _root(2, h, variables)
    _common(root, 2, h, listed)
    mv = _el(root, "ModelVariables")
    index = {v.vr: k + 1 for k, v in enumerate(listed)}  # 1-based positions in ModelVariables
    for v in listed:
        sv = _el(mv, "ScalarVariable", name=v.name, valueReference=v.vr,
                 description=v.description, causality=v.causality, variability=v.variability,
                 initial=_initial(v))
        attrs: dict[str, object] = {}
        if v.type == "Real":
            attrs["unit"] = v.unit
            if v.derivative_of is not None:
                attrs["derivative"] = index[v.derivative_of]
        if v.start is not None:
            attrs["start"] = _num(v.start, v.type)
        _el(sv, v.type, **attrs)
    _structure2(_el(root, "ModelStructure"), listed, index)
    return _serialize(root)


def _unknowns(listed: list[FmuVar]) -> tuple[list[FmuVar], list[FmuVar], list[FmuVar]]:
    """(outputs, derivatives, initial unknowns) in variable order."""
    outputs = [v for v in listed if v.causality == "output"]
    ders = [v for v in listed if v.derivative_of is not None]
    states = {d.derivative_of for d in ders}
    initial = [v for v in listed if (v.causality == "output" and v.initial == "calculated")
               or v.causality == "calculatedParameter"
               or (v.initial == "calculated" and (v.vr in states or v.derivative_of is not None))]
    return outputs, ders, initial


def _structure2(ms: ET.Element, listed: list[FmuVar], index: dict[int, int]) -> None:
    outputs, ders, initial = _unknowns(listed)
    for tag, group in (("Outputs", outputs), ("Derivatives", ders),
                       ("InitialUnknowns", initial)):
        if group:
            el = _el(ms, tag)
            for v in group:
                _el(el, "Unknown", index=index[v.vr])


_FMI3_TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}


def fmi3_xml(h: Header, variables: list[FmuVar]) -> bytes:
    """The FMI 3.0 modelDescription.xml (time is the independent variable, vr 0; the event
    indicators are variables, for model exchange)."""
    listed = [v for v in variables if v.listed and (h.me or not v.indicator)]
    root = _root(3, h, variables)
    _common(root, 3, h, [v for v in listed if v.causality != "independent"])
    mv = _el(root, "ModelVariables")
    for v in listed:
        attrs: dict[str, object] = dict(name=v.name, valueReference=v.vr,
                                        description=v.description, causality=v.causality,
                                        variability=v.variability, initial=_initial(v))
        if v.type == "Real":
            attrs["unit"] = v.unit
            if v.derivative_of is not None:
                attrs["derivative"] = v.derivative_of
        if v.start is not None:
            attrs["start"] = _num(v.start, v.type)
        _el(mv, _FMI3_TYPES[v.type], **attrs)
    ms = _el(root, "ModelStructure")
    outputs, ders, initial = _unknowns([v for v in listed if v.causality != "independent"
                                        and not v.indicator])
    indicators = [v for v in listed if v.indicator]
    for tag, group in (("Output", outputs), ("ContinuousStateDerivative", ders),
                       ("InitialUnknown", initial), ("EventIndicator", indicators)):
        for v in group:
            _el(ms, tag, valueReference=v.vr)
    return _serialize(root)


def _serialize(root: ET.Element) -> bytes:
    ET.indent(root, "  ")
    text = ET.tostring(root, encoding="unicode")
    return ('<?xml version="1.0" encoding="UTF-8"?>\n' + text + "\n").encode("utf-8")
