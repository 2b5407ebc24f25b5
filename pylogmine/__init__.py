"""pylogmine: model agent behaviour from action logs, SQL-first on DuckDB."""

from .version import __version__
from .workspace import Workspace, open

__all__ = ["Workspace", "open", "__version__"]
