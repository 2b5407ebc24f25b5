"""Command line: `pylogmine COMMAND`. Each module in this package registers its commands on `app`."""

from __future__ import annotations

import importlib
import pkgutil
import sys

from .app import app


def _register_commands() -> None:
    for module in pkgutil.iter_modules(__path__):
        if module.name != "app":
            importlib.import_module(f"{__name__}.{module.name}")


def main() -> None:
    try:
        _register_commands()
        app()
    except KeyboardInterrupt:  # before a command runs (while its modules import): the same one line
        print("interrupted", file=sys.stderr)
        raise SystemExit(130) from None
