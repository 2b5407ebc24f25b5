"""The folder DuckDB spills into: one per process, in the system temp directory, gone on any exit.

DuckDB's default is `.tmp` in the working directory; pylogmine gives each process a fresh folder of the system
temp directory instead. A normal exit, Ctrl-C, SIGTERM and SIGHUP (pylogmine.cli.app ends the command cleanly)
remove it at exit. A SIGKILL cannot be caught, so the folder's name says who made it, and the next pylogmine
process that opens a connection removes the folders whose maker no longer runs:

    pylogmine-spill-<machine>-<pid>-<start>-<random>

`machine` is a hash of the boot id and the pid namespace (a pid means a process only within one boot of one
namespace: a container sharing /tmp, or a folder left from before a reboot, is never judged), `start` is the
process's start time in clock ticks since boot (/proc/<pid>/stat), so a pid reused by a later process is told
apart from the one that made the folder. A folder is removed only when all of this holds: the name has this
form, the machine is this one, it is a real folder (not a link) of this user, no process with that pid and start
time runs, and it holds only DuckDB's temp files (`duckdb_temp_*`). Where /proc is missing (macOS, Windows) the
name carries no owner and such folders are left alone: only the exits that run Python code remove them.
"""

from __future__ import annotations

import atexit
import hashlib
import os
import re
import shutil
import tempfile
from pathlib import Path

PREFIX = "pylogmine-spill-"
#: what DuckDB names the files it writes into its temp directory
_DUCKDB_FILE = re.compile(r"^duckdb_temp_")
_NAME = re.compile(r"^pylogmine-spill-(?P<machine>[0-9a-f]{12})-(?P<pid>\d+)-(?P<start>\d+)-[a-z0-9_]+$")

_folder: Path | None = None
_owner: int | None = None


def start_time(pid: int) -> int | None:
    """The process's start time in clock ticks since boot (field 22 of /proc/<pid>/stat), None if it does not
    run or /proc cannot tell."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
        return int(text.rpartition(")")[2].split()[19])  # the name in (...) may hold spaces; fields 3.. follow
    except (OSError, ValueError, IndexError):
        return None


def machine() -> str | None:
    """This boot of this pid namespace, as 12 hex digits; None where /proc cannot say."""
    try:
        boot = Path("/proc/sys/kernel/random/boot_id").read_text().strip()
        namespace = os.readlink("/proc/self/ns/pid")
    except OSError:
        return None
    return hashlib.blake2b(f"{boot} {namespace}".encode(), digest_size=6).hexdigest()


def owner_prefix() -> str:
    """The start of this process's folder name: who made it, where /proc can say."""
    here, started = machine(), start_time(os.getpid())
    if here is None or started is None:
        return PREFIX
    return f"{PREFIX}{here}-{os.getpid()}-{started}-"


def spill_folder() -> Path:
    """This process's spill folder, made (and the dead's folders removed) at the first call of the process."""
    global _folder, _owner
    if _folder is None or _owner != os.getpid() or not _folder.is_dir():  # a forked child makes its own
        sweep()
        _folder, _owner = Path(tempfile.mkdtemp(prefix=owner_prefix())), os.getpid()
        atexit.register(_remove_own, _folder, _owner)
    return _folder


def _remove_own(folder: Path, owner: int) -> None:
    if os.getpid() == owner:  # not from a forked child that inherited the handler
        shutil.rmtree(folder, ignore_errors=True)


def dead_folders(root: str | Path | None = None) -> list[Path]:
    """The spill folders in `root` (default: the system temp directory) whose maker is known to have ended."""
    here = machine()
    if here is None:
        return []
    found = []
    try:
        entries = list(os.scandir(root or tempfile.gettempdir()))
    except OSError:
        return []
    for entry in entries:
        match = _NAME.match(entry.name)
        if match is None or match["machine"] != here:
            continue
        try:
            if not entry.is_dir(follow_symlinks=False) or entry.stat(follow_symlinks=False).st_uid != os.getuid():
                continue
        except OSError:
            continue
        pid, started = int(match["pid"]), int(match["start"])
        if start_time(pid) != started:  # no such process, or the pid now belongs to a later one
            found.append(Path(entry.path))
    return found


def sweep(root: str | Path | None = None) -> list[Path]:
    """Remove the dead makers' folders that hold only DuckDB's temp files; return those removed."""
    removed = []
    for folder in dead_folders(root):
        try:
            entries = list(os.scandir(folder))
            if not all(_DUCKDB_FILE.match(e.name) and e.is_file(follow_symlinks=False) for e in entries):
                continue  # something else is in it: not all of it is ours to delete
            for entry in entries:
                os.unlink(entry.path)
            folder.rmdir()
        except OSError:  # another process swept it meanwhile, or it changed under us
            continue
        removed.append(folder)
    return removed
