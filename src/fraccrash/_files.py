"""Durable, atomic file writes: the one helper every output of fraccrash goes through.

A file is written under a temporary name in its own directory, flushed and fsync'd, then renamed over
its final name (``os.replace``, atomic on POSIX) and the directory is fsync'd, so a reader (or a run
killed at any moment) sees either the old file or the complete new one, never a torn one.

The temporary file is created with mode 0o666 through ``os.open``, so the kernel applies the process's
umask itself: nothing here reads or changes the umask (changing it is process-wide state).
"""

from __future__ import annotations

import os
import secrets
from pathlib import Path

TMP_SUFFIX = ".tmp"
"""Suffix of the temporary files (hidden, ``.<name>.<random>.tmp``)."""


def is_temporary(name: str) -> bool:
    """Whether ``name`` is one of our temporary names (left behind only by a kill during a write)."""
    return name.startswith(".") and name.endswith(TMP_SUFFIX) and name.count(".") >= 3


def fsync_dir(path: str | Path) -> None:
    """fsync a directory, so that a rename in it is on disk (a no-op where directories cannot be opened)."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:  # pragma: no cover - platforms without directory fds
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover - some filesystems refuse fsync on directories
        pass
    finally:
        os.close(fd)


def _create_temporary(directory: Path, name: str) -> tuple[int, Path]:
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0)
    while True:
        tmp = directory / f".{name}.{secrets.token_hex(6)}{TMP_SUFFIX}"
        try:
            return os.open(tmp, flags, 0o666), tmp
        except FileExistsError:  # pragma: no cover - 48 random bits
            continue


def write_temporary(directory: str | Path, name: str, data: bytes) -> Path:
    """Write ``data`` under a fresh temporary name for ``name`` in ``directory`` (flushed and fsync'd) and
    return that path; the caller renames it into place (``os.replace``) or removes it."""
    fd, tmp = _create_temporary(Path(directory), name)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return tmp


def atomic_write(path: str | Path, data: bytes, *, sync_dir: bool = True) -> None:
    """Write ``data`` to ``path`` atomically and durably (see the module docstring)."""
    path = Path(path)
    tmp = write_temporary(path.parent, path.name, data)
    try:
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    if sync_dir:
        fsync_dir(path.parent)
