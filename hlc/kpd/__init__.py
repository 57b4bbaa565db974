"""The key performance data (KPD) database of high-lift equipment (DESIGN.md §5).

Records (aircraft, equipment class, equipment name, parameter, temperature, nominal, min, max,
unit, source, revision) live in a `Repository` (SQLite by default, `open_repository`), with a
revision per import. `resolve` gives the SI parameter values of one equipment record at a
temperature and value type (nominal, min, max, worst), with provenance. Parameter names are the
library's (`hlc.kpd.schema.DEFINITIONS`). User documentation: docs/kpd.md.
"""

from hlc.kpd.errors import KpdError, KpdUsageError, Problem
from hlc.kpd.importers import parse_bytes, read_file, to_csv, to_json
from hlc.kpd.model import FLAT_COLUMNS, Diff, Record, RecordKey, Revision
from hlc.kpd.repository import (BACKENDS, Repository, SQLiteRepository, default_location,
                                import_file, open_repository)
from hlc.kpd.resolve import VALUE_TYPES, Bound, records_used, resolve
from hlc.kpd.schema import CLASS_OF_TYPE, CLASSES, DEFINITIONS, ParameterDef, definition
from hlc.kpd.units import UNITS, Unit, to_si
from hlc.kpd.validate import validate

__all__ = [
    "BACKENDS", "Bound", "CLASSES", "CLASS_OF_TYPE", "DEFINITIONS", "Diff", "FLAT_COLUMNS",
    "KpdError", "KpdUsageError", "ParameterDef", "Problem", "Record", "RecordKey", "Repository",
    "Revision", "SQLiteRepository", "UNITS", "Unit", "VALUE_TYPES", "default_location",
    "definition", "import_file", "open_repository", "parse_bytes", "read_file",
    "records_used", "resolve", "to_csv", "to_json", "to_si", "validate",
]
