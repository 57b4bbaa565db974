"""HighLift.Components, first half (issue 5): drag, load-dependent efficiencies, gear, shaft
rupture and jam, simulated against the closed forms their definitions imply.

The test models are the wrappers tests/library/models/HighLift*.hlm (so test_library.py also
checks them: balanced, units) plus a few variants written to tmp_path. KPD values come from
examples/kpd/lrx350_kpd.json (a copy of ../shared/reference/highlift_kpd.json, highlift.md §2) where a test says so.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import hlc
from helpers import library_model
from hlc.api import SimulationError

pytestmark = pytest.mark.sundials

ROOT = Path(__file__).resolve().parents[2]
MODELS = Path(__file__).resolve().parent / "models"
KPD_FILE = ROOT / "examples" / "kpd" / "lrx350_kpd.json"  # copy of ../shared/reference/highlift_kpd.json

RPM = 2 * math.pi / 60
W_MAIN = 2 * 6000 / 28 * RPM          # main shaft nominal speed, 428.6 rpm (highlift.md §1)
W_GRA = 268 * RPM                     # GRA input nominal speed


# ---- helpers ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("hlc-cache")


_model = library_model  # (name, cache) -> the compiled tests/library/models/<name>.hlm


def _inline(tmp_path: Path, source: str):
    path = tmp_path / "m.hlm"
    path.write_text(source)
    return hlc.compile(path, cache_root=tmp_path / "cache")


def _kpd(kind: str, temp: str = "20") -> dict[str, float]:
    """Nominal KPD of an equipment type at a temperature point, keyed by the label's first word
    pair (e.g. 'T_drag low [Nm]' -> 'T_drag low')."""
    assert KPD_FILE.is_file(), f"no KPD data set at {KPD_FILE}"
    params = json.loads(KPD_FILE.read_text())[kind]["params"]
    return {label.split(" [")[0].split(" (")[0]: cells[temp][0] for label, cells in params.items()}


def t_drag(w, T_low, w_low, T_nom, w_nom):
    """The KPD running-drag curve of docs/highlift-naming.md (a magnitude)."""
    w = np.minimum(np.abs(w), w_nom)
    return np.maximum(0.0, T_low + (T_nom - T_low) * (w - w_low) / (w_nom - w_low))


def _rows_at(r, t0: float) -> np.ndarray:
    return np.flatnonzero(np.abs(r["time"] - t0) < 1e-9)


# ---- SpeedDependentDrag ---------------------------------------------------------------------

SB20_SPEEDS = [-2 * W_MAIN, -0.5 * W_MAIN, -1.0, 0.5, 0.1 * W_MAIN, 0.3 * W_MAIN, W_MAIN, 3 * W_MAIN]


@pytest.mark.parametrize("w", SB20_SPEEDS, ids=lambda w: f"w={w:.3g}")
def test_steady_drag_at_constant_speed_is_the_kpd_curve(w, cache):
    kpd = _kpd("SB", "20")
    p = {"drag.T_breakout": kpd["T_breakout"], "drag.T_drag_low": kpd["T_drag low"],
         "drag.w_drag_low": 0.1 * W_MAIN, "drag.T_drag_nom": kpd["T_drag nominal"],
         "drag.w_nom": W_MAIN, "w_ref": w}
    r = _model("HighLiftDragSpeed", cache).simulate(stop_time=0.5, interval=0.05, params=p)
    expected = math.copysign(t_drag(w, kpd["T_drag low"], 0.1 * W_MAIN, kpd["T_drag nominal"], W_MAIN), w)
    np.testing.assert_allclose(r["drag.tau"], expected, rtol=1e-9)
    # the exact speed source drives the shaft with exactly the drag torque (no acceleration)
    np.testing.assert_allclose(-r["speed.flange.tau"], expected, rtol=1e-9)
    assert np.all(r["drag.mode"] == np.sign(w))


def test_drag_below_the_low_speed_is_extrapolated_but_never_negative(cache):
    # T_drag_low small: the line through the two points crosses 0 at w = 2.5 rad/s
    p = {"drag.T_breakout": 0.1, "drag.T_drag_low": 0.01, "drag.w_drag_low": 5.0,
         "drag.T_drag_nom": 0.19, "drag.w_nom": 50.0}
    m = _model("HighLiftDragSpeed", cache)
    for w, expected in [(1.0, 0.0), (-2.0, 0.0), (4.5, 0.008), (5.0, 0.01), (27.5, 0.1), (100.0, 0.19)]:
        r = m.simulate(stop_time=0.1, interval=0.05, params={**p, "w_ref": w})
        np.testing.assert_allclose(r["drag.tau"], math.copysign(expected, w), rtol=1e-9, atol=1e-15)


def test_drag_holds_below_breakout_without_creep_and_breaks_away_above(cache):
    # SB at +20 degC: T_breakout = 0.12 N.m; drive torque 0.1 N.m/s * t reaches it at t = 1.2 s
    r = _model("HighLiftDragBreakout", cache).simulate(stop_time=2.0, interval=0.01, tolerance=1e-8)
    t, w, phi, tau = r["time"], r["inertia.w"], r["inertia.phi"], r["drag.tau"]
    held = t < 1.2 - 1e-9
    assert np.all(w[held] == 0.0) and np.all(phi[held] == 0.0)      # stuck: no creep at all
    np.testing.assert_allclose(tau[held], 0.1 * t[held], rtol=1e-12, atol=1e-15)  # holds the torque
    moving = np.flatnonzero(r["drag.mode"] == 1)
    assert t[moving[0]] == pytest.approx(1.2, abs=1e-6)
    # sliding: the drag drops from T_breakout to T_drag(0) and follows the curve
    after = t > 1.2 + 1e-6
    expected = t_drag(w[after], 0.08, 4.488, 0.15, 44.88)
    np.testing.assert_allclose(tau[after], expected, rtol=1e-9)
    first = np.flatnonzero(r["drag.locked"] == 0)[0]   # breakaway event: stuck -> sliding
    assert tau[first - 1] == pytest.approx(0.12, rel=1e-9)
    assert tau[first] == pytest.approx(0.08 - 0.07 * 4.488 / 40.392, rel=1e-9)
    np.testing.assert_allclose(4e-4 * r["inertia.a"][after], 0.1 * t[after] - expected, rtol=1e-8, atol=1e-12)
    # the reaction goes to the housing
    np.testing.assert_allclose(r["fixed.flange.tau"], tau, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("torque, moves", [(0.119, False), (0.121, True)])
def test_constant_torque_just_below_breakout_holds_just_above_moves(torque, moves, cache):
    r = _model("HighLiftDragBreakout", cache).simulate(
        stop_time=0.5, interval=0.01, params={"ramp.height": 0.0, "ramp.offset": torque})
    w = r["inertia.w"]
    if moves:
        assert np.all(w[1:] > 0) and r["drag.mode"][-1] == 1
    else:
        assert np.all(w == 0.0) and np.all(r["drag.mode"] == 0)
        np.testing.assert_allclose(r["drag.tau"], torque, rtol=1e-12)
        assert r.stats["state_events"] == 0


def test_drag_decelerates_a_spinning_shaft_to_rest_and_sticks(tmp_path):
    # J dw/dt = -(a0 + b w) below w_nom: w = (w0 + a0/b) exp(-b t/J) - a0/b, at rest at t*
    m = _inline(tmp_path, """
model Coast "a spinning shaft braked by its bearing drag"
  HighLift.Components.SpeedDependentDrag drag "Steady bearing drag (SB, +20 degC, the defaults)";
  Rotational.Components.Inertia inertia(J=4e-4, phi(fixed=true, start=0), w(fixed=true, start=5)) "Shaft";
equation
  connect(inertia.flange_b, drag.flange_a);
end Coast;
""")
    r = m.simulate(stop_time=0.1, interval=1e-4, tolerance=1e-9)
    t, w = r["time"], r["inertia.w"]
    b = 0.07 / 40.392
    a0 = 0.08 - b * 4.488
    J, w0 = 4e-4, 5.0
    t_stop = J / b * math.log((w0 + a0 / b) / (a0 / b))
    sliding = t < t_stop - 1e-6
    np.testing.assert_allclose(w[sliding], (w0 + a0 / b) * np.exp(-b * t[sliding] / J) - a0 / b,
                               rtol=1e-6, atol=1e-9)
    stuck = np.flatnonzero(r["drag.mode"] == 0)
    assert t[stuck[0]] == pytest.approx(t_stop, abs=1e-6)
    rest = t > t_stop + 1e-6
    # stuck for good: the speed keeps the round-off it had when it stuck (as in Dymola)
    assert np.all(np.abs(w[rest]) < 1e-10) and np.all(r["drag.mode"][rest] == 0)
    assert np.ptp(r["inertia.phi"][rest]) < 1e-10


def test_breakout_below_the_zero_speed_drag_is_rejected(cache):
    with pytest.raises(SimulationError, match="T_breakout must not be smaller"):
        _model("HighLiftDragSpeed", cache).simulate(stop_time=0.1, params={"drag.T_breakout": 0.05})


# ---- SlopeEfficiency ------------------------------------------------------------------------

def _check_power_flow(r, w_sign: float, eta_opp: float, eta_aid: float, prefix: str = "slope"):
    """Opposing (power from flange_a to flange_b): |tau_out| = eta_opp*|tau_a|; aiding:
    |tau_a| = eta_aid*|tau_out|, at every result row (event rows included)."""
    ta, tout = r[f"{prefix}.flange_a.tau"], -r[f"{prefix}.flange_b.tau"]
    opposing = tout * w_sign > 0
    aiding = tout * w_sign < 0
    assert opposing.sum() > 10 and aiding.sum() > 10
    np.testing.assert_allclose(tout[opposing], eta_opp * ta[opposing], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(ta[aiding], eta_aid * tout[aiding], rtol=1e-9, atol=1e-9)
    # power balance: the loss (to the support) is never negative
    loss = r[f"{prefix}.lossPower"]
    assert np.all(loss >= -1e-9)


EFFICIENCIES = {"0.8/0.6": (0.8, 0.6), "GB+20": ("GB", "20"), "GRA-I-55": ("GRA-I", "-55")}


def _etas(key):
    a, b = EFFICIENCIES[key]
    if isinstance(a, str):
        kpd = _kpd(a, b)
        return kpd["eta_opp"], kpd["eta_aid"]
    return a, b


@pytest.mark.parametrize("key", sorted(EFFICIENCIES))
@pytest.mark.parametrize("w_ref", [10.0, -10.0])
def test_slope_efficiency_gives_eta_opp_or_eta_aid_by_the_power_flow(key, w_ref, cache):
    eta_opp, eta_aid = _etas(key)
    r = _model("HighLiftSlopeEfficiencySpeed", cache).simulate(
        stop_time=2.0, interval=0.01, tolerance=1e-8,
        params={"w_ref": w_ref, "slope.eta_opp": eta_opp, "slope.eta_aid": eta_aid})
    assert np.all(r["slope.mode"] == np.sign(w_ref))
    np.testing.assert_allclose(r["slope.flange_a.phi"], r["slope.flange_b.phi"], rtol=0, atol=0)
    _check_power_flow(r, np.sign(w_ref), eta_opp, eta_aid)
    # each torque reversal (sine load zero at 0.5, 1, 1.5 s) is a state event: left/right rows
    for t0 in (0.5, 1.0, 1.5):
        rows = _rows_at(r, t0)
        assert len(rows) >= 2, (t0, r["time"][rows])
        assert r["slope.outPos"][rows[0]] != r["slope.outPos"][rows[-1]]


def _rigid_pair(Ja, Jb, Tm, TL, eta_opp, eta_aid, T=0.0):
    """Two inertias joined by the lossy element, starting from rest: the consistent mode
    ('stuck', or +1/-1 with its acceleration and torques). tau_out is the torque the element
    passes on to inertia b, T the breakout/drag torque on side a."""
    for d in (+1, -1):
        for k, opposing in ((1 / eta_opp, True), (eta_aid, False)):
            a = (Tm - d * T + k * TL) / (Ja + k * Jb)
            tau_out = Jb * a - TL
            if np.sign(a) == d and (d * tau_out > 0) == opposing:
                return d, a, Tm - Ja * a, tau_out
    return "stuck", 0.0, Tm, -TL


@pytest.mark.parametrize("load", [-10.0, -8.5, -5.0, 0.0, 10.0, -16.0, -20.0])
def test_slope_efficiency_holds_inside_its_loss_band_and_rolls_outside(load, cache):
    # drive 10 N.m on J_a = 1, load on J_b = 2 (both steps at 0.1 s), eta_opp 0.8, eta_aid 0.6:
    # forward needs 0.8*10 > -load, backward -load > 10/0.6; in between the element holds
    r = _model("HighLiftSlopeEfficiencyInertias", cache).simulate(
        stop_time=1.0, interval=0.01, tolerance=1e-9, params={"loadSignal.height": load})
    mode, a, ta, tout = _rigid_pair(1.0, 2.0, 10.0, load, 0.8, 0.6)
    t, w = r["time"], r["inertia_a.w"]
    after = t > 0.1 + 1e-6
    if mode == "stuck":
        assert np.all(w == 0.0) and np.all(r["slope.mode"] == 0)        # no creep, no chattering
        assert r.stats["state_events"] == 0 and r.stats["events"] == 1  # only the steps
        np.testing.assert_allclose(r["slope.flange_a.tau"][after], 10.0, rtol=1e-12)
        np.testing.assert_allclose(-r["slope.flange_b.tau"][after], -load, rtol=1e-12, atol=1e-12)
    else:
        assert np.all(r["slope.mode"][after] == mode)
        np.testing.assert_allclose(r["inertia_a.a"][after], a, rtol=1e-9)
        np.testing.assert_allclose(w[after], a * (t[after] - 0.1), rtol=1e-7, atol=1e-10)
        np.testing.assert_allclose(r["slope.flange_a.tau"][after], ta, rtol=1e-9)
        np.testing.assert_allclose(-r["slope.flange_b.tau"][after], tout, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(r["inertia_b.w"], w, rtol=0, atol=1e-12)   # rigid
        # the support takes the loss torque
        np.testing.assert_allclose(r["fixed.flange.tau"][after], ta - tout, rtol=1e-9, atol=1e-12)


def test_slope_efficiency_under_an_alternating_drive_has_no_chattering(tmp_path):
    # LossyGearDemo1-like: sine drive, ramp load; the element rolls both ways and sticks; every
    # mode switch is one event, the loss power is never negative, the power balance closes
    m = _inline(tmp_path, """
model Alternating "slope efficiency between two inertias, sine drive and ramp load"
  HighLift.Components.SlopeEfficiency slope(eta_opp=0.7, eta_aid=0.5) "Efficiency";
  Rotational.Components.Inertia inertia_a(J=1) "Input inertia";
  Rotational.Components.Inertia inertia_b(J=1.5, phi(fixed=true, start=0), w(fixed=true, start=0)) "Output inertia";
  Rotational.Sources.Torque drive "Drive";
  Rotational.Sources.Torque load "Load";
  Blocks.Sources.Sine driveSine(amplitude=10, f=1) "Drive signal";
  Blocks.Sources.Ramp loadRamp(height=5, duration=2, offset=-5) "Load signal";
equation
  connect(drive.flange, inertia_a.flange_a);
  connect(inertia_a.flange_b, slope.flange_a);
  connect(slope.flange_b, inertia_b.flange_a);
  connect(inertia_b.flange_b, load.flange);
  connect(driveSine.y, drive.tau);
  connect(loadRamp.y, load.tau);
end Alternating;
""")
    r = m.simulate(stop_time=2.0, interval=0.001, tolerance=1e-8)
    modes = set(np.unique(r["slope.mode"]).astype(int))
    assert modes == {-1, 0, 1}
    assert r.stats["events"] < 40
    w = r["inertia_a.w"]
    p_in = r["slope.flange_a.tau"] * w + r["slope.flange_b.tau"] * r["inertia_b.w"]
    np.testing.assert_allclose(r["slope.lossPower"], p_in, rtol=1e-8, atol=1e-10)
    assert np.all(r["slope.lossPower"] >= -1e-9)
    stuck = r["slope.mode"] == 0
    assert np.all(np.abs(w[stuck]) < 1e-10)


# ---- SlopeEfficiencyDrag ---------------------------------------------------------------------

@pytest.mark.parametrize("w_sign, load", [(1, -10.0), (1, 10.0), (-1, 10.0), (-1, -10.0), (1, 0.0)],
                         ids=["fwd-opposing", "fwd-aiding", "bwd-opposing", "bwd-aiding", "fwd-no-load"])
@pytest.mark.parametrize("speed", [0.1 * W_MAIN, W_MAIN])
def test_slope_efficiency_drag_adds_the_drag_on_the_input_side(w_sign, load, speed, cache):
    # JOINT at +20 degC: eta 0.995 both ways, T_breakout 0.03, T_drag 0.02 (no low-speed value:
    # constant). KPD convention: T_in = T_out/eta_opp + T_drag (opposing), T_out*eta_aid + T_drag
    kpd = _kpd("JOINT", "20")
    eta, T_nom = kpd["eta"], kpd["T_drag nominal"]
    r = _model("HighLiftSlopeEfficiencyDragSpeed", cache).simulate(
        stop_time=0.2, interval=0.05,
        params={"w_ref": w_sign * speed, "T_load": load, "joint.eta_opp": eta, "joint.eta_aid": eta,
                "joint.T_breakout": kpd["T_breakout"], "joint.T_drag_low": T_nom,
                "joint.T_drag_nom": T_nom, "joint.w_nom": W_MAIN, "joint.w_drag_low": 0.1 * W_MAIN})
    tout = -load                                        # what the joint passes on to the load
    mesh = tout / eta if tout * w_sign >= 0 else eta * tout
    np.testing.assert_allclose(r["joint.flange_a.tau"], w_sign * T_nom + mesh, rtol=1e-9)
    np.testing.assert_allclose(-r["joint.flange_b.tau"], tout, rtol=1e-12, atol=1e-15)


def test_slope_efficiency_drag_breaks_away_at_breakout_plus_the_load_loss(tmp_path):
    # input J_a driven by 1 N.m/s * t, output J_b with a constant opposing load of 0.5 N.m (too
    # small to back-drive: 0.6*0.5 < T_breakout): held until the drive covers the load through
    # eta_opp plus T_breakout, at t = T_breakout + 0.5/eta_opp
    m = _inline(tmp_path, """
model Breakaway "slope efficiency with drag between a ramp-driven and a loaded inertia"
  HighLift.Components.SlopeEfficiencyDrag joint(eta_opp=0.8, eta_aid=0.6, T_breakout=0.5,
    T_drag_low=0.2, w_drag_low=1, T_drag_nom=0.3, w_nom=10) "Lossy joint";
  Rotational.Components.Inertia inertia_a(J=0.01, phi(fixed=true, start=0), w(fixed=true, start=0)) "Input";
  Rotational.Components.Inertia inertia_b(J=0.02) "Output";
  Rotational.Sources.Torque drive "Drive";
  Rotational.Sources.ConstantTorque load(tau_constant=-0.5) "Opposing load";
  Blocks.Sources.Ramp ramp(height=4, duration=4) "Drive signal";
equation
  connect(ramp.y, drive.tau);
  connect(drive.flange, inertia_a.flange_a);
  connect(inertia_a.flange_b, joint.flange_a);
  connect(joint.flange_b, inertia_b.flange_a);
  connect(inertia_b.flange_b, load.flange);
end Breakaway;
""")
    r = m.simulate(stop_time=3.0, interval=0.01, tolerance=1e-9)
    t, w = r["time"], r["inertia_a.w"]
    t_break = 0.5 + 0.5 / 0.8
    held = t < t_break - 1e-6
    assert np.all(w[held] == 0.0)
    moving = np.flatnonzero(r["joint.mode"] == 1)
    assert t[moving[0]] == pytest.approx(t_break, abs=1e-6)
    after = t > t_break + 1e-6
    T = t_drag(w[after], 0.2, 1.0, 0.3, 10.0)
    tout = -r["joint.flange_b.tau"][after]
    np.testing.assert_allclose(r["joint.flange_a.tau"][after], T + tout / 0.8, rtol=1e-8)


# ---- GearEfficiencyDrag ----------------------------------------------------------------------

@pytest.mark.parametrize("temp", ["20", "-55"])
@pytest.mark.parametrize("load", [-20000.0, 20000.0], ids=["opposing", "aiding"])
@pytest.mark.parametrize("speed", [0.05 * W_GRA, 0.5 * W_GRA, W_GRA])
def test_gear_ratio_and_efficiencies_of_the_gra(temp, load, speed, cache):
    kpd = _kpd("GRA-I", temp)
    i = kpd["i"]
    p = {"gra.i": i, "gra.eta_opp": kpd["eta_opp"], "gra.eta_aid": kpd["eta_aid"],
         "gra.T_breakout": kpd["T_breakout"], "gra.T_drag_low": kpd["T_drag low"],
         "gra.w_drag_low": 0.1 * W_GRA, "gra.T_drag_nom": kpd["T_drag nominal"],
         "gra.w_nom": W_GRA, "w_ref": speed, "T_load": load}
    r = _model("HighLiftGearEfficiencyDragSpeed", cache).simulate(stop_time=0.2, interval=0.05, params=p)
    np.testing.assert_allclose(r["flap.w"], speed / i, rtol=1e-12)           # w_a/w_b = i
    T = t_drag(speed, kpd["T_drag low"], 0.1 * W_GRA, kpd["T_drag nominal"], W_GRA)
    t_out = -load / i                                   # output torque referred to the input
    mesh = t_out / kpd["eta_opp"] if load < 0 else kpd["eta_aid"] * t_out
    np.testing.assert_allclose(r["gra.flange_a.tau"], T + mesh, rtol=1e-9)
    np.testing.assert_allclose(r["gra.flange_b.tau"], load, rtol=1e-12)
    if load < 0:   # highlift.md GRA basis: 22 kNm at the output take 68 N.m (+20) / 86 N.m (-55)
        t_in_22k = 22000 / i / kpd["eta_opp"]              # at the input through the mesh
        assert t_in_22k == pytest.approx({"20": 68.0, "-55": 86.0}[temp], rel=0.01)


def test_gear_with_i_1_and_gb_kpd_matches_slope_efficiency_drag(cache):
    kpd = _kpd("GB", "20")
    common = {"eta_opp": kpd["eta_opp"], "eta_aid": kpd["eta_aid"], "T_breakout": kpd["T_breakout"],
              "T_drag_low": kpd["T_drag low"], "w_drag_low": 0.1 * W_MAIN,
              "T_drag_nom": kpd["T_drag nominal"], "w_nom": W_MAIN}
    for load in (-50.0, 50.0):
        g = _model("HighLiftGearEfficiencyDragSpeed", cache).simulate(
            stop_time=0.1, interval=0.05,
            params={"gra.i": 1.0, "w_ref": 0.5 * W_MAIN, "T_load": load, **{f"gra.{k}": v for k, v in common.items()}})
        s = _model("HighLiftSlopeEfficiencyDragSpeed", cache).simulate(
            stop_time=0.1, interval=0.05,
            params={"w_ref": 0.5 * W_MAIN, "T_load": load, **{f"joint.{k}": v for k, v in common.items()}})
        np.testing.assert_allclose(g["gra.flange_a.tau"], s["joint.flange_a.tau"], rtol=1e-12)


def test_gear_back_drives_when_eta_aid_is_positive(cache):
    # aiding load 20 N.m on the output (i = 10: 2 N.m at the input), free input inertia
    r = _model("HighLiftGearSelfLocking", cache).simulate(
        stop_time=1.0, interval=0.01, tolerance=1e-9, params={"gear.eta_aid": 0.5})
    t = r["time"]
    after = t > 0.1 + 1e-6
    assert np.all(r["gear.mode"][after] == 1)
    w = r["inertia_a.w"][after]
    T = t_drag(w, 0.1, 1.0, 0.2, 10.0)
    tout = -r["gear.flange_b.tau"][after] / 10
    np.testing.assert_allclose(r["gear.flange_a.tau"][after], T + 0.5 * tout, rtol=1e-9)  # aiding
    np.testing.assert_allclose(r["inertia_b.w"], r["inertia_a.w"] / 10, rtol=1e-12, atol=1e-15)
    assert r["inertia_a.w"][-1] > 40


@pytest.mark.parametrize("eta_aid", [0.0, -0.5])
def test_gear_is_self_locking_when_eta_aid_is_not_positive(eta_aid, cache):
    m = _model("HighLiftGearSelfLocking", cache)
    r = m.simulate(stop_time=2.0, interval=0.01, params={"gear.eta_aid": eta_aid})
    # the aiding load alone never moves it, however large it is
    assert np.all(r["inertia_a.w"] == 0.0) and np.all(r["inertia_b.w"] == 0.0)
    assert np.all(r["gear.mode"] == 0) and r.stats["state_events"] == 0
    after = r["time"] > 0.1 + 1e-6
    np.testing.assert_allclose(r["gear.flange_b.tau"][after], 20.0, rtol=1e-12)   # it holds the load
    np.testing.assert_allclose(r["gear.flange_a.tau"][after], 0.0, atol=1e-12)    # the input sees nothing
    r = m.simulate(stop_time=2.0, interval=0.01, params={"gear.eta_aid": eta_aid, "loadSignal.height": 2000})
    assert np.all(r["inertia_a.w"] == 0.0)
    # pulling the input back against the aiding load does not release it either
    r = m.simulate(stop_time=2.0, interval=0.01, params={"gear.eta_aid": eta_aid, "driveSignal.height": -1})
    assert np.all(r["inertia_a.w"] == 0.0)


def test_self_locking_gear_moves_with_an_aiding_load_only_when_driven(cache):
    # eta_aid = 0: moving forward with the aiding load, the input supplies just the drag; the
    # mesh absorbs the load's excess. Drive 1 N.m from t = 1 s: breaks away at once (> T_breakout)
    r = _model("HighLiftGearSelfLocking", cache).simulate(
        stop_time=2.0, interval=0.01, tolerance=1e-9, params={"gear.eta_aid": 0.0, "driveSignal.height": 1})
    t, w = r["time"], r["inertia_a.w"]
    assert np.all(w[t < 1 - 1e-9] == 0.0)
    after = t > 1 + 1e-6
    assert np.all(r["gear.mode"][after] == 1)
    T = t_drag(w[after], 0.1, 1.0, 0.2, 10.0)
    np.testing.assert_allclose(r["gear.flange_a.tau"][after], T, rtol=1e-9)
    np.testing.assert_allclose(0.01 * r["inertia_a.a"][after], 1 - T, rtol=1e-8)


@pytest.mark.parametrize("amplitude, offset", [(20.0, -10.0), (10.0, -4.0)])
def test_gear_matches_lossy_gear_with_the_mapped_loss_table(amplitude, offset, cache):
    # eta_aid > 0 and T_breakout = T_drag(0): GearEfficiencyDrag == LossyGear(lossTable =
    # [w, eta_opp, eta_aid, eta_opp*T_drag(w), T_drag(w)/eta_aid]), through rolling both ways,
    # sticking and torque reversals
    r = _model("HighLiftGearVsLossyGear", cache).simulate(
        stop_time=2.0, interval=0.001, tolerance=1e-8,
        params={"driveSine.amplitude": amplitude, "loadRamp.offset": offset})
    np.testing.assert_allclose(r["inertia2.w"], r["inertia4.w"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(r["inertia2.phi"], r["inertia4.phi"], rtol=0, atol=1e-9)
    t = r["time"]
    single = np.ones(len(t), bool)                     # rows that are not at an event instant
    single[1:] &= np.diff(t) > 1e-9
    single[:-1] &= np.diff(t) > 1e-9
    np.testing.assert_allclose(r["gear.flange_a.tau"][single], r["lossyGear.flange_a.tau"][single],
                               rtol=1e-7, atol=1e-7)
    modes = r["gear.mode"]
    assert set(np.unique(modes).astype(int)) == {-1, 0, 1}
    np.testing.assert_array_equal(modes[single], r["lossyGear.mode"][single])
    assert np.all(r["gear.lossPower"] >= -1e-9)


def test_lossy_gear_with_bearing_friction_restarts_backward(tmp_path):
    m = _inline(tmp_path, """
model LGmin "LossyGear with bearing friction stops and restarts backward"
  Rotational.Components.LossyGear gear(ratio=2, lossTable=[0, 0.7, 0.5, 0.28, 0.8]) "Gear";
  Rotational.Components.Inertia inertia1(J=1, w(start=0.05, fixed=true)) "Input";
  Rotational.Components.Inertia inertia2(J=1.5, phi(fixed=true, start=0)) "Output";
  Rotational.Sources.ConstantTorque drive(tau_constant=-0.8) "Drive";
  Rotational.Sources.ConstantTorque load(tau_constant=-8.7) "Load";
equation
  connect(drive.flange, inertia1.flange_a);
  connect(inertia1.flange_b, gear.flange_a);
  connect(gear.flange_b, inertia2.flange_a);
  connect(inertia2.flange_b, load.flange);
end LGmin;
""")
    r = m.simulate(stop_time=0.2, interval=0.01)
    # Quasi-static gear law by hand (ratio 2, eta 0.7/0.5, bearing friction 0.28/0.8 N.m):
    # forward, tau_eta >= 0: tauLoss = 0.3 tau_a + 0.28 -> tau_a = 8.66/2.15; once stuck at w = 0
    # it restarts backward (sa < tauLossMin_m) with tau_eta >= 0: tauLoss = -tau_a - 0.8 ->
    # tau_a = 6.5/4.75. The event iteration must find that combination: from the locked solution
    # (tau_eta < 0) it swaps between two inconsistent ones.
    t, mode, tau_a = r["time"], r["gear.mode"], r["gear.flange_a.tau"]
    forward, backward = t < 0.01, t > 0.011
    assert np.all(mode[forward] == 1) and np.all(mode[backward] == -1)
    np.testing.assert_allclose(tau_a[forward], 8.66 / 2.15, rtol=1e-9)
    np.testing.assert_allclose(tau_a[backward], 6.5 / 4.75, rtol=1e-9)
    np.testing.assert_allclose(r["inertia1.a"][backward], -0.8 - 6.5 / 4.75, rtol=1e-9)
    assert r.stats["state_events"] == 1


# ---- DisconnectSpringDamper ------------------------------------------------------------------

def test_disconnect_drops_the_torque_with_its_time_constant_and_frees_the_load(cache):
    # steady 10 N.m through the shaft until t_fail = 0.5 s, then tau = f*(k phi_rel + d w_rel)
    # with f = exp(-(t - t_fail)/T_fail), T_fail = 1 ms; the output (J = 100) coasts under its load
    r = _model("HighLiftDisconnect", cache).simulate(stop_time=0.6, interval=1e-4, tolerance=1e-9)
    t, tau, f = r["time"], r["shaft.tau"], r["shaft.f"]
    before = t < 0.5 - 1e-9
    np.testing.assert_allclose(tau[before], -10.0, rtol=1e-9)
    np.testing.assert_allclose(r["loadInertia.w"][before], 10.0, rtol=1e-9)
    rows = _rows_at(r, 0.5)
    assert len(rows) == 2 and r.stats["time_events"] == 1          # a time event at t_fail
    s = t - 0.5
    after = s > 1e-9
    np.testing.assert_allclose(f[after], np.exp(-s[after] / 1e-3), rtol=1e-9)
    early = after & (s <= 3e-3)
    np.testing.assert_allclose(tau[early] / -10.0, np.exp(-s[early] / 1e-3), rtol=2e-3)
    assert np.all(np.abs(tau[s > 0.03]) < 1e-9)                    # disconnected
    # the two sides move independently: the input keeps its speed, the output coasts
    np.testing.assert_allclose(r["speed.w"], 10.0, rtol=1e-12)
    w_free = 10.0 + (-10.0 * s + 10.0 * 1e-3 * (1 - np.exp(-s / 1e-3))) / 100.0
    np.testing.assert_allclose(r["loadInertia.w"][after], w_free[after], rtol=0, atol=1e-7)
    assert r["shaft.w_rel"][-1] == pytest.approx(-0.1 * 0.1 + 1e-4, rel=1e-3)


def test_disconnect_never_happens_by_default(tmp_path):
    m = _inline(tmp_path, """
model Healthy "two inertias on a shaft that keeps its default (never failing) t_fail"
  HighLift.Components.DisconnectSpringDamper shaft(k=100, d=0, phi_rel(start=0.1, fixed=true),
    w_rel(start=0, fixed=true)) "Healthy shaft";
  Rotational.Components.Inertia inertia1(J=1, phi(fixed=true, start=0), w(fixed=true, start=0)) "Side a";
  Rotational.Components.Inertia inertia2(J=1) "Side b";
equation
  connect(inertia1.flange_b, shaft.flange_a);
  connect(shaft.flange_b, inertia2.flange_a);
end Healthy;
""")
    r = m.simulate(stop_time=2.0, interval=0.01, tolerance=1e-9)
    assert np.all(r["shaft.f"] == 1.0) and r.stats["events"] == 0
    # undamped two-mass oscillator: phi_rel = 0.1 cos(sqrt(2 k/J) t)
    np.testing.assert_allclose(r["shaft.phi_rel"], 0.1 * np.cos(np.sqrt(200) * r["time"]), atol=1e-5)


# ---- Jamming ----------------------------------------------------------------------------------

def _jam_slip(s, w0, T_drive, T_jam, T_fail, J):
    """Speed of a shaft driven by T_drive against T_j = T_jam (1 - exp(-s/T_fail)), s = t - t_fail."""
    return w0 + ((T_drive - T_jam) * s + T_jam * T_fail * (1 - np.exp(-s / T_fail))) / J


def test_jam_brakes_the_moving_shaft_to_rest_and_holds_it(cache):
    # drive 20 N.m on J = 0.1: free until t_fail = 0.5 s (w = 200 t), then the jam builds up to
    # T_jam = 50 N.m (T_fail = 10 ms), stops the shaft and holds the 20 N.m without creep
    r = _model("HighLiftJam", cache).simulate(stop_time=1.5, interval=1e-3, tolerance=1e-9)
    t, w = r["time"], r["inertia.w"]
    free = t < 0.5 - 1e-9
    np.testing.assert_allclose(w[free], 200 * t[free], rtol=1e-9, atol=1e-12)
    assert np.all(r["jam.tau"][free] == 0) and np.all(r["jam.mode"][free] == 2)
    s = t - 0.5
    w_slip = _jam_slip(s, 100.0, 20.0, 50.0, 0.01, 0.1)
    t_stop = 0.5 + s[np.flatnonzero((w_slip < 0) & (s > 0))[0]]
    slipping = (s > 0) & (t < t_stop - 2e-3)
    np.testing.assert_allclose(w[slipping], w_slip[slipping], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(r["jam.T_j"][s > 0], 50 * (1 - np.exp(-s[s > 0] / 0.01)), rtol=1e-9)
    stuck = np.flatnonzero(r["jam.mode"] == 0)
    assert abs(t[stuck[0]] - t_stop) < 2e-3
    rest = t > t[stuck[0]] + 1e-6
    assert np.all(np.abs(w[rest]) < 1e-10) and np.ptp(r["inertia.phi"][rest]) < 1e-10
    np.testing.assert_allclose(r["jam.tau"][rest], 20.0, rtol=1e-9)   # it carries the drive torque


def test_jam_slips_when_the_drive_exceeds_the_jamming_torque(cache):
    r = _model("HighLiftJam", cache).simulate(
        stop_time=1.5, interval=1e-3, tolerance=1e-9, params={"jam.T_jam": 15.0})
    t, w = r["time"], r["inertia.w"]
    s = t - 0.5
    after = s > 1e-9
    np.testing.assert_allclose(w[after], _jam_slip(s[after], 100.0, 20.0, 15.0, 0.01, 0.1), rtol=1e-7)
    assert np.all(r["jam.mode"][after] == 1)
    np.testing.assert_allclose(r["jam.tau"][after], r["jam.T_j"][after], rtol=1e-12)


def test_jam_at_standstill_holds_below_T_jam_and_breaks_away_above(cache):
    # shaft at rest, the jam sets in at 0.5 s; the drive ramps 0 -> 100 N.m over 1 s from t = 1 s
    # and reaches T_jam = 50 N.m at t = 1.5 s
    r = _model("HighLiftJam", cache).simulate(
        stop_time=2.0, interval=1e-3, tolerance=1e-9,
        params={"ramp.offset": 0.0, "ramp.height": 100.0, "ramp.startTime": 1.0})
    t, w = r["time"], r["inertia.w"]
    held = t < 1.5 - 1e-6
    assert np.all(w[held] == 0.0) and np.all(r["inertia.phi"][held] == 0.0)
    moving = np.flatnonzero(r["jam.mode"] == 1)
    assert t[moving[0]] == pytest.approx(1.5, abs=1e-6)
    after = t > 1.5 + 1e-6
    s = t[after] - 1.5
    np.testing.assert_allclose(w[after], 100 * s**2 / 2 / 0.1, rtol=1e-6, atol=1e-9)


def test_jam_never_happens_by_default(tmp_path):
    m = _inline(tmp_path, """
model NoJam "a driven shaft with a jam element at its defaults"
  HighLift.Components.Jamming jam "Jam that never sets in";
  Rotational.Components.Inertia inertia(J=0.1, phi(fixed=true, start=0), w(fixed=true, start=0)) "Shaft";
  Rotational.Sources.ConstantTorque drive(tau_constant=20) "Drive";
equation
  connect(drive.flange, inertia.flange_a);
  connect(inertia.flange_b, jam.flange_a);
end NoJam;
""")
    r = m.simulate(stop_time=1.0, interval=0.01)
    np.testing.assert_allclose(r["inertia.w"], 200 * r["time"], rtol=1e-9)
    assert np.all(r["jam.T_j"] == 0.0) and r.stats["events"] == 0
