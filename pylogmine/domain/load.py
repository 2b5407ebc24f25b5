"""Reading a domain file: find it, parse the TOML, run every check, and freeze the result into a `Domain`."""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from ..errors import DomainError
from ..resources import domains_dir
from .checks import (
    check_clustering,
    check_layout,
    check_numbers,
    compile_goals,
    compile_world,
)
from .expressions import NAME
from .model import Domain
from .symbols import compile_symbols

DEFAULT_DOMAIN = "robocup"


def domain_path(domain: str | Path | None = None) -> Path:
    """The file a domain name or path stands for: a shipped domain by name, or a .toml file."""
    if domain is None:
        domain = DEFAULT_DOMAIN
    path = Path(domain)
    if path.suffix != ".toml":
        path = domains_dir() / f"{domain}.toml"
    if not path.is_file():
        raise DomainError(f"{path}: no such domain file")
    return path


def parse_domain(data: bytes, path: Path) -> Domain:
    """Check the bytes of a domain file read from `path` (named in every error) and compile its expressions."""
    try:
        sections = tomllib.loads(data.decode("utf-8"))
    except UnicodeDecodeError as error:
        raise DomainError(f"{path}: not UTF-8 text ({error.reason} at byte {error.start})") from error
    except tomllib.TOMLDecodeError as error:
        raise DomainError(f"{path}: {error}") from error
    return build_domain(sections, path, hashlib.sha256(data).hexdigest())


def build_domain(sections: dict[str, Any], path: Path, sha256: str) -> Domain:
    """Check parsed sections (as read from `path`, whose bytes hash to `sha256`) and compile their expressions."""
    name = sections.get("domain", {}).get("name", "domain")
    if not isinstance(name, str) or not NAME.match(name):
        raise DomainError(f"{path}: domain.name: a lower-case identifier, got {name!r}")
    check_layout(sections, path)
    check_numbers(sections, path)
    check_clustering(sections, path)
    compiled = compile_world(sections, path)
    symbols = compile_symbols(sections, path) if "symbols" in sections else None
    goals = compile_goals(sections, path) if "goals" in sections else {}
    return Domain(
        path=path,
        sha256=sha256,
        sections=sections,
        compiled=compiled,
        symbols_sql=symbols,
        goals_sql=goals,
    )


def load_domain(domain: str | Path | Domain | None = None) -> Domain:
    """Read and check a domain file (a shipped domain's name, a path, or None for robocup).

    A Domain passes through unchanged, so a caller may hand either a loaded domain or where to find one.
    """
    if isinstance(domain, Domain):
        return domain
    path = domain_path(domain)
    return parse_domain(path.read_bytes(), path)
