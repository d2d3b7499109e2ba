"""Atomic file writes: a crash or Ctrl-C leaves either the previous file or the complete new one.

:func:`write_bytes` writes to a temporary file in the destination folder, flushes and ``fsync``s it, gives it
the usual permissions (``0666`` less the umask; ``mkstemp`` creates ``0600``), then renames it over the
destination with :func:`os.replace` (atomic on POSIX and Windows within one file system). Every writer of the
stack (configuration files, results tables, plots, pictures) goes through it.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def _file_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; return the path."""
    path = Path(path)
    handle, temp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.chmod(temp, _file_mode())
        with os.fdopen(handle, "wb") as file:
            file.write(data)
            file.flush()
            os.fsync(file.fileno())
        os.replace(temp, path)
    except BaseException:
        if os.path.exists(temp):
            os.unlink(temp)
        raise
    return path
