"""Errors of the KPD database: located problems in data, and bad requests.

A `KpdError` carries one or more `Problem`s, each with an optional location (a file and a row
and column for CSV, a JSON path for JSON files). The CLI prints each problem as
``hlc: error: FILE:ROW:COLUMN: message`` and exits 1; `KpdUsageError` (an unknown class on the
command line, a revision that does not exist) exits 2. Neither ever shows a traceback.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable


@dataclass(frozen=True, slots=True)
class Problem:
    """One problem, located as precisely as the input format allows."""

    message: str
    file: str | None = None
    row: int | str | None = None   # CSV: 1-based line number; JSON: "[3]" or a JSON path
    column: int | str | None = None  # CSV: 1-based field number; JSON: the key

    def __str__(self) -> str:
        parts = [str(p) for p in (self.file, self.row, self.column) if p is not None]
        return ":".join(parts + [" " + self.message]) if parts else self.message


class KpdError(Exception):
    """Bad KPD data (an import, a record, a resolution request the data cannot serve)."""

    def __init__(self, problems: Iterable[Problem] | str):
        if isinstance(problems, str):
            problems = [Problem(problems)]
        self.problems = tuple(problems)
        super().__init__("\n".join(str(p) for p in self.problems))


class KpdUsageError(KpdError):
    """A bad request: unknown class, missing revision, unsupported repository URL (exit 2)."""
