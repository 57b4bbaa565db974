"""The data-set labels (``"T_drag nominal (268 rpm) [Nm]"``) mapped to library parameter names.

A label is ``stem (annotation) [unit] (annotation)``; the stem (text before the first ``(`` or
``[``) names the KPD, per equipment class. A stem mapped to two names takes the composite
values ``"a / b"`` of the data set (``J main / branch`` -> ``J_main``, ``J_branch``). A reference
speed in the label (``(268 rpm)``) of a ``T_drag_low``/``T_drag_nom`` row also gives the
``w_drag_low``/``w_nom`` record, so the speed the drag was measured at is part of the data.
"""

from __future__ import annotations

import re

_DRAG = {"T_breakout": ("T_breakout",), "T_drag low": ("T_drag_low",),
         "T_drag nominal": ("T_drag_nom",)}

LABELS: dict[str, dict[str, tuple[str, ...]]] = {
    "HydraulicMotor": {
        "V_max": ("V_max",), "n_max": ("w_max",), "dp_nom": ("dp_nom",),
        "J_rotor": ("J_rotor",), "eta_hm": ("eta_hm",), "eta_vol": ("eta_vol",),
        "T_breakout unpressurised": ("T_breakout",), "T_drag low speed": ("T_drag_low",),
        "T_drag nominal": ("T_drag_nom",), "tau_swash": ("tau_swash",),
        "Q_limit per motor": ("Q_limit",),
    },
    "POB": {
        "T_hold static": ("T_hold",),
        "p_release start / full": ("p_release_start", "p_release_full"),
        "t_engage to 90%": ("t_engage",), "T_drag released": ("T_drag",), "J": ("J",),
        "k engaged": ("k",), "backlash engaged": ("backlash",),
    },
    "DGB": {
        "i": ("i",), "eta_opp": ("eta_opp",), "eta_aid": ("eta_aid",), **_DRAG,
        "backlash": ("backlash",), "J": ("J",), "k": ("k",),
    },
    "TorqueLimiter": {
        "T_trip": ("T_trip",), "k below trip": ("k",), "ramp stroke to lockup": ("phi_lockup",),
        "k lockup to ground": ("k_lockup",), "T_lockup hold before slip": ("T_lockup",),
        "hysteresis": ("hysteresis",), **_DRAG, "backlash": ("backlash",), "J": ("J",),
    },
    "Shaft": {
        "GJ": ("GJ",), "rho*Jp": ("rhoJp",), "structural loss factor": ("eta_loss",),
        "T_max allowable": ("T_max",),
    },
    "Joint": {
        "k": ("k",), "backlash": ("backlash",), "J": ("J",), "eta": ("eta",),
        "T_breakout": ("T_breakout",), "T_drag nominal": ("T_drag_nom",),
    },
    "SteadyBearing": {**_DRAG, "J": ("J",)},
    "Gearbox": {
        "i": ("i",), "eta_opp": ("eta_opp",), "eta_aid": ("eta_aid",), **_DRAG,
        "backlash": ("backlash",), "J": ("J",), "k": ("k",),
    },
    "DDGB": {
        "i_branch": ("i_branch",), "eta_opp branch": ("eta_opp",),
        "eta_aid branch": ("eta_aid",), **_DRAG, "backlash branch": ("backlash_branch",),
        "J main / branch": ("J_main", "J_branch"),
        "k through / branch": ("k_through", "k_branch"),
    },
    "GRA": {
        "i": ("i",), "T_out max operational": ("T_out_max",),
        "T_out limit": ("T_out_limit",), "output travel": ("travel_out",),
        "eta_opp": ("eta_opp",), "eta_aid": ("eta_aid",), **_DRAG,
        "backlash": ("backlash_out",), "k": ("k_out",), "J": ("J",),
    },
    "WTB": {
        "T_hold static": ("T_hold",), "T_dynamic / T_static": ("T_dyn_ratio",),
        "t_engage to 90%": ("t_engage",), "T_breakout released": ("T_breakout",),
        "T_drag low": ("T_drag_low",), "T_drag nominal": ("T_drag_nom",),
        "k engaged": ("k",), "backlash": ("backlash",), "J": ("J",),
    },
    "PPU": {
        "i": ("i",), "range used": ("phi_range",), "accuracy": ("accuracy",),
        "resolution": ("resolution",), "T_drag": ("T_drag",), "J": ("J",),
        "backlash": ("backlash",),
    },
    "ADGB": {
        "i_EM": ("i_EM",), "eta main path opp": ("eta_opp",),
        "eta main path aid": ("eta_aid",), "eta EM path opp": ("eta_em_opp",),
        "eta EM path aid": ("eta_em_aid",), **_DRAG,
        "backlash main / EM shaft": ("backlash", "backlash_em"), "J main": ("J",),
        "k main": ("k",),
    },
    "ElectricMotor": {
        "Ke = Kt": ("k_emf",), "R": ("R",), "L": ("L",), "J rotor": ("J",),
        "T_friction": ("T_friction",), "T_cont / T_peak": ("T_cont", "T_peak"),
        "n_max": ("w_max",), "I_limit": ("I_limit",),
    },
}

# drag parameter -> the parameter of its reference speed
SPEED_OF: dict[str, str] = {"T_drag_low": "w_drag_low", "T_drag_nom": "w_nom"}

_SPEED = re.compile(r"\((\d+(?:\.\d+)?)\s*rpm\)")
_UNIT = re.compile(r"\[([^\]]*)\]")


def stem(label: str) -> str:
    """The KPD name part of a label: the text before the first ``(`` or ``[``."""
    return re.split(r"[\[(]", label, maxsplit=1)[0].strip()


def unit_text(label: str) -> str | None:
    """The text in the label's brackets (``[Nm]`` -> ``Nm``), or None."""
    m = _UNIT.search(label)
    return m.group(1) if m else None


def reference_speed_rpm(label: str) -> float | None:
    """The reference speed of a label like ``T_drag nominal (268 rpm) [Nm]``, in rpm."""
    m = _SPEED.search(label)
    return float(m.group(1)) if m else None
