"""Co-simulation with a driven input (FMPy sets the load torque between steps), the FMU's
interface in modelDescription.xml, and refused calls: wrong value references, calls in the
wrong state, sets of constants and computed variables return fmi2Error/fmi3Error with a
logged message, and the instance keeps working."""

from __future__ import annotations

import ctypes
import shutil

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Model, FMU2Slave, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFunctions,
                       fmi2CallbackLoggerTYPE)
from fmpy.fmi3 import FMU3Slave

from fmu.conftest import MODELS
from fmu.fmutools import run_exe

MODEL = MODELS / "LoadedInertia.hlm"
J, D = 2.0, 0.5
# the load torque in three phases: 1 N.m, then 3 (above the 2 N.m threshold of `high`), then -1
PHASES = [(0.0, 1.0), (1.0, 3.0), (2.0, -1.0)]


def exact_w(t: np.ndarray) -> np.ndarray:
    """w' = (tau - d w) / J with tau piecewise constant, w(0) = 0."""
    w = np.zeros_like(t)
    w0, t0 = 0.0, 0.0
    bounds = [p[0] for p in PHASES[1:]] + [np.inf]
    for (start, tau), end in zip(PHASES, bounds):
        m = (t >= start) & (t <= end)
        w[m] = tau / D + (w0 - tau / D) * np.exp(-D * (t[m] - start) / J)
        w0 = tau / D + (w0 - tau / D) * np.exp(-D * (end - start) / J) if np.isfinite(end) else 0
    return w


def tau_at(t: float) -> float:
    return [tau for start, tau in PHASES if t >= start - 1e-12][-1]


# FMPy's varargs logger proxy (fmpy.logging) keeps the last Python logger it was given in a
# global, which its default callbacks call too: every logger handed to it stays alive here,
# and the default one is handed back after each test (else a later FMU's message calls a
# freed callback).
_LOGGERS: list[object] = []


@pytest.fixture(autouse=True)
def _restore_fmpy_logger():
    yield
    from fmpy.fmi1 import printLogMessage
    from fmpy.logging import addLoggerProxy
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(printLogMessage)
    _LOGGERS.append(cb)
    addLoggerProxy(ctypes.byref(cb))


class Log:
    """Collects the messages an FMU logs (FMI 2 through FMPy's varargs proxy, FMI 3 plain)."""

    def __init__(self) -> None:
        self.messages: list[tuple[int, str, str]] = []

    def fmi2(self) -> fmi2CallbackFunctions:
        from fmpy.fmi2 import calloc, free
        from fmpy.logging import addLoggerProxy

        def log(env, name, status, category, message):
            self.messages.append((status, category.decode(), message.decode()))
        self._keep = fmi2CallbackLoggerTYPE(log)
        cb = fmi2CallbackFunctions()
        cb.logger = self._keep
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(ctypes.byref(cb))  # formats the varargs message
        self._cb = cb
        _LOGGERS.append((self._keep, cb))
        return cb

    def fmi3(self, env, status, category, message) -> None:
        self.messages.append((status, category.decode(), message.decode()))

    def last(self) -> str:
        return self.messages[-1][2] if self.messages else ""


@pytest.mark.parametrize("fmi", [2, 3])
def test_fmpy_drives_the_load_torque_input(fmu, tmp_path, fmi):
    path = fmu(MODEL, fmi, "both")
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = extract(str(path), str(tmp_path / "x"))
    common = dict(unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="drive")
    slave = FMU2Slave(guid=md.guid, **common) if fmi == 2 else \
        FMU3Slave(guid=md.instantiationToken, **common)
    slave.instantiate()
    if fmi == 2:
        slave.setupExperiment(startTime=0.0, stopTime=3.0)
        slave.enterInitializationMode()
    else:
        slave.enterInitializationMode(startTime=0.0, stopTime=3.0)
    set_, get = (slave.setReal, slave.getReal) if fmi == 2 else \
        (slave.setFloat64, slave.getFloat64)
    set_([vr["tau"]], [tau_at(0.0)])
    slave.exitInitializationMode()
    h, t = 0.01, 0.0
    times, w, high = [0.0], [get([vr["w"]])[0]], [get([vr["high"]])[0]]
    while t < 3.0 - 1e-9:
        set_([vr["tau"]], [tau_at(t)])  # the input between communication steps
        slave.doStep(t, h)
        t += h
        times.append(t)
        w.append(get([vr["w"]])[0])
        high.append(get([vr["high"]])[0])
    slave.terminate()
    slave.freeInstance()
    shutil.rmtree(unzipped, ignore_errors=True)
    times_a, w_a, high_a = np.array(times), np.array(w), np.array(high)
    assert np.max(np.abs(w_a - exact_w(times_a))) < 1e-4 * np.ptp(w_a)
    # `high` (tau > 2) follows the input: the event iteration at the step where it changed
    expected = [1.0 if tau_at(t_before) > 2 else 0.0 for t_before in times_a[:-1]]
    assert high_a[0] == 0.0 and np.array_equal(high_a[1:], expected)


@pytest.mark.parametrize("kind", ["CoSimulation", "ModelExchange"])
def test_fmpy_input_signal_with_simulate_fmu(fmu, kind):
    """FMPy's own input handling (a table with steps) through simulate_fmu; in model exchange
    the step of the input crosses the event indicator of `tau > 2`."""
    path = fmu(MODEL, 2, "both")
    signal = np.array([(0.0, 1.0), (1.0, 1.0), (1.0, 3.0), (2.0, 3.0), (2.0, -1.0),
                       (3.0, -1.0)], dtype=[("time", float), ("tau", float)])
    res = simulate_fmu(str(path), fmi_type=kind, stop_time=3.0, output_interval=0.01,
                       input=signal, output=["w", "high"])
    assert np.max(np.abs(res["w"] - exact_w(res["time"]))) < 2e-3  # steps at grid points
    assert res["high"][np.searchsorted(res["time"], 1.5)] == 1.0
    assert res["high"][-1] == 0.0


def test_model_description_says_what_the_model_is(fmu):
    md = read_model_description(str(fmu(MODEL, 2, "both")))
    by = {v.name: v for v in md.modelVariables}
    assert (by["tau"].causality, by["tau"].variability, by["tau"].start) == \
        ("input", "continuous", "1.0")
    assert by["tau"].unit == "N.m" and by["tau"].description == "Load torque"
    assert (by["w"].causality, by["high"].causality, by["a"].causality) == \
        ("output", "output", "local")
    assert (by["J"].causality, by["J"].variability, by["J"].start) == ("parameter", "fixed", "2.0")
    assert (by["g"].variability, by["g"].start) == ("constant", "9.81")
    assert by["der(w)"].derivative is by["w"]
    assert [u.variable.name for u in md.outputs] == ["w", "high"]
    assert [u.variable.name for u in md.derivatives] == ["der(w)"]
    assert md.defaultExperiment.stopTime == "1.0" and md.defaultExperiment.stepSize == "0.002"
    assert md.numberOfEventIndicators == 1 and md.numberOfContinuousStates == 1


def _fmi2_instance(fmu, tmp_path, log: Log, kind: str = "cs"):
    path = fmu(MODEL, 2, "both")
    md = read_model_description(str(path))
    unzipped = extract(str(path), str(tmp_path / "x"))
    cls = FMU2Slave if kind == "cs" else FMU2Model
    inst = cls(guid=md.guid, unzipDirectory=unzipped,
               modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bad")
    inst.instantiate(callbacks=log.fmi2())
    return inst, {v.name: v.valueReference for v in md.modelVariables}


def _raw(inst, name: str, *args) -> int:
    """Call an FMI function of the instance's library directly (ctypes): its status."""
    fn = getattr(inst.dll, name)
    fn.restype = ctypes.c_int
    fn.argtypes = [ctypes.c_void_p] + [type(a) for a in args]
    return fn(inst.component, *args)


def _refused(log: Log, call, *args, expect: str) -> None:
    with pytest.raises(FMICallException, match=r"status 3 \(error\)"):
        call(*args)
    assert log.messages and log.messages[-1][0] == 3 and log.messages[-1][1] == \
        "logStatusError", log.messages
    assert expect in log.last(), log.last()


def test_bad_fmi2_calls_are_refused_with_a_message(fmu, tmp_path):
    log = Log()
    s, vr = _fmi2_instance(fmu, tmp_path, log)
    _refused(log, s.doStep, 0.0, 0.1, expect="not allowed in instantiated")
    _refused(log, s.getReal, [vr["w"]], expect="not allowed in instantiated")
    s.setupExperiment(startTime=0.0, stopTime=1.0)
    _refused(log, s.setReal, [vr["g"]], [1.0], expect="g (value reference 7) is a constant")
    _refused(log, s.setReal, [vr["w"]], [1.0], expect="is computed by the model")
    _refused(log, s.setReal, [4711], [1.0], expect="value reference 4711 does not exist")
    s.enterInitializationMode()
    _refused(log, s.getInteger, [vr["J"]], expect="(J) is a Real, not an Integer")
    s.setReal([vr["J"]], [4.0])
    s.exitInitializationMode()
    _refused(log, s.setReal, [vr["J"]], [1.0], expect="can only be set before the end of "
             "initialization")
    _refused(log, s.setReal, [vr["tau"]], [float("nan")], expect="bad value nan for tau")
    _refused(log, s.doStep, 0.5, 0.1, expect="is not the FMU's time")
    _refused(log, s.doStep, 0.0, 2.0, expect="beyond the stop time")
    assert _raw(s, "fmi2SetTime", ctypes.c_double(0.2)) == 3  # ME only (ctypes: FMPy's
    assert "set time: not allowed in step mode" in log.last()  # slave has no setTime)
    _refused(log, s.getReal, [vr["w"], 99999], expect="value reference 99999")
    # the refused calls changed nothing: the instance steps on (J = 4 from initialization)
    s.setReal([vr["tau"]], [2.0])
    s.doStep(0.0, 1.0)
    assert s.getReal([vr["w"]])[0] == pytest.approx(4.0 * (1 - np.exp(-0.5 / 4.0)), rel=1e-5)
    s.terminate()
    _refused(log, s.doStep, 1.0, 0.1, expect="not allowed in terminated")
    s.freeInstance()


def test_bad_fmi2_model_exchange_calls(fmu, tmp_path):
    log = Log()
    m, vr = _fmi2_instance(fmu, tmp_path, log, kind="me")
    m.setupExperiment(startTime=0.0)
    m.enterInitializationMode()
    m.exitInitializationMode()
    dx = (ctypes.c_double * 2)()
    _refused(log, m.getDerivatives, dx, 2, expect="2 values given, the model has 1")
    assert _raw(m, "fmi2DoStep", ctypes.c_double(0.0), ctypes.c_double(0.1),
                ctypes.c_int(0)) == 3  # FMPy's model has no doStep
    assert "do step: not allowed in event mode" in log.last()
    m.newDiscreteStates()
    m.enterContinuousTimeMode()
    m.setTime(0.5)
    m.setContinuousStates((ctypes.c_double * 1)(1.0), 1)
    m.getDerivatives(dx, 1)
    assert dx[0] == pytest.approx((1.0 - 0.5 * 1.0) / 2.0)  # (tau - d w) / J
    m.terminate()
    m.freeInstance()


def test_wrong_guid_and_bad_fmi3_calls(fmu, tmp_path):
    path = fmu(MODEL, 3, "both")
    md = read_model_description(str(path))
    unzipped = extract(str(path), str(tmp_path / "x"))
    log = Log()
    cb = log.fmi3
    s = FMU3Slave(guid="{not-this-one}", unzipDirectory=unzipped,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bad3")
    with pytest.raises(Exception, match="Failed to instantiate"):
        s.instantiate(logMessage=cb)
    assert "is not this FMU's" in log.last()
    s = FMU3Slave(guid=md.instantiationToken, unzipDirectory=unzipped,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="ok3")
    s.instantiate(logMessage=cb)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    _refused(log, s.doStep, 0.0, 0.1, expect="do step: not allowed in instantiated")
    s.enterInitializationMode(startTime=0.0, stopTime=1.0)
    _refused(log, s.setFloat64, [vr["g"]], [2.0], expect="is a constant")
    _refused(log, s.setFloat64, [vr["time"]], [2.0], expect="time (value reference 0) is "
             "computed")
    _refused(log, s.getFloat64, [12345], expect="value reference 12345 does not exist")
    s.exitInitializationMode()
    s.doStep(0.0, 0.5)
    assert s.getFloat64([vr["time"], vr["w"]])[0] == pytest.approx(0.5)
    s.terminate()
    s.freeInstance()


def test_fmi3_model_exchange_indicators_are_variables(fmu, tmp_path):
    """FMI 3 model exchange: the event indicator of `tau > 2` is a variable (`_zc[1]`) with
    the value fmi3GetEventIndicators gives; derivatives follow set states and inputs."""
    from fmpy.fmi3 import FMU3Model
    path = fmu(MODEL, 3, "both")
    md = read_model_description(str(path))
    assert [e.variable.name for e in md.eventIndicators] == ["_zc[1]"]
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = extract(str(path), str(tmp_path / "x"))
    log = Log()
    m = FMU3Model(guid=md.instantiationToken, unzipDirectory=unzipped,
                  modelIdentifier=md.modelExchange.modelIdentifier, instanceName="me3")
    m.instantiate(logMessage=log.fmi3)
    m.enterInitializationMode(startTime=0.0)
    m.setFloat64([vr["tau"]], [1.5])
    m.exitInitializationMode()
    m.updateDiscreteStates()
    m.enterContinuousTimeMode()
    m.setTime(0.25)
    m.setContinuousStates((ctypes.c_double * 1)(2.0), 1)
    g = (ctypes.c_double * 1)()
    m.getEventIndicators(g, 1)
    assert m.getFloat64([vr["_zc[1]"]])[0] == g[0] and g[0] > 0  # "not (tau > 2)" holds
    dx = (ctypes.c_double * 1)()
    m.getContinuousStateDerivatives(dx, 1)
    assert dx[0] == pytest.approx((1.5 - 0.5 * 2.0) / 2.0)
    m.setFloat64([vr["tau"]], [3.0])  # an input in continuous-time mode: the indicator crosses
    m.getEventIndicators(g, 1)
    assert g[0] < 0
    m.terminate()
    m.freeInstance()


@pytest.mark.parametrize("fmi,kind", [(2, "CoSimulation"), (2, "ModelExchange"),
                                      (3, "CoSimulation"), (3, "ModelExchange")])
def test_pre_of_a_continuous_variable_is_its_left_limit(fmu, exe, tmp_path, fmi, kind):
    """`caught = pre(x)` in `when x > 0.5`: the value of x just before the event, in both
    kinds of FMU as in the executable."""
    model = MODELS / "Catch.hlm"
    ref = run_exe(exe(model), tmp_path / "ref.csv", "--stop-time", "1")
    assert ref["caught"][-1] == pytest.approx(0.5, abs=1e-6)
    res = simulate_fmu(str(fmu(model, fmi, "both")), fmi_type=kind, stop_time=1.0,
                       output=["x", "caught"])
    assert res["caught"][0] == -1.0
    assert res["caught"][-1] == pytest.approx(ref["caught"][-1], abs=1e-6)


@pytest.mark.parametrize("fmi,kind", [(2, "CoSimulation"), (2, "ModelExchange"),
                                      (3, "CoSimulation"), (3, "ModelExchange")])
def test_sampled_counter_next_to_a_state_event(fmu, exe, tmp_path, fmi, kind):
    """sample(0, 0.1) time events and a state event (x > 0.25) in one model: the counter, the
    held value and the Boolean agree with the executable at every output point."""
    from fmu.fmutools import worst_mismatch
    model = MODELS / "Sampler.hlm"
    ref = run_exe(exe(model), tmp_path / "ref.csv", "--stop-time", "1", "--interval", "0.01")
    names = ["x", "n", "held", "past"]
    res = simulate_fmu(str(fmu(model, fmi, "both")), fmi_type=kind, stop_time=1.0,
                       output_interval=0.01, output=names)
    assert res["n"][-1] == ref["n"][-1] == 11
    err, name, at = worst_mismatch(ref, res, names)
    assert err < 1e-6, f"{name} at t = {at}: {err:.2e} of its range"


@pytest.mark.parametrize("fmi,kind", [(2, "CoSimulation"), (2, "ModelExchange"),
                                      (3, "CoSimulation"), (3, "ModelExchange")])
def test_boolean_input_and_an_output_that_is_an_input(fmu, fmi, kind):
    """`y = u` makes the output an alias of the input (it follows it, it is not fixed); a
    Boolean input switches the drive off at 0.5 s."""
    path = fmu(MODELS / "Pass.hlm", fmi, "both")
    by = {v.name: v for v in read_model_description(str(path)).modelVariables}
    assert (by["y"].causality, by["y"].variability) == ("output", "continuous")
    assert (by["on"].causality, by["on"].variability, by["on"].type) == \
        ("input", "discrete", "Boolean")
    signal = np.array([(0.0, 1.0, True), (0.5, 1.0, True), (0.5, 3.0, False), (1.0, 3.0, False)],
                      dtype=[("time", float), ("u", float), ("on", bool)])
    res = simulate_fmu(str(path), fmi_type=kind, input=signal, stop_time=1.0,
                       output_interval=0.1, output=["x", "y"])
    t = res["time"]
    assert res["x"][-1] == pytest.approx(0.5, abs=1e-9)  # 0.5 s at u = 1, then off
    assert np.all(res["y"][t < 0.45] == 1.0) and res["y"][-1] == 3.0


@pytest.mark.parametrize("fmi,kind", [(2, "CoSimulation"), (2, "ModelExchange"),
                                      (3, "CoSimulation"), (3, "ModelExchange")])
def test_terminate_ends_the_simulation_where_the_model_says(fmu, fmi, kind):
    res = simulate_fmu(str(fmu(MODELS / "Stop.hlm", fmi, "both")), fmi_type=kind,
                       stop_time=1.0, output=["x"])
    assert res["x"][-1] == pytest.approx(0.5, abs=1e-6) and res["time"][-1] < 0.51
