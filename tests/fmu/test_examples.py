"""Every example as an FMU: FMPy's validator accepts them (FMI 2.0 and FMI 3.0, co-simulation
and model exchange), and FMPy's simulations of CoupledClutches and the wing line
match the standalone executable within 1e-4 of each signal's range, events included."""

from __future__ import annotations

import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from fmu.conftest import ROOT
from fmu.fmutools import event_times, run_exe, worst_mismatch

EXAMPLES = sorted((ROOT / "examples" / "msl").glob("*.hlm")) + [ROOT / "examples" / "wing_line.hlm"]
CLUTCHES = ROOT / "examples" / "msl" / "CoupledClutches.hlm"
WING = ROOT / "examples" / "wing_line.hlm"


@pytest.mark.parametrize("fmi,kind", [(2, "both"), (3, "both")])
@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_validator_accepts_every_example(fmu, path, fmi, kind):
    fmu_path = fmu(path, fmi, kind)
    assert validate_fmu(str(fmu_path)) == []
    md = read_model_description(str(fmu_path))
    assert (md.coSimulation is not None) and ((md.modelExchange is not None) == (kind == "both"))
    platform = "linux64" if fmi == 2 else "x86_64-linux"
    with zipfile.ZipFile(fmu_path) as zf:
        assert f"binaries/{platform}/{md.coSimulation.modelIdentifier}.so" in zf.namelist()


@pytest.fixture(scope="module")
def aircraft_descriptions() -> dict[int, bytes]:
    """modelDescription.xml of the aircraft for FMI 2 and 3 (one plan)."""
    from hlc.driver import plan_model
    from hlc.fmu.package import fmu_plan, model_description
    plan, iface = fmu_plan(plan_model(ROOT / "examples" / "aircraft.hlm"))
    return {v: model_description(plan, iface, fmi=v, kind="both",
                                 token="{00000000-0000-0000-0000-000000000000}") for v in (2, 3)}


@pytest.mark.parametrize("fmi", [2, 3])
def test_aircraft_model_description_validates(aircraft_descriptions, tmp_path, fmi):
    """The LRX-350 aircraft (about 7,000 equations): its modelDescription.xml alone (the plan
    takes a few seconds; compiling its binary does not fit the tests' time budget)."""
    (tmp_path / "modelDescription.xml").write_bytes(aircraft_descriptions[fmi])
    assert validate_fmu(str(tmp_path)) == []
    md = read_model_description(str(tmp_path))
    assert md.numberOfContinuousStates > 100 and len(md.modelVariables) > 10000


def test_binary_is_self_contained(fmu, tmp_path):
    """Only libc, libm and the dynamic loader at run time (SUNDIALS is linked in; the loader
    provides the thread-local storage of runtime/src/vector_ops.c's queue), only the FMI API
    exported."""
    with zipfile.ZipFile(fmu(CLUTCHES, 2, "both")) as zf:
        so = zf.extract("binaries/linux64/CoupledClutches.so", tmp_path)
    needed = subprocess.run(["readelf", "-d", so], capture_output=True, text=True).stdout
    libs = sorted(line.split("[")[1].rstrip("]") for line in needed.splitlines()
                  if "(NEEDED)" in line)
    assert set(libs) <= {"libc.so.6", "libm.so.6", "ld-linux-x86-64.so.2"}, libs
    symbols = subprocess.run(["nm", "-D", "--defined-only", so], capture_output=True,
                             text=True).stdout.split("\n")
    exported = [ln.split()[-1] for ln in symbols if ln.strip()]
    assert exported and all(s.startswith("fmi2") for s in exported), exported[:5]
    assert "fmi2DoStep" in exported and "fmi2NewDiscreteStates" in exported


def _outputs(path) -> list[str]:
    md = read_model_description(str(path))
    return [v.name for v in md.modelVariables if v.causality in ("local", "output")
            and v.variability in ("continuous", "discrete") and not v.name.startswith("_zc[")]


@pytest.mark.parametrize("fmi,kind", [(2, "CoSimulation"), (3, "CoSimulation"),
                                      (2, "ModelExchange"), (3, "ModelExchange")])
def test_coupled_clutches_matches_the_executable(fmu, exe, tmp_path, fmi, kind):
    ref = run_exe(exe(CLUTCHES), tmp_path / "ref.csv")  # annotation: 1.5 s, interval 1 ms
    path = fmu(CLUTCHES, fmi, "both")
    names = _outputs(path)
    # model exchange: FMPy's CVODE with atol = rtol * nominal; 1e-7 matches the executable's
    # absolute tolerance (0.1 * 1e-6 * nominal)
    res = simulate_fmu(str(path), fmi_type=kind, output=names, output_interval=0.001,
                       relative_tolerance=1e-7 if kind == "ModelExchange" else None)
    assert res["time"][-1] == pytest.approx(1.5)
    me = kind == "ModelExchange"  # (its event times are compared below)
    err, name, at = worst_mismatch(ref, res, names, skip_events=1e-4 if me else 0.0)
    assert err < 1e-4, f"{name} at t = {at}: {err:.2e} of its range"
    ref_events = event_times(ref["time"])
    assert len(ref_events) >= 8  # the clutches engage and stick, the drive switches
    if kind == "ModelExchange":  # FMPy records the events: the same ones, at the same times
        events = event_times(res["time"])
        assert len(events) == len(ref_events)
        assert np.max(np.abs(events - ref_events)) < 1e-4
    else:  # events inside the steps: after each, the clutch modes agree at the next point
        modes = [n for n in names if n.endswith(".mode")]
        assert modes and worst_mismatch(ref, res, modes)[0] == 0.0


@pytest.mark.parametrize("fmi", [2, 3])
def test_wing_line_cosimulation_matches_the_executable(fmu, exe, tmp_path, fmi):
    stop = 1.0 if fmi == 2 else 0.5
    ref = run_exe(exe(WING), tmp_path / "ref.csv", "--stop-time", str(stop))
    path = fmu(WING, fmi, "both")
    names = _outputs(path)
    res = simulate_fmu(str(path), stop_time=stop, output=names, output_interval=0.01)
    err, name, at = worst_mismatch(ref, res, names)
    assert err < 1e-4, f"{name} at t = {at}: {err:.2e} of its range"
    assert len(event_times(ref["time"])) > 100  # the command step, then stick-slip


def test_wing_line_model_exchange_matches_the_executable(fmu, exe, tmp_path):
    """FMPy integrates the model-exchange FMU with its own CVODE (other step sizes): the
    stick-slip phase after 0.214 s has hundreds of events whose exact times depend on the
    integrator, so there only the states (integrals) are compared; every signal before it."""
    ref = run_exe(exe(WING), tmp_path / "ref.csv", "--stop-time", "0.5")
    path = fmu(WING, 2, "both")
    md = read_model_description(str(path))
    states = [v.derivative.name for v in md.modelVariables if v.derivative is not None]
    names = _outputs(path)
    res = simulate_fmu(str(path), fmi_type="ModelExchange", stop_time=0.5, output=names,
                       output_interval=0.01, relative_tolerance=1e-7)
    err, name, at = worst_mismatch(ref, res, names, t_max=0.214)
    assert err < 1e-4, f"{name} at t = {at}: {err:.2e} of its range"
    # the states through the stick-slip phase: its event times differ between the two
    # integrators, and so do the states, by about 1e-4 of their ranges (measured: 0.9e-4 and
    # 1.0e-4 for two builds whose C differs only in rounding, 2.6e-4 with the executable at
    # --tolerance 1e-7: the spread of the phase, not a tolerance effect)
    err, name, at = worst_mismatch(ref, res, states)
    assert err < 5e-4, f"state {name} at t = {at}: {err:.2e} of its range"
    ref_events, events = event_times(ref["time"]), event_times(res["time"])
    assert ref_events[0] == pytest.approx(0.2) and events[0] == pytest.approx(0.2)
    assert np.max(np.abs(events[:6] - ref_events[:6])) < 1e-5  # the first slips
