"""Atomic file writes: a file the user asked for is complete or absent, never half-written.

Permissions: :func:`atomic_write` writes a temporary file beside the target (``mkstemp``
creates it with mode 0600), then gives it the mode the target would have had if it had
been written in place, and renames it over the target:

* a new file gets ``0o666 & ~umask``, as ``open(path, "w")`` or a shell redirection
  would give it;
* an existing regular file keeps its permission bits (``0o777`` part; set-id and sticky
  bits are dropped), as a shell redirection ``>`` keeps them: a file a user shared with
  colleagues stays shared after a rerun. Its owner and group are not copied (the new
  file belongs to the writer).
"""

from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO

from .errors import ParameterError

__all__ = ["atomic_write", "check_output_dir", "check_output_file", "current_umask", "new_file_mode"]


def current_umask() -> int:
    """The process's umask, read without changing it where the system allows
    (``/proc/self/status`` on Linux), else by setting and restoring it."""
    try:
        with open("/proc/self/status", encoding="ascii", errors="replace") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def new_file_mode(target: Path) -> int:
    """Permission bits for a file written over ``target`` (see the module docs)."""
    try:
        st = os.stat(target)
    except OSError:
        st = None
    if st is not None and stat.S_ISREG(st.st_mode):
        return stat.S_IMODE(st.st_mode) & 0o777
    return 0o666 & ~current_umask()


def atomic_write(path: str | os.PathLike[str], write: Callable[[IO[bytes]], None]) -> Path:
    """Call ``write`` on a temporary file beside ``path``, flush it to disk, give it the
    target's mode (module docs), then rename it over ``path`` in one step. On any error
    the temporary file is removed and ``path`` is left as it was."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    mode = new_file_mode(target)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fchmod(f.fileno(), mode)
            os.fsync(f.fileno())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    _fsync_directory(target.parent)
    return target


def _fsync_directory(directory: Path) -> None:
    """Make the rename durable where the system supports it (best effort)."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


# ---------------------------------------------------------------------- checks before work
# Used by the CLI and uamgpr.study.reproduce so that a path that cannot be written is refused
# before any training or flying. They create nothing that stays: writability is probed
# with a temporary file in the nearest existing directory, removed at once.


def _nearest_existing(path: Path, what: str) -> Path:
    """The nearest existing ancestor of ``path`` (which does not exist); it must be a
    directory."""
    parent = path.parent
    while True:
        try:
            st = os.stat(parent)
        except FileNotFoundError:
            if parent.parent == parent:
                raise ParameterError(what, f"{os.fspath(path)!r}: no existing directory on the path") from None
            parent = parent.parent
            continue
        except OSError as e:
            raise ParameterError(what, f"{os.fspath(path)!r}: cannot use {os.fspath(parent)!r}: {e.strerror}") from None
        if not stat.S_ISDIR(st.st_mode):
            raise ParameterError(what, f"{os.fspath(path)!r}: {os.fspath(parent)!r} is not a directory")
        return parent


def _probe(directory: Path, path: Path, what: str) -> None:
    try:
        fd, probe = tempfile.mkstemp(prefix=".uamgpr-probe-", dir=directory)
    except OSError as e:
        raise ParameterError(what, f"{os.fspath(path)!r}: cannot write in {os.fspath(directory)!r}: {e.strerror}") from None
    os.close(fd)
    os.unlink(probe)


def _kind(st: os.stat_result) -> str:
    if stat.S_ISDIR(st.st_mode):
        return "a directory"
    if stat.S_ISREG(st.st_mode):
        return "a file"
    return "not a regular file"


def check_output_file(path: str | os.PathLike[str], what: str) -> Path:
    """Refuse, with a :class:`ParameterError` starting with ``what``, a file path that
    :func:`atomic_write` could not write: an existing directory or non-regular file
    (a device is never replaced), a path through a file, or a directory without write
    permission (probed)."""
    target = Path(path)
    if not os.fspath(target) or target.name in ("", ".", ".."):
        raise ParameterError(what, f"{os.fspath(path)!r}: not a file name")
    st = _stat_or_none(target, what)
    if st is not None and not stat.S_ISREG(st.st_mode):
        raise ParameterError(what, f"{os.fspath(target)!r}: is {_kind(st)}; give the name of a file to write")
    directory = target.parent if st is not None else _nearest_existing(target, what)
    _probe(directory, target, what)
    return target


def _stat_or_none(target: Path, what: str) -> os.stat_result | None:
    """``os.stat(target)``, None when it does not exist; other failures name ``what``."""
    try:
        return os.stat(target)
    except FileNotFoundError:
        return None
    except OSError as e:
        raise ParameterError(what, f"{os.fspath(target)!r}: {e.strerror}") from None


def check_output_dir(path: str | os.PathLike[str], names: list[str], what: str) -> Path:
    """Refuse a directory path that could not receive the files ``names``: an existing
    file, a path through a file, an existing entry of ``names`` that is not a regular
    file, or no write permission (probed)."""
    target = Path(path)
    if not os.fspath(target):
        raise ParameterError(what, "is an empty path")
    st = _stat_or_none(target, what)
    if st is None:
        _probe(_nearest_existing(target, what), target, what)
        return target
    if not stat.S_ISDIR(st.st_mode):
        raise ParameterError(what, f"{os.fspath(target)!r}: is {_kind(st)}; give a directory to write into")
    for name in names:
        try:
            inner = os.stat(target / name)
        except FileNotFoundError:
            continue
        except OSError as e:
            raise ParameterError(what, f"{os.fspath(target / name)!r}: {e.strerror}") from None
        if not stat.S_ISREG(inner.st_mode):
            raise ParameterError(what, f"{os.fspath(target)!r}: {name} in it is {_kind(inner)}, not a file")
    _probe(target, target, what)
    return target
