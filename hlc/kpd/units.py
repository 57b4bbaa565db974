"""Units known to the KPD database: symbol -> dimension and factor to the SI unit.

Records keep the unit they were imported with (``rpm``, ``kNm``, ``deg``); resolution converts
to the parameter definition's SI unit with `to_si`. Dimensions are named quantities rather
than exponent vectors on purpose: an angle (rad) and a ratio (1) are both dimensionless in SI
but must not be confused in a data set, and neither must a stiffness per radian and a torque.
All conversions are pure factors (no offsets: temperatures are a record key, not a value).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hlc.kpd.errors import KpdError


@dataclass(frozen=True, slots=True)
class Unit:
    """A unit symbol, its dimension and the factor that converts a value to SI."""

    symbol: str
    dimension: str
    factor: float

    @property
    def si(self) -> str:
        """The SI unit of this unit's dimension."""
        return SI_UNITS[self.dimension]


# dimension -> SI unit symbol (the spelling of the library: N.m, kg.m2, V.s/rad)
SI_UNITS: dict[str, str] = {
    "torque": "N.m",
    "torsional stiffness": "N.m/rad",
    "angle": "rad",
    "angular velocity": "rad/s",
    "inertia": "kg.m2",
    "time": "s",
    "inductance": "H",
    "resistance": "Ohm",
    "pressure": "Pa",
    "displacement": "m3/rev",
    "volume flow": "m3/s",
    "dimensionless": "1",
    "torque constant": "V.s/rad",
    "torsional rigidity": "N.m2",
    "inertia per length": "kg.m2/m",
    "length": "m",
    "current": "A",
    "voltage": "V",
    "mass": "kg",
    "force": "N",
}

_DEG = math.pi / 180
_RPM = 2 * math.pi / 60
_LBF = 4.4482216152605  # N
_INCH = 0.0254  # m

_TABLE: dict[str, tuple[str, tuple[str, ...], float]] = {
    # key: (dimension, symbols, factor)
    "N.m": ("torque", ("N.m", "Nm", "N m", "N*m"), 1.0),
    "kN.m": ("torque", ("kN.m", "kNm"), 1e3),
    "mN.m": ("torque", ("mN.m", "mNm"), 1e-3),
    "lbf.in": ("torque", ("lbf.in", "lbf in"), _LBF * _INCH),
    "N.m/rad": ("torsional stiffness", ("N.m/rad", "Nm/rad", "N m/rad"), 1.0),
    "kN.m/rad": ("torsional stiffness", ("kN.m/rad", "kNm/rad"), 1e3),
    "MN.m/rad": ("torsional stiffness", ("MN.m/rad", "MNm/rad"), 1e6),
    "N.m/deg": ("torsional stiffness", ("N.m/deg", "Nm/deg"), 1 / _DEG),
    "rad": ("angle", ("rad",), 1.0),
    "mrad": ("angle", ("mrad",), 1e-3),
    "deg": ("angle", ("deg", "°"), _DEG),
    "arcmin": ("angle", ("arcmin",), _DEG / 60),
    "rev": ("angle", ("rev",), 2 * math.pi),
    "rad/s": ("angular velocity", ("rad/s",), 1.0),
    "rpm": ("angular velocity", ("rpm", "1/min", "rev/min"), _RPM),
    "deg/s": ("angular velocity", ("deg/s",), _DEG),
    "kg.m2": ("inertia", ("kg.m2", "kg m2", "kg*m2", "kg.m^2", "kg m^2"), 1.0),
    "g.cm2": ("inertia", ("g.cm2", "g cm2"), 1e-7),
    "s": ("time", ("s",), 1.0),
    "ms": ("time", ("ms",), 1e-3),
    "min": ("time", ("min",), 60.0),
    "H": ("inductance", ("H",), 1.0),
    "mH": ("inductance", ("mH",), 1e-3),
    "Ohm": ("resistance", ("Ohm", "ohm", "Ω"), 1.0),
    "mOhm": ("resistance", ("mOhm",), 1e-3),
    "Pa": ("pressure", ("Pa",), 1.0),
    "kPa": ("pressure", ("kPa",), 1e3),
    "MPa": ("pressure", ("MPa",), 1e6),
    "bar": ("pressure", ("bar",), 1e5),
    "psi": ("pressure", ("psi",), _LBF / _INCH**2),
    "m3/rev": ("displacement", ("m3/rev",), 1.0),
    "cm3/rev": ("displacement", ("cm3/rev", "cc/rev"), 1e-6),
    "in3/rev": ("displacement", ("in3/rev",), _INCH**3),
    "m3/s": ("volume flow", ("m3/s",), 1.0),
    "L/min": ("volume flow", ("L/min", "l/min"), 1e-3 / 60),
    "cm3/s": ("volume flow", ("cm3/s",), 1e-6),
    "1": ("dimensionless", ("1", "-"), 1.0),
    "%": ("dimensionless", ("%",), 1e-2),
    "V.s/rad": ("torque constant", ("V.s/rad", "V s/rad", "Nm/A", "N.m/A"), 1.0),
    "N.m2": ("torsional rigidity", ("N.m2", "Nm2", "N m2"), 1.0),
    "kg.m2/m": ("inertia per length", ("kg.m2/m", "kg m2/m"), 1.0),
    "m": ("length", ("m",), 1.0),
    "mm": ("length", ("mm",), 1e-3),
    "cm": ("length", ("cm",), 1e-2),
    "A": ("current", ("A",), 1.0),
    "mA": ("current", ("mA",), 1e-3),
    "V": ("voltage", ("V",), 1.0),
    "kg": ("mass", ("kg",), 1.0),
    "N": ("force", ("N",), 1.0),
    "kN": ("force", ("kN",), 1e3),
}

UNITS: dict[str, Unit] = {
    symbol: Unit(symbol, dim, factor)
    for dim, symbols, factor in _TABLE.values() for symbol in symbols
}


def unit(symbol: str) -> Unit:
    """The unit `symbol`; KpdError if unknown."""
    try:
        return UNITS[symbol]
    except KeyError:
        raise KpdError(f"unknown unit '{symbol}'") from None


def is_known(symbol: str) -> bool:
    return symbol in UNITS


def to_si(value: float, symbol: str) -> float:
    """`value` in unit `symbol` converted to that dimension's SI unit."""
    factor = unit(symbol).factor
    return value if factor == 1.0 else value * factor


def same_dimension(a: str, b: str) -> bool:
    """Whether units `a` and `b` (both known) measure the same quantity."""
    return unit(a).dimension == unit(b).dimension


def label_unit(text: str) -> str | None:
    """The unit symbol in a data-set label's brackets, tolerating annotations:
    ``V s/rad = Nm/A`` -> ``V s/rad``, ``deg PPU`` -> ``deg``, ``% T_trip`` -> ``%``."""
    text = text.strip()
    for candidate in (text, text.split(" = ")[0].strip(), text.split()[0] if text else ""):
        if candidate in UNITS:
            return candidate
    return None
