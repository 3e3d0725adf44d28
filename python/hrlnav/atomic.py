"""One way to write a file so that readers see the old file or the whole new one,
never half of one: checkpoints, exported policies, reports and pictures all use it."""

from __future__ import annotations

import os
import re
import tempfile
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path


def _temporary_prefix(name: str) -> str:
    return f".{name}."


TEMPORARY_SUFFIX = ".tmp"


def write_atomic(target: str | os.PathLike[str], write: Callable[[str], object]) -> None:
    """Calls ``write(tmp)`` on a temporary file beside ``target``, flushes it to disk,
    gives it the mode a plain ``open()`` would, and moves it over ``target``. On any
    error the temporary file is removed and ``target`` is untouched."""
    write_atomic_together({target: write})


def write_atomic_together(writes: Mapping[str | os.PathLike[str], Callable[[str], object]]) -> None:
    """``write_atomic`` for files that only make sense together (an ONNX export's models
    and the sidecar that describes them): every file is written and flushed beside its
    target before any target is replaced, so an error while writing (a full disk, a
    failing ``write``) leaves every target as it was. Only the renames, one per file and
    in order, come after that point."""
    staged: list[tuple[str, str | os.PathLike[str]]] = []
    try:
        for target, write in writes.items():
            staged.append((_stage(target, write), target))
        while staged:
            tmp, target = staged[0]
            os.replace(tmp, target)
            staged.pop(0)
    finally:
        for tmp, _ in staged:  # only after an error
            _remove(tmp)


def _stage(target: str | os.PathLike[str], write: Callable[[str], object]) -> str:
    """``write(tmp)`` on a new temporary file beside ``target``, flushed to disk and given
    the mode a plain ``open()`` would; returns its path (or removes it and raises)."""
    directory, name = os.path.split(os.path.abspath(target))
    try:
        fd, tmp = tempfile.mkstemp(prefix=_temporary_prefix(name), suffix=TEMPORARY_SUFFIX, dir=directory)
    except OSError as e:  # name the file asked for, not the temporary one
        raise OSError(f"cannot write {target}: {e.strerror} ({directory})") from None
    os.close(fd)
    try:
        write(tmp)
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        umask = os.umask(0)  # mkstemp makes the file private (0600)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
    except BaseException:
        _remove(tmp)
        raise
    return tmp


def _remove(tmp: str) -> None:
    try:
        os.unlink(tmp)
    except FileNotFoundError:
        pass


def remove_orphans(directory: str | os.PathLike[str], names: Iterable[str]) -> list[Path]:
    """Removes the temporary files that a process killed inside ``write_atomic`` left in
    ``directory`` beside each of ``names`` (``.NAME.XXXXXXXX.tmp``); returns them. Only
    for a folder no other process is writing to: a live writer's temporary looks the
    same."""
    directory = Path(directory)
    if not directory.is_dir():
        return []
    patterns = [
        re.compile(re.escape(_temporary_prefix(name)) + r"[A-Za-z0-9_]+" + re.escape(TEMPORARY_SUFFIX))
        for name in names
    ]
    removed = []
    for path in directory.iterdir():
        if any(p.fullmatch(path.name) for p in patterns) and path.is_file():
            try:
                path.unlink()
            except FileNotFoundError:
                continue
            removed.append(path)
    return sorted(removed)
