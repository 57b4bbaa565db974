"""HighLift.Control.FlapCommand (highlift.md §3.1): ramp to nominal speed, slow-down within
delta_slow of the target, latched stop within delta_stop, shutdown."""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.sundials


def _run(compiled, **params):
    return compiled("HighLiftFlapCommand").simulate(stop_time=8, interval=0.01, params=params)


def test_positions_to_target_with_profile(compiled):
    r = _run(compiled)
    t, w, delta = r["time"], r["command.w_ref"], r["command.delta"]
    assert np.all(w[t < 0.1] == 0)                                 # before the command
    assert w[np.searchsorted(t, 0.25)] == pytest.approx(2 * 0.15 / 0.3, rel=1e-6)  # ramp
    mid = (t > 0.5) & (delta < 7)
    assert np.all(w[mid] == 2)                                     # nominal speed
    slow = (delta > 7.05) & (delta < 7.95) & (r["command.moving"] == 1)
    assert slow.any() and np.all(w[slow] == 1)                     # slow-down within 1 deg
    assert abs(delta[-1] - 8) <= 0.02                              # stopped within tolerance
    stop = t[np.argmax(r["command.moving"][t > 0.2] == 0) + np.sum(t <= 0.2)]
    assert np.all(w[t > stop] == 0) and np.ptp(delta[t > stop]) == 0  # and stays stopped


def test_shutdown_stops_and_latches(compiled):
    r = _run(compiled, t_shutdown=2.0)
    t, w = r["time"], r["command.w_ref"]
    assert np.all(w[(t > 0.5) & (t < 2.0)] == 2)
    assert np.all(w[t > 2.0] == 0) and r["command.delta"][-1] < 4


def test_asymmetry_monitor_debounce_and_latch(compiled):
    m = compiled("HighLiftAsymmetryMonitor")
    # 20 ms pulses over the threshold do not trip; the ramp passes 4 deg at t = 4 s (the
    # pulse on top passes it earlier only for 20 ms at a time): trip 50 ms later, latched.
    r = m.simulate(stop_time=6, interval=0.01)
    t, tripped = r["time"], r["mon.tripped"]
    first = t[np.argmax(tripped > 0)]
    assert first == pytest.approx(4.05, abs=1e-6)
    assert np.all(tripped[t > first + 1e-9] == 1)
    # 100 ms pulses: the first pulse at t = 0.5 s already trips, at 0.55 s.
    r = m.simulate(stop_time=6, interval=0.01, params={"width": 10})
    assert r["time"][np.argmax(r["mon.tripped"] > 0)] == pytest.approx(0.55, abs=1e-6)
    # no drift, no pulses: never trips
    r = m.simulate(stop_time=6, interval=0.01, params={"ramp_height": 0, "width": 0.001})
    assert not np.any(r["mon.tripped"])


def test_dfs_offset_follows_the_triangle_and_the_emb_holds_outside(compiled):
    r = compiled("HighLiftDFSCommand").simulate(stop_time=16, interval=0.01)
    t, cmd, offset = r["time"], r["dfs.offset_cmd"], r["dfs.offset"]
    rate, t0, amplitude = 0.29, 0.5, 1.0
    end = t0 + 4 * amplitude / rate  # 0 -> +1 -> -1 -> 0 deg
    s = rate * np.clip(t - t0, 0, None)
    expected = np.where(s <= 1, s, np.where(s <= 3, 2 - s, np.where(s <= 4, s - 4, 0)))
    assert np.max(np.abs(cmd - expected)) < 1e-6  # (event rows: located to ~1e-9 s)
    assert np.max(np.abs(offset - cmd)[(t > t0 + 0.2)]) < 0.01  # the loop follows
    assert np.max(offset) == pytest.approx(amplitude, abs=0.01)
    assert np.min(offset) == pytest.approx(-amplitude, abs=0.01)
    ramp = (t > t0 + 0.5) & (t < t0 + 3)  # EM speed of 0.29 deg/s: ~4000 rpm (highlift.md §2)
    assert np.allclose(r["em.w"][ramp], rate * 40 * 600 * np.pi / 180 / 0.2846, rtol=0.02)
    released = r["dfs.released"]
    assert not released[t < t0].any() and released[(t > t0) & (t < end + 1)].all()
    after = t > end + 1.1
    assert not released[after].any() and np.all(r["dfs.v"][after] == 0)
    assert np.ptp(offset[after]) < 1e-6  # held by the EMB at the final offset
    assert abs(offset[-1]) < 0.01
