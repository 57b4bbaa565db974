"""Fixtures of the KPD tests: a seeded and an empty database in tmp_path, CSV writing."""

from __future__ import annotations

from pathlib import Path

import pytest

from hlc.kpd import FLAT_COLUMNS, SQLiteRepository, open_repository

HEADER = ",".join(FLAT_COLUMNS)


@pytest.fixture
def seeded(tmp_path: Path) -> SQLiteRepository:
    repo = open_repository(tmp_path / "kpd.sqlite")
    yield repo
    repo.close()


@pytest.fixture
def empty(tmp_path: Path) -> SQLiteRepository:
    repo = open_repository(tmp_path / "empty.sqlite", seed=False)
    yield repo
    repo.close()


def write_csv(path: Path, *rows: str, header: str = HEADER) -> Path:
    """A flat CSV file with `header` and `rows` (one string per line)."""
    path.write_text("\n".join([header, *rows]) + "\n")
    return path
