"""Top-level inputs get storage (hlc.driver.inputs_as_parameters): in the executable they are
run-time parameters, constant over the run."""

from __future__ import annotations

import math
import subprocess

import numpy as np

from hlc.driver import build_model, plan_model
from fmu.conftest import MODELS

MODEL = MODELS / "LoadedInertia.hlm"


def test_input_gets_a_parameter_slot_after_the_parameters():
    plan = plan_model(MODEL).plan
    names = [q.slot.name for q in plan.parameters]
    assert names[-1] == "tau"
    tau = plan.parameters[-1]
    assert tau.slot.index == len(names) - 1 and tau.default == 1.0 and tau.dependent is None
    assert tau.slot.unit == "N.m" and tau.slot.description == "Load torque"


def test_executable_sets_the_input_like_a_parameter(toolchain, tmp_path):
    exe = build_model(MODEL, toolchain=toolchain).build.exe
    out = tmp_path / "r.csv"
    proc = subprocess.run([str(exe), "-p", "tau=3", "--stop-time", "2", "-o", str(out), "-q"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    data = np.genfromtxt(out, delimiter=",", names=True)
    t = data["time"]
    exact = 3 / 0.5 * (1 - np.exp(-0.5 * t / 2))
    assert np.max(np.abs(data["w"] - exact)) < 1e-4
    assert np.all(data["high"] == 1.0)  # tau = 3 > 2 from the start
    listing = subprocess.run([str(exe), "--list"], capture_output=True, text=True).stdout
    assert "tau = 1 [N.m]" in listing and math.isfinite(float(data["w"][-1]))
