"""One way to write a file so that readers see the old file or the whole new one,
never half of one: checkpoints, exported policies, reports and pictures all use it."""

from __future__ import annotations

import os
import tempfile
from typing import Callable


def write_atomic(target: str | os.PathLike[str], write: Callable[[str], None]) -> None:
    """Calls ``write(tmp)`` on a temporary file beside ``target``, flushes it to disk,
    gives it the mode a plain ``open()`` would, and moves it over ``target``. On any
    error the temporary file is removed and ``target`` is untouched."""
    directory, name = os.path.split(os.path.abspath(target))
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=".tmp", dir=directory)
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
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
