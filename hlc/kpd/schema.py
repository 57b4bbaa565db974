"""What the KPD database may hold: equipment classes, parameter definitions and the SQL schema.

A parameter definition is (class, parameter, SI unit, adverse direction, description). The
parameter names are the library's (`library/HighLift/Equipment/<Class>.hlm`,
docs/highlift-naming.md), so one name is used in the library, the database and the docs. KPD
that the library model does not use still get a definition (marked "not used by the library
model") so that the database holds the complete data set.

Adverse direction, used by the ``worst`` value type: ``max`` for losses and anything that makes
the transmission slower or heavier to drive (drag, breakout, inertia, backlash, time
constants, resistance, release pressures), ``min`` for efficiencies and capabilities (holding
torques, displacement, supply pressure and flow, motor torque ratings), ``none`` (-> nominal)
for stiffness, ratios, trip and lock-up torques, reference speeds and design limits.
"""

from __future__ import annotations

from dataclasses import dataclass

CLASSES: tuple[str, ...] = (
    "Shaft", "Joint", "SteadyBearing", "Gearbox", "GRA", "DDGB", "TorqueLimiter", "PPU",
    "DGB", "WTB", "POB", "ADGB", "ElectricMotor", "HydraulicMotor",
)

# KPD record name (data-set type key) -> equipment class
CLASS_OF_TYPE: dict[str, str] = {
    "VDHM": "HydraulicMotor", "POB": "POB", "EMB": "POB", "DGB": "DGB",
    "STL": "TorqueLimiter", "TL-I": "TorqueLimiter", "TL-O": "TorqueLimiter",
    "SHAFT-ST": "Shaft", "SHAFT-AL": "Shaft", "JOINT": "Joint", "SB": "SteadyBearing",
    "GB": "Gearbox", "DDGB": "DDGB", "GRA-I": "GRA", "GRA-O": "GRA", "WTB": "WTB",
    "PPU": "PPU", "ADGB": "ADGB", "EM": "ElectricMotor",
}

NOT_USED = "(not used by the library model)"


@dataclass(frozen=True, slots=True)
class ParameterDef:
    """One KPD parameter of an equipment class."""

    equipment_class: str
    parameter: str
    si_unit: str
    adverse: str  # "max" | "min" | "none"
    description: str
    in_library: bool = True

    @property
    def full_description(self) -> str:
        return self.description if self.in_library else f"{self.description} {NOT_USED}"


def _defs(cls: str, rows: list[tuple]) -> list[ParameterDef]:
    out = []
    for row in rows:
        name, unit, adverse, desc, *lib = row
        out.append(ParameterDef(cls, name, unit, adverse, desc, lib[0] if lib else True))
    return out


def _drag(low: bool = True) -> list[tuple]:
    rows = [("T_breakout", "N.m", "max", "Breakout torque (static friction)")]
    if low:
        rows += [("T_drag_low", "N.m", "max", "Running drag at w_drag_low"),
                 ("w_drag_low", "rad/s", "none", "Low reference speed of T_drag_low")]
    rows += [("T_drag_nom", "N.m", "max", "Running drag at w_nom"),
             ("w_nom", "rad/s", "none", "Nominal reference speed of T_drag_nom")]
    return rows


_ETA = [("eta_opp", "1", "min", "Efficiency, opposing load (power input -> output)"),
        ("eta_aid", "1", "min", "Efficiency, aiding load (power output -> input)")]
_J = ("J", "kg.m2", "max", "Inertia")

DEFINITIONS: tuple[ParameterDef, ...] = tuple(
    _defs("HydraulicMotor", [
        ("V_max", "m3/rev", "min", "Maximum displacement"),
        ("w_max", "rad/s", "none", "Maximum speed (KPD n_max)", False),
        ("dp_nom", "Pa", "min", "Nominal pressure difference supply - return"),
        ("J_rotor", "kg.m2", "max", "Rotor inertia"),
        ("eta_hm", "1", "min", "Hydro-mechanical (load-proportional) efficiency"),
        ("eta_vol", "1", "min", "Volumetric efficiency"),
        *_drag(),
        ("tau_swash", "s", "max", "Swashplate (displacement loop) time constant"),
        ("Q_limit", "m3/s", "min", "Supply flow limit per motor"),
    ])
    + _defs("POB", [
        ("T_hold", "N.m", "min", "Static holding torque"),
        ("p_release_start", "Pa", "max", "Pressure at which the release starts", False),
        ("p_release_full", "Pa", "max", "Pressure of full release", False),
        ("t_engage", "s", "max", "Time from de-energize to 90 % holding torque"),
        ("T_drag", "N.m", "max", "Drag when released"),
        _J,
        ("k", "N.m/rad", "none", "Stiffness when engaged", False),
        ("backlash", "rad", "max", "Backlash when engaged", False),
    ])
    + _defs("DGB", [
        ("i", "1", "none", "Ratio sum of motor speeds : output"),
        *_ETA, *_drag(),
        ("backlash", "rad", "max", "Backlash at the output", False),
        ("J", "kg.m2", "max", "Output inertia without motors"),
        ("k", "N.m/rad", "none", "Stiffness at the output", False),
    ])
    + _defs("TorqueLimiter", [
        ("T_trip", "N.m", "none", "Trip torque"),
        ("k", "N.m/rad", "none", "Stiffness below trip"),
        ("phi_lockup", "rad", "none", "Ramp stroke to lockup"),
        ("k_lockup", "N.m/rad", "none", "Lock-up stiffness to ground"),
        ("T_lockup", "N.m", "none", "Lock-up holding torque before slip"),
        ("hysteresis", "1", "none", "Trip hysteresis as a fraction of T_trip"),
        *_drag(),
        ("backlash", "rad", "max", "Total backlash"),
        _J,
    ])
    + _defs("Shaft", [
        ("GJ", "N.m2", "none", "Torsional rigidity G*Jp per instance length (k = GJ/L)"),
        ("rhoJp", "kg.m2/m", "max", "Inertia per metre rho*Jp (J = rho*Jp*L)"),
        ("eta_loss", "1", "none", "Structural loss factor"),
        ("T_max", "N.m", "none", "Allowable torque (yield/1.5)"),
    ])
    + _defs("Joint", [
        ("k", "N.m/rad", "none", "Torsional stiffness"),
        ("backlash", "rad", "max", "Total backlash"),
        _J,
        ("eta", "1", "min", "Efficiency in both power-flow directions"),
        *_drag(low=False),
    ])
    + _defs("SteadyBearing", [*_drag(), _J])
    + _defs("Gearbox", [
        ("i", "1", "none", "Gear ratio w_in/w_out"), *_ETA, *_drag(),
        ("backlash", "rad", "max", "Total backlash, referred to the input"), _J,
        ("k", "N.m/rad", "none", "Stiffness, referred to the input"),
    ])
    + _defs("DDGB", [
        ("i_branch", "1", "none", "Branch ratio w_main/w_branch"),
        ("eta_opp", "1", "min", "Branch efficiency, opposing load"),
        ("eta_aid", "1", "min", "Branch efficiency, aiding load"),
        *_drag(),
        ("backlash_branch", "rad", "max", "Backlash of the branch (branch output)"),
        ("J_main", "kg.m2", "max", "Inertia of the through-drive"),
        ("J_branch", "kg.m2", "max", "Inertia of the branch (branch output)"),
        ("k_through", "N.m/rad", "none", "Stiffness of the through-drive"),
        ("k_branch", "N.m/rad", "none", "Stiffness of the branch (branch output)"),
    ])
    + _defs("GRA", [
        ("i", "1", "none", "Gear ratio w_in/w_out"),
        ("T_out_max", "N.m", "none", "Maximum operational output torque"),
        ("T_out_limit", "N.m", "none", "Static output torque limit"),
        ("travel_out", "rad", "none", "Output travel (-2..35 deg flap)", False),
        *_ETA, *_drag(),
        ("backlash_out", "rad", "max", "Total backlash at the output"),
        ("k_out", "N.m/rad", "none", "Output stiffness"),
        ("J", "kg.m2", "max", "Inertia, input"),
    ])
    + _defs("WTB", [
        ("T_hold", "N.m", "min", "Static holding torque"),
        ("T_dyn_ratio", "1", "min", "Sliding/holding torque ratio T_dynamic/T_static"),
        ("t_engage", "s", "max", "Time from the apply command to 90 % brake force"),
        *_drag(),
        ("k", "N.m/rad", "none", "Stiffness when engaged", False),
        ("backlash", "rad", "max", "Total backlash", False),
        _J,
    ])
    + _defs("PPU", [
        ("i", "1", "none", "Ratio shaft rev : PPU rev"),
        ("phi_range", "rad", "none", "Range used, PPU side (-2..35 deg flap)", False),
        ("accuracy", "rad", "max", "Accuracy, PPU side", False),
        ("resolution", "rad", "max", "Resolution, PPU side", False),
        ("T_drag", "N.m", "max", "Drag"),
        _J,
        ("backlash", "rad", "max", "Backlash, PPU side"),
    ])
    + _defs("ADGB", [
        ("i_EM", "1", "none", "EM ratio w_EM/w_out with the input held"),
        ("eta_opp", "1", "min", "Main path efficiency, opposing load"),
        ("eta_aid", "1", "min", "Main path efficiency, aiding load"),
        ("eta_em_opp", "1", "min", "EM path efficiency, opposing load"),
        ("eta_em_aid", "1", "min", "EM path efficiency, aiding load"),
        *_drag(),
        ("backlash", "rad", "max", "Backlash of the main path", False),
        ("backlash_em", "rad", "max", "Backlash of the EM shaft", False),
        ("J", "kg.m2", "max", "Main inertia"),
        ("k", "N.m/rad", "none", "Stiffness of the main path", False),
    ])
    + _defs("ElectricMotor", [
        ("k_emf", "V.s/rad", "none", "Back-EMF constant = torque constant (Ke = Kt)"),
        ("R", "Ohm", "max", "Phase-equivalent resistance"),
        ("L", "H", "none", "Inductance"),
        ("J", "kg.m2", "max", "Rotor inertia"),
        ("T_friction", "N.m", "max", "Friction torque"),
        ("T_cont", "N.m", "min", "Continuous torque", False),
        ("T_peak", "N.m", "min", "Peak torque", False),
        ("w_max", "rad/s", "none", "Maximum speed (KPD n_max)", False),
        ("I_limit", "A", "none", "Current limit", False),
    ])
)

_BY_KEY: dict[tuple[str, str], ParameterDef] = {
    (d.equipment_class, d.parameter): d for d in DEFINITIONS}


def definition(equipment_class: str, parameter: str) -> ParameterDef | None:
    """The definition of `parameter` of `equipment_class`, or None."""
    return _BY_KEY.get((equipment_class, parameter))


def class_definitions(equipment_class: str) -> list[ParameterDef]:
    """The definitions of one class, in declaration order."""
    return [d for d in DEFINITIONS if d.equipment_class == equipment_class]


SCHEMA_VERSION = 1

# The SQL schema (SQLite dialect, kept to portable SQL apart from the partial index).
# Revisions are valid-from/valid-to intervals on the records: a record belongs to revision N
# when valid_from <= N and (valid_to is NULL or valid_to > N). The partial unique index keeps
# the current revision free of duplicates; older revisions were current once, so they are too.
# The triggers are recreated on every open (like the definitions, they are owned by the code).
SCHEMA_SQL = """
CREATE TABLE IF NOT EXISTS meta (
    key TEXT PRIMARY KEY,
    value TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS units (
    symbol TEXT PRIMARY KEY,
    dimension TEXT NOT NULL,
    factor REAL NOT NULL CHECK (factor > 0),
    si_unit TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS classes (
    name TEXT PRIMARY KEY
);
CREATE TABLE IF NOT EXISTS parameters (
    class TEXT NOT NULL REFERENCES classes(name),
    parameter TEXT NOT NULL,
    si_unit TEXT NOT NULL REFERENCES units(symbol),
    adverse TEXT NOT NULL CHECK (adverse IN ('max', 'min', 'none')),
    in_library INTEGER NOT NULL CHECK (in_library IN (0, 1)),
    description TEXT NOT NULL,
    PRIMARY KEY (class, parameter)
);
CREATE TABLE IF NOT EXISTS revisions (
    number INTEGER PRIMARY KEY,
    created TEXT NOT NULL,
    source TEXT NOT NULL,
    message TEXT NOT NULL,
    sha256 TEXT NOT NULL CHECK (length(sha256) = 64)
);
CREATE TABLE IF NOT EXISTS records (
    id INTEGER PRIMARY KEY,
    aircraft TEXT NOT NULL CHECK (aircraft <> ''),
    class TEXT NOT NULL,
    name TEXT NOT NULL CHECK (name <> ''),
    parameter TEXT NOT NULL,
    temperature REAL NOT NULL,
    nominal REAL NOT NULL,
    min REAL NOT NULL,
    max REAL NOT NULL,
    unit TEXT NOT NULL REFERENCES units(symbol),
    source TEXT NOT NULL,
    valid_from INTEGER NOT NULL REFERENCES revisions(number),
    valid_to INTEGER REFERENCES revisions(number),
    CHECK (min <= nominal AND nominal <= max),
    CHECK (valid_to IS NULL OR valid_to > valid_from),
    FOREIGN KEY (class, parameter) REFERENCES parameters(class, parameter)
);
CREATE UNIQUE INDEX IF NOT EXISTS records_current
    ON records(aircraft, class, name, parameter, temperature) WHERE valid_to IS NULL;
CREATE INDEX IF NOT EXISTS records_interval ON records(valid_from, valid_to);
CREATE INDEX IF NOT EXISTS records_name ON records(aircraft, name);
DROP TRIGGER IF EXISTS records_unit_dimension;
CREATE TRIGGER records_unit_dimension
BEFORE INSERT ON records
WHEN EXISTS (SELECT 1 FROM units u, parameters p JOIN units v ON v.symbol = p.si_unit
             WHERE u.symbol = NEW.unit AND p.class = NEW.class
             AND p.parameter = NEW.parameter AND u.dimension <> v.dimension)
BEGIN
    SELECT RAISE(ABORT, 'unit mismatch');
END;
DROP TRIGGER IF EXISTS records_one_class_per_name;
CREATE TRIGGER records_one_class_per_name
BEFORE INSERT ON records
WHEN EXISTS (SELECT 1 FROM records WHERE valid_to IS NULL AND aircraft = NEW.aircraft
             AND name = NEW.name AND class <> NEW.class)
BEGIN
    SELECT RAISE(ABORT, 'equipment name used by two classes');
END;
"""


def definitions_markdown() -> str:
    """The definitions as a Markdown table (docs/kpd.md holds a copy, checked by a test)."""
    lines = ["| class | parameter | SI unit | worst | description |", "|---|---|---|---|---|"]
    lines += [f"| {d.equipment_class} | `{d.parameter}` | {d.si_unit} | {d.adverse} | "
              f"{d.full_description} |" for d in DEFINITIONS]
    return "\n".join(lines) + "\n"
