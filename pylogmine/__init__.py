"""pylogmine: model agent behaviour from action logs, SQL-first on DuckDB."""

from .workspace import Workspace, open

__all__ = ["Workspace", "open"]
__version__ = "0.1.0"
