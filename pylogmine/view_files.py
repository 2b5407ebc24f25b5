"""The view files of sql/, read without rendering them: their names, stages and `-- build:` headers.

Kept apart from pylogmine.views (which imports jinja's finaliser, the domain checks and with them sqlglot) so that a
command can tell whether a query names a view at all at the price of listing a folder: `pylogmine sql "select 1"`
needs no domain and no renderer.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from .errors import ViewError
from .resources import sql_dir

#: A file whose name holds this marker is a blueprint: one view per learned action of the domain
#: (sql/datasets/{action}_dataset.sql gives kick_dataset, tackle_dataset, ...), so a new action needs no new file.
BLUEPRINT = "{action}"
#: Folders of sql/ that hold jinja macros (imported by the views), not views.
MACRO_FOLDERS = frozenset({"macros"})

MAIN = "main"
_BUILD_LINE = re.compile(r"^--\s*build:\s*(.*?)\s*$", re.M)
_SCHEMA_NAME = re.compile(r"^[a-z_][a-z0-9_]*$")


@dataclass(frozen=True)
class BuildSpec:
    """How a view is kept: `view` or `table` (incremental by `key`), in which schema."""

    kind: str = "view"
    schema: str = MAIN
    key: str | None = None

    @property
    def qualified_prefix(self) -> str:
        return "" if self.schema == MAIN else f"{self.schema}."


def parse_build(text: str, where: str) -> BuildSpec:
    """The `-- build:` header line of a view file (its first such line), or the default: a view in main."""
    found = _BUILD_LINE.search(text)
    if found is None:
        return BuildSpec()
    parts = [p.strip() for p in found.group(1).split(",") if p.strip()]
    if not parts or parts[0] not in ("view", "table"):
        raise ViewError(f"{where}: `-- build:` starts with view or table, got {found.group(1)!r}")
    kind, schema, key = parts[0], MAIN, None
    for part in parts[1:]:
        words = part.split()
        if words[:2] == ["incremental", "by"] and len(words) == 3 and kind == "table":
            key = words[2]
        elif words[:1] == ["schema"] and len(words) == 2 and _SCHEMA_NAME.match(words[1]):
            schema = words[1]
        else:
            raise ViewError(f"{where}: unknown `-- build:` option {part!r} (incremental by log_id, schema NAME)")
    if kind == "table" and key != "log_id":
        raise ViewError(f"{where}: a table is built `incremental by log_id` (one match at a time)")
    return BuildSpec(kind, schema, key)


@dataclass(frozen=True)
class ViewFile:
    name: str
    stage: str
    path: Path
    #: the action a blueprint view is rendered for (None for a plain view file)
    action: str | None = None

    @property
    def build(self) -> BuildSpec:
        """How the file says its view is kept, read from the file's text without rendering it: what names the view
        before it is rendered (its schema). A blueprint's build line can depend on its action (`stored`), so how a
        rendered view is kept is RenderedView.build, read from the rendered text."""
        return _file_build(self.path)


@lru_cache(maxsize=None)
def _file_build(path: Path) -> BuildSpec:
    return parse_build(path.read_text(), str(path))


@lru_cache(maxsize=1)
def files_under(root: Path) -> tuple[dict[str, ViewFile], tuple[ViewFile, ...]]:
    found: dict[str, ViewFile] = {}
    blueprints: list[ViewFile] = []
    for path in sorted(root.rglob("*.sql")):
        if path.relative_to(root).parts[0] in MACRO_FOLDERS:
            continue
        name = path.stem
        if BLUEPRINT in name:
            blueprints.append(ViewFile(name, path.parent.name, path))
            continue
        if name in found:
            raise ValueError(f"two view files are named {name}: {found[name].path} and {path}")
        found[name] = ViewFile(name, path.parent.name, path)
    return found, tuple(blueprints)


def _word_pattern(blueprint: ViewFile) -> re.Pattern[str]:
    prefix, _, suffix = blueprint.name.partition(BLUEPRINT)
    return re.compile(f"{re.escape(prefix)}[a-z0-9_]+{re.escape(suffix)}")


def words_naming_views(text: str) -> set[str]:
    """The words of `text` (lower-cased: DuckDB reads names without regard to case) that are a view file's name or
    could be a blueprint's view for some action (`*_dataset`); which of them a domain really has, the catalog
    says. Empty when the text can name no view of sql/."""
    files, blueprints = files_under(sql_dir())
    patterns = [_word_pattern(b) for b in blueprints]
    words = set(re.findall(r"[a-z_][a-z0-9_]*", text.lower()))
    return {w for w in words if w in files or any(p.fullmatch(w) for p in patterns)}
