"""Helpers of the FMU tests: executable results, comparisons with FMPy results."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np


def run_exe(exe: Path, out: Path, *args: str) -> np.ndarray:
    """Run a model executable into a CSV file and read it (column names as written)."""
    proc = subprocess.run([str(exe), "-o", str(out), "-q", *args], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return np.genfromtxt(out, delimiter=",", names=True, deletechars="")


def event_times(t: np.ndarray) -> np.ndarray:
    """Times that appear twice in a result (the rows before and after an event)."""
    return np.unique(t[1:][np.diff(t) == 0])


def worst_mismatch(exe: np.ndarray, fmu: np.ndarray, names: list[str],
                   t_max: float = np.inf, skip_events: float = 0.0) -> tuple[float, str, float]:
    """The largest |fmu - exe| / range(exe) over the signals at the FMU's output times that
    the executable also has (after an event: the right limits on both sides), up to t_max,
    leaving out the times closer than `skip_events` to an event of the executable (where an
    event found a little earlier or later by another integrator switches a value at a
    different side of the output time).  Returns (error, signal, time)."""
    t = fmu["time"]
    last = np.r_[t[1:] != t[:-1], True]  # at a time given twice, the value after the event
    t = t[last]
    te = exe["time"]
    idx = np.searchsorted(te, t, side="right") - 1
    common = (np.abs(te[idx] - t) <= 1e-12) & (t <= t_max)
    if skip_events > 0:
        ev = event_times(te)
        if len(ev):
            near = np.searchsorted(ev, t)
            gap = np.minimum(np.abs(t - ev[np.clip(near, 0, len(ev) - 1)]),
                             np.abs(t - ev[np.clip(near - 1, 0, len(ev) - 1)]))
            common &= gap >= skip_events
    assert common.sum() >= 10, "too few common output times"
    worst = (0.0, "", 0.0)
    for name in names:
        ref = exe[name]
        err = np.abs(fmu[name][last][common] - ref[idx][common]) / (np.ptp(ref) or 1.0)
        k = int(np.argmax(err))
        if err[k] > worst[0]:
            worst = (float(err[k]), name, float(t[common][k]))
    return worst
