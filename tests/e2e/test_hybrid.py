"""Hybrid semantics end to end: sticking without creep, breakaway at the limit, chattering
stopped with a diagnostic that names the culprits."""

from __future__ import annotations

import numpy as np
import pytest

import hlc
from hlc.driver import plan_model
from hlc.ir.plan import LinearSystem
from hlc.api import SimulationError

pytestmark = pytest.mark.sundials

MODELS = __import__("pathlib").Path(__file__).resolve().parent / "models"


@pytest.fixture(scope="module")
def brake():
    return hlc.compile(MODELS / "BrakeHold.hlm")


def test_brake_holds_a_torque_below_its_limit_without_creep(brake):
    r = brake.simulate(params={"offset": 49.0, "rate": 0.0})
    assert np.all(r["shaft.w"] == 0.0) and np.all(r["shaft.phi"] == 0.0)
    assert np.all(r["brake.mode"] == 0)  # Stuck from the start to the end
    np.testing.assert_allclose(r["brake.tau"], 49.0, rtol=1e-12)  # it carries the whole torque
    assert r.stats["state_events"] == 0


def test_a_torn_singular_locked_loop_splits_its_torque_over_the_whole_loop():
    # Both brakes stuck: t1 + t2 = 40 N.m and nothing else fixes the split. The runtime's
    # minimum-norm split is over the whole loop's unknowns: t1 appears in two of them (brake1.tau,
    # brake1.sa), t2 in three (brake2.tau, brake2.sa and the torque between the brakes,
    # brake1.flange_b.tau), all accelerations are 0 -- so min 2 t1^2 + 3 t2^2 gives t1 = 24,
    # t2 = 16. The torn system in the two `sa` alone would split 20/20.
    plan = plan_model(MODELS / "TwoBrakes.hlm").plan
    torn = [b for b in plan.ode_blocks if isinstance(b, LinearSystem) and b.fallback is not None]
    assert [b.targets for b in torn] == [("brake1.sa", "brake2.sa")]
    assert len(torn[0].fallback.targets) == 15
    r = hlc.compile(MODELS / "TwoBrakes.hlm").simulate()
    assert np.all(r["shaft.w"] == 0.0) and np.all(r["brake1.mode"] == 0)
    np.testing.assert_allclose(r["brake1.tau"], 24.0, rtol=1e-12)
    np.testing.assert_allclose(r["brake2.tau"], 16.0, rtol=1e-12)


def test_brake_breaks_away_exactly_at_its_limit(brake):
    # torque 40 + 2 (t - 1): reaches the limit 50 N.m at t = 6; then J a = tau - 50
    r = brake.simulate(params={"offset": 40.0, "rate": 2.0}, tolerance=1e-8)
    t, w, phi = r["time"], r["shaft.w"], r["shaft.phi"]
    before = t < 6 - 1e-6
    assert np.all(w[before] == 0.0) and np.all(phi[before] == 0.0)
    moving = np.flatnonzero(r["brake.mode"] == 1)
    assert t[moving[0]] == pytest.approx(6.0, abs=1e-6)
    # CVODE evaluates the crossing functions after every step, and more while locating a root
    assert r.stats["root_evals"] > r.stats["steps"] > 0
    after = t > 6 + 1e-3
    s = t[after] - 6.0
    np.testing.assert_allclose(w[after], 0.5 * s**2, rtol=1e-5, atol=1e-7)  # a = 2 s / J
    np.testing.assert_allclose(phi[after], s**3 / 6, rtol=1e-5, atol=1e-7)


def _fails(tmp_path, source: str) -> str:
    path = tmp_path / "m.hlm"
    path.write_text(source)
    with pytest.raises(SimulationError) as info:
        hlc.compile(path, cache_root=tmp_path / "cache").simulate(stop_time=2)
    return str(info.value)


def test_event_iteration_that_never_settles_names_the_variable(tmp_path):
    message = _fails(tmp_path, """
model Loop "b flips at every step of the event iteration once x > 0.5"
  Real x(start=0, fixed=true);
  Boolean b(start=false);
equation
  der(x) = 1;
  b = x > 0.5 and not pre(b);
end Loop;
""")
    assert "did not converge in 100 passes (chattering)" in message
    assert message.split("still switching:")[1].split("\n")[0].strip() == "b"


def test_advances_of_pre_that_go_round_settle_on_a_consistent_combination(tmp_path):
    # At x = 0.5 the plain iteration alternates (a, b) = (T, T), (F, F), ... for ever; (T, F) and
    # (F, T) are both consistent. The event iteration tries the combinations of the values the
    # cycle took (the first found: a from the later state) instead of failing.
    path = tmp_path / "m.hlm"
    path.write_text("""
model Swap "two flags that each switch off the other"
  Real x(start=0, fixed=true);
  Boolean a(start=false);
  Boolean b(start=false);
equation
  der(x) = 1;
  a = x > 0.5 and not pre(b);
  b = x > 0.5 and not pre(a);
end Swap;
""")
    r = hlc.compile(path, cache_root=tmp_path / "cache").simulate(stop_time=1, interval=0.1)
    after = r["time"] > 0.5 + 1e-9
    assert np.all(r["a"][after] == 1) and np.all(r["b"][after] == 0)
    assert np.all(r["a"][r["time"] < 0.5 - 1e-9] == 0)
    assert r.stats["state_events"] == 1


def test_independent_cycles_at_one_event_settle_together(tmp_path):
    # five copies of the swap above at once (a symmetric model's twins switch in one event): the
    # cycle of pre() has 10 discrete values, and its consistent combinations change 5 of them
    path = tmp_path / "m.hlm"
    path.write_text("""
model Swaps "five independent pairs of flags that each switch off the other"
  Real x(start=0, fixed=true);
  Boolean a[5](each start=false);
  Boolean b[5](each start=false);
equation
  der(x) = 1;
  for i in 1:5 loop
    a[i] = x > 0.5 and not pre(b[i]);
    b[i] = x > 0.5 and not pre(a[i]);
  end for;
end Swaps;
""")
    r = hlc.compile(path, cache_root=tmp_path / "cache").simulate(stop_time=1, interval=0.1)
    after = r["time"] > 0.5 + 1e-9
    for i in range(1, 6):
        assert np.all(r[f"a[{i}]"][after] + r[f"b[{i}]"][after] == 1), i
    assert r.stats["state_events"] == 1


def test_events_that_fire_forever_stop_with_the_relation_named(tmp_path):
    message = _fails(tmp_path, """
model Zeno "a sliding mode: x is pushed back across 0 whichever side it is on"
  Real x(start=1, fixed=true);
  Boolean up;
equation
  up = x < 0;
  der(x) = if up then 1 else -1;
end Zeno;
""")
    assert "simulation failed at t = 1: 100 events in a row without time advancing" in message
    assert "`x < 0` at " in message and "m.hlm:6:8" in message


def _run(tmp_path, source: str, **kw):
    path = tmp_path / "m.hlm"
    path.write_text(source)
    return hlc.compile(path, cache_root=tmp_path / "cache").simulate(**kw)


def _rows_at(r, t0: float) -> np.ndarray:
    return np.flatnonzero(np.abs(r["time"] - t0) < 1e-9)


def test_sample_when_counts_and_holds_at_exact_instants(tmp_path):
    r = _run(tmp_path, """
model Sampler
  Integer n(start=0);
  discrete Real held(start=-1);
  Real x = sin(time);
equation
  when sample(0.1, 0.25) then
    n = pre(n) + 1;
    held = x;
  end when;
end Sampler;
""", stop_time=1.0, interval=0.05)
    t = r["time"]
    instants = [0.1, 0.35, 0.6, 0.85]
    for k, ti in enumerate(instants):
        rows = _rows_at(r, ti)
        assert len(rows) == 2, (ti, t[rows])                    # left and right limits
        assert r["n"][rows[0]] == k and r["n"][rows[1]] == k + 1
        assert r["held"][rows[1]] == pytest.approx(np.sin(ti), rel=1e-12)
    grid = np.array([i for i in range(len(t)) if min(abs(t[i] - x) for x in instants) > 1e-6])
    expected_n = np.floor((t[grid] - 0.1) / 0.25 + 1e-12) + 1
    np.testing.assert_array_equal(r["n"][grid], np.where(t[grid] < 0.1, 0, expected_n))
    assert r.stats["time_events"] == 4 and r.stats["state_events"] == 0


def test_bouncing_ball_with_reinit(tmp_path):
    r = _run(tmp_path, """
model Ball
  parameter Real e = 0.8;
  Real h(start=1, fixed=true);
  Real v(start=0, fixed=true);
  Integer bounces(start=0);
equation
  der(h) = v;
  der(v) = -9.81;
  when h < 0 then
    reinit(v, -e*pre(v));
    bounces = pre(bounces) + 1;
  end when;
end Ball;
""", stop_time=1.5, interval=0.01, tolerance=1e-8)
    t1 = np.sqrt(2 / 9.81)
    t2 = t1 + 2 * 0.8 * np.sqrt(2 * 9.81) / 9.81
    jumps = [i for i in range(1, len(r["time"])) if r["bounces"][i] != r["bounces"][i - 1]]
    np.testing.assert_allclose(r["time"][jumps], [t1, t2], rtol=1e-7)
    i = jumps[0]
    assert r["v"][i] == pytest.approx(-0.8 * r["v"][i - 1], rel=1e-12)
    assert np.all(r["h"] > -1e-9)


def test_elsewhen_priority_edge_change_and_initial(tmp_path):
    r = _run(tmp_path, """
model Logic
  Real x = time;
  Integer which(start=0);
  Integer starts(start=0);
  Integer changes(start=0);
  Boolean b = x > 0.25 and x < 0.75;
  Real x0;
equation
  when {x > 0.5, x > 0.5} then
    which = 1;
  elsewhen x > 0.8 then
    which = 2;
  end when;
  when edge(b) then
    starts = pre(starts) + 1;
  end when;
  when change(b) then
    changes = pre(changes) + 1;
  end when;
  when initial() then
    x0 = x + 7;
  end when;
end Logic;
""", stop_time=1.0, interval=0.1)
    last = {k: r[k][-1] for k in ("which", "starts", "changes", "x0")}
    assert last == {"which": 2, "starts": 1, "changes": 2, "x0": 7}
    assert np.all(r["x0"] == 7)  # set by when initial() and held
    assert r.stats["events"] == 4  # at 0.25, 0.5, 0.75 and 0.8


def test_terminate_ends_the_run_successfully(tmp_path):
    r = _run(tmp_path, """
model Stop
  Real x(start=0, fixed=true);
equation
  der(x) = 1;
  when x >= 0.3 then
    terminate("x reached 0.3");
  end when;
end Stop;
""", stop_time=1.0, interval=0.1)
    assert r.stats["terminated"] and r["time"][-1] == pytest.approx(0.3, abs=1e-9)
    assert "x reached 0.3" in r.stats["message"]


def test_assert_error_fails_and_warning_does_not(tmp_path):
    source = """
model Check
  Real x = time;
equation
  assert(x < 0.55, "x is too large", AssertionLevel.LEVEL);
end Check;
"""
    path = tmp_path / "m.hlm"
    path.write_text(source.replace("LEVEL", "error"))
    with pytest.raises(SimulationError) as info:
        hlc.compile(path, cache_root=tmp_path / "cache").simulate(stop_time=1.0, interval=0.1)
    assert "assertion failed: x is too large" in str(info.value)
    assert "m.hlm:5:3" in str(info.value)
    assert info.value.result["time"][-1] == pytest.approx(0.6)
    path.write_text(source.replace("LEVEL", "warning"))
    r = hlc.compile(path, cache_root=tmp_path / "cache").simulate(stop_time=1.0, interval=0.1)
    assert r["time"][-1] == 1.0


def test_pre_of_a_continuous_variable_is_its_left_limit(tmp_path):
    r = _run(tmp_path, """
model PreAlg
  Real x(start=0, fixed=true);
  Boolean b;
  Real y;
  Real z(start=0, fixed=true);
  discrete Real yd(start=0);
equation
  der(x) = 1;
  b = x > 0.5;
  y = if b then 10 else x;
  der(z) = 0;
  when b then
    reinit(z, pre(y));
    yd = pre(y);
  end when;
end PreAlg;
""", stop_time=1.0, interval=0.1)
    # y jumps to 10 at the event; pre(y) is its value just before: 0.5
    assert r["z"][-1] == pytest.approx(0.5, abs=1e-8) and r["yd"][-1] == r["z"][-1]
    assert r["y"][-1] == 10
