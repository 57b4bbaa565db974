"""The MSL ports simulate like Dymola's reference results (tolerance 1e-6, 2e-3 of range)."""

from __future__ import annotations

import numpy as np
import pytest

from helpers import ROOT
from e2e.reference import available, max_relative_error, reference, signals, switches

pytestmark = [pytest.mark.sundials,
              pytest.mark.skipif(not available(), reason="tests/e2e/refdata is missing")]

SMOOTH = ["First", "FirstGrounded", "ElasticBearing"]


@pytest.mark.parametrize("name", SMOOTH)
def test_matches_reference_on_every_compared_signal(name):
    import hlc
    model = hlc.compile(ROOT / "examples" / "msl" / f"{name}.hlm")
    ref = reference(name)
    result = model.simulate(tolerance=1e-6, interval=float(ref["time"][1] - ref["time"][0]))
    errors = {s: max_relative_error(result, ref, s) for s in signals(name)}
    assert all(e < 2e-3 for e in errors.values()), errors


# Hybrid ports: continuous signals as above; discrete ones (friction modes, start flags) switch in
# the same sequence at the same times (±2e-4 s, msl-rotational.md §6) -- interpolating a mode
# signal across an event is meaningless. Event counts as the notes list them (state, time).
HYBRID = {"Friction": (8, 1), "CoupledClutches": (9, 2), "Backlash": (53, 0),
          "LossyGearDemo1": None,
          "LossyGearDemo2": None}
HYBRID_KNOWN_BUGS: dict[str, str] = {}  # port -> why its mode sequence differs (none now)
DISCRETE_SUFFIXES = ("mode", "startForward", "startBackward")


def _interval(ref) -> float:
    dt = np.diff(ref["time"])
    return float(np.median(dt[dt > 0]))


_RESULTS: dict[str, object] = {}


def _hybrid_result(name: str):
    if name not in _RESULTS:
        import hlc
        model = hlc.compile(ROOT / "examples" / "msl" / f"{name}.hlm")
        _RESULTS[name] = model.simulate(tolerance=1e-6, interval=_interval(reference(name)))
    return _RESULTS[name]


@pytest.mark.parametrize("name", HYBRID)
def test_hybrid_port_matches_reference_signals(name):
    result, ref = _hybrid_result(name), reference(name)
    continuous = [s for s in signals(name) if not s.endswith(DISCRETE_SUFFIXES)]
    assert continuous
    errors = {s: max_relative_error(result, ref, s) for s in continuous}
    assert all(e < 2e-3 for e in errors.values()), errors
    if HYBRID[name] is not None:
        n_state, n_time = HYBRID[name]
        assert (result.stats["state_events"], result.stats["time_events"]) == (n_state, n_time)


@pytest.mark.parametrize("name", [
    pytest.param(n, marks=[pytest.mark.xfail(strict=True, reason=HYBRID_KNOWN_BUGS[n])]
                 if n in HYBRID_KNOWN_BUGS else []) for n in HYBRID])
def test_hybrid_port_switches_modes_like_reference(name):
    result, ref = _hybrid_result(name), reference(name)
    discrete = [s for s in signals(name) if s.endswith(DISCRETE_SUFFIXES)]
    for s in discrete:
        ours, theirs = switches(result["time"], result[s]), switches(ref["time"], ref[s])
        assert [(a, b) for _, a, b in ours] == [(a, b) for _, a, b in theirs], (s, ours, theirs)
        np.testing.assert_allclose([t for t, _, _ in ours], [t for t, _, _ in theirs],
                                   atol=2e-4, rtol=0, err_msg=s)
