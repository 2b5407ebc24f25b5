"""Where the top-level sql/ and migrations/ folders are, in a checkout and in an installed wheel.

They live at the top of the repository (so they read as the project's own SQL, as in dbt), and the wheel
carries them inside the package as _sql/ and _migrations/.
"""

from __future__ import annotations

from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent


def _first_existing(*candidates: Path) -> Path:
    for candidate in candidates:
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f"none of {', '.join(map(str, candidates))} exists")


def sql_dir() -> Path:
    return _first_existing(_PACKAGE / "_sql", _PACKAGE.parent / "sql")


def migrations_dir() -> Path:
    return _first_existing(_PACKAGE / "_migrations", _PACKAGE.parent / "migrations")


def domains_dir() -> Path:
    return _PACKAGE / "domains"
