"""The value types of the KPD database: records, their keys, revisions and diffs."""

from __future__ import annotations

from dataclasses import dataclass, field

FLAT_COLUMNS: tuple[str, ...] = (
    "aircraft", "class", "name", "parameter", "temperature", "nominal", "min", "max", "unit",
    "source",
)


@dataclass(frozen=True, slots=True, order=True)
class RecordKey:
    """What identifies a record within one revision."""

    aircraft: str
    equipment_class: str
    name: str
    parameter: str
    temperature: float

    def __str__(self) -> str:
        return (f"{self.aircraft} {self.equipment_class} {self.name} {self.parameter} "
                f"@ {_num(self.temperature)} degC")


@dataclass(frozen=True, slots=True)
class Record:
    """One KPD value: nominal and tolerance band of a parameter at one temperature [degC], in
    the unit it was imported with. `revision` is the revision that introduced it (None for a
    record not yet stored)."""

    aircraft: str
    equipment_class: str
    name: str
    parameter: str
    temperature: float
    nominal: float
    min: float
    max: float
    unit: str
    source: str = ""
    revision: int | None = field(default=None, compare=False)

    @property
    def key(self) -> RecordKey:
        return RecordKey(self.aircraft, self.equipment_class, self.name, self.parameter,
                         self.temperature)

    def same_value(self, other: "Record") -> bool:
        """Equal values and unit (the source follows the value: not compared)."""
        return (self.nominal, self.min, self.max, self.unit) == (
            other.nominal, other.min, other.max, other.unit)

    def flat(self) -> dict[str, object]:
        """The record as a row of the flat format (FLAT_COLUMNS)."""
        return {"aircraft": self.aircraft, "class": self.equipment_class, "name": self.name,
                "parameter": self.parameter, "temperature": self.temperature,
                "nominal": self.nominal, "min": self.min, "max": self.max, "unit": self.unit,
                "source": self.source}

    def values_text(self) -> str:
        return f"{_num(self.nominal)} [{_num(self.min)} .. {_num(self.max)}] {self.unit}"


@dataclass(frozen=True, slots=True)
class Revision:
    """One change of the database (an import)."""

    number: int
    created: str  # ISO 8601, UTC
    source: str
    message: str
    sha256: str


@dataclass(frozen=True, slots=True)
class Diff:
    """Records added, removed and changed (old, new) from one revision to another."""

    rev1: int
    rev2: int
    added: tuple[Record, ...]
    removed: tuple[Record, ...]
    changed: tuple[tuple[Record, Record], ...]

    @property
    def empty(self) -> bool:
        return not (self.added or self.removed or self.changed)


def _num(v: float) -> str:
    return f"{v:.12g}"
