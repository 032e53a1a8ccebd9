"""The files a records batch reads: folders searched, every other entry named with its reason.

A path given is a file, or a folder searched recursively (sorted, each file once). Nothing is
dropped without a word: broken links, links to folders (not followed: no loops), FIFOs, sockets
and devices (never opened: a FIFO would block), and a second path to a file already read each
get a line of the report (:class:`seisliq.records.reading.Problem`, status "skipped").
"""

from __future__ import annotations

import os
import stat
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Problem", "expand_paths", "path_text", "scan_paths"]


@dataclass
class Problem:
    """A file (or one of its traces) that gives no record, or metadata used: ``status`` is
    "error" (not read), "refused" (read, but not usable), "skipped" (not opened: a link, a FIFO,
    a device, a second path to a file already read), "flagged" (used, with a doubt stated in
    the reason: e.g. truncated), or "metadata"."""

    path: str
    status: str
    reason: str
    trace_id: str = ""


def path_text(path: str | os.PathLike) -> str:
    """A path as text for tables and reports: bytes of a file name that are not UTF-8 appear as
    backslash escapes (``\\xff``) instead of breaking the CSV writer."""
    raw = os.fsencode(path)
    return raw.decode("utf-8", errors="backslashreplace")


def _kind(mode: int) -> str:
    for test, name in (
        (stat.S_ISFIFO, "a FIFO (named pipe)"),
        (stat.S_ISSOCK, "a socket"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
    ):
        if test(mode):
            return name
    return "not a regular file"


def _classify(path: Path) -> str | None:
    """None for a regular file (or a link to one); else why the path is not read."""
    try:
        st = os.lstat(path)
    except OSError as exc:
        return f"cannot be examined: {exc.strerror}"
    if stat.S_ISREG(st.st_mode):
        return None
    if stat.S_ISLNK(st.st_mode):
        try:
            target = os.stat(path)
        except OSError:
            return "broken symbolic link (its target does not exist)"
        if stat.S_ISREG(target.st_mode):
            return None
        if stat.S_ISDIR(target.st_mode):
            return "symbolic link to a folder: not followed (give the folder itself)"
        return f"symbolic link to {_kind(target.st_mode)}: not read"
    return f"{_kind(st.st_mode)}: not read"


def scan_paths(paths) -> tuple[list[Path], list[Problem]]:
    """Files named by ``paths`` (files, or folders searched recursively), sorted and unique,
    and every other entry met with the reason it is not read.

    Nothing is dropped without a word: broken links, links to folders (not followed: no
    loops), FIFOs, sockets and devices (never opened: a FIFO would block) each get a report
    line. File names that are not UTF-8 are kept as the file system gives them.
    """
    files: list[Path] = []
    skipped: list[Problem] = []

    def visit(p: Path) -> None:
        why = _classify(p)
        if why is None:
            files.append(p)
        else:
            skipped.append(Problem(path_text(p), "skipped", why))

    for given in paths:
        given = Path(given)
        if given.is_dir() and not given.is_symlink():
            for root, dirs, names in os.walk(given, followlinks=False):
                dirs.sort()
                base = Path(root)
                for d in dirs:
                    if (base / d).is_symlink():
                        why = _classify(base / d) or "symbolic link: not followed"
                        skipped.append(Problem(path_text(base / d), "skipped", why))
                for name in sorted(names):
                    visit(base / name)
        elif given.is_dir():  # a link to a folder given by name: the user asked for it
            for root, dirs, names in os.walk(given, followlinks=False):
                dirs.sort()
                for name in sorted(names):
                    visit(Path(root) / name)
        elif os.path.lexists(given):
            visit(given)
        else:
            raise ValueError(f"paths: {given} is neither a file nor a folder")
    seen: dict[Path, Path] = {}
    unique = []
    for p in sorted(files):
        key = p.resolve()
        if key in seen:
            skipped.append(
                Problem(path_text(p), "skipped", f"the same file as {seen[key]}: read once")
            )
        else:
            seen[key] = p
            unique.append(p)
    return unique, skipped


def expand_paths(paths) -> list[Path]:
    """The readable files of :func:`scan_paths` (what it skips is not returned)."""
    return scan_paths(paths)[0]
