"""The domain file: what the thesis asks a domain expert for, as data (pylogmine/domains/<name>.toml).

Templates in sql/ read it; users edit it without touching code.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from .resources import domains_dir

DEFAULT_DOMAIN = "robocup"


class DomainError(ValueError):
    """A domain file that cannot be used; the message names the file and the entry."""


def domain_path(domain: str | Path | None = None) -> Path:
    if domain is None:
        domain = DEFAULT_DOMAIN
    path = Path(domain)
    if path.suffix != ".toml":
        path = domains_dir() / f"{domain}.toml"
    if not path.is_file():
        raise DomainError(f"{path}: no such domain file")
    return path


def load_domain(domain: str | Path | None = None) -> dict[str, Any]:
    """Read a domain file; the result is what templates see as `domain`."""
    path = domain_path(domain)
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as error:
        raise DomainError(f"{path}: {error}") from error
    data["_path"] = str(path)
    return data
