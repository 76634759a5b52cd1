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

Targets: a new path or an existing regular file (or a link to one, which is replaced by
the file). A directory, FIFO, socket or device node is refused with a
:class:`ParameterError` naming the path, before anything is written: renaming over it
would silently turn a pipe a user reads from, or a device, into a regular file.
:func:`atomic_write_all` writes several files that belong together (a firmware export's
header and module): every one is written in full before the first replaces its target,
so an error while writing leaves all the targets as they were.
"""

from __future__ import annotations

import os
import stat
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO

from .errors import ParameterError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = [
    "atomic_write", "atomic_write_all", "check_output_dir", "check_output_file", "current_umask", "new_file_mode",
    "parse_toml", "path_argument", "read_text_file", "toml_source",
]  # fmt: skip


def path_argument(field: str, value: object) -> Path:
    """``value`` as a :class:`~pathlib.Path`: a ``str`` or ``os.PathLike`` naming a path
    (not bytes, not empty, without a NUL character), else a :class:`ParameterError`
    naming ``field``. Every path the package is given goes through here, so that a wrong
    type is named by its argument, not by pathlib's ``TypeError``."""
    if not isinstance(value, (str, os.PathLike)):
        raise ParameterError(field, f"must be a str or os.PathLike path, got {type(value).__name__}")
    try:
        text = os.fspath(value)
    except TypeError as e:
        raise ParameterError(field, f"must be a str or os.PathLike path: {e}") from None
    if not isinstance(text, str):
        raise ParameterError(field, f"must be a str or os.PathLike path given as text, got {type(text).__name__}")
    if not text:
        raise ParameterError(field, "is an empty path")
    if "\0" in text:
        raise ParameterError(field, f"{text!r} contains a NUL character, which no path can hold")
    return Path(text)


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


_KINDS = (
    (stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO"), (stat.S_ISSOCK, "a socket"),
    (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
)  # fmt: skip


def _special_kind(st: os.stat_result) -> str | None:
    """What ``st`` is when it is not a regular file ("a directory", "a FIFO", ...), else None."""
    return next((kind for test, kind in _KINDS if test(st.st_mode)), None)


def _writable_target(path: str | os.PathLike[str], field: str) -> Path:
    """``path`` as a Path, refused (naming ``field``) when it exists and is not a regular
    file (module docs)."""
    target = path_argument(field, path)
    st = _stat_or_none(target, field)
    kind = None if st is None else _special_kind(st)
    if kind is not None:
        raise ParameterError(field, f"{os.fspath(target)!r} is {kind}, not a regular file: refusing to replace it")
    return target


def _write_temporary(target: Path, write: Callable[[IO[bytes]], None]) -> str:
    """``write`` into a new temporary file beside ``target``, flushed to disk with the
    target's mode; its path."""
    target.parent.mkdir(parents=True, exist_ok=True)
    mode = new_file_mode(target)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fchmod(f.fileno(), mode)
            os.fsync(f.fileno())
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return tmp


def atomic_write(path: str | os.PathLike[str], write: Callable[[IO[bytes]], None], field: str = "path") -> Path:
    """Call ``write`` on a temporary file beside ``path``, flush it to disk, give it the
    target's mode (module docs), then rename it over ``path`` in one step. On any error
    the temporary file is removed and ``path`` is left as it was. A ``path`` that is not
    a regular file is refused (``ParameterError`` naming ``field``)."""
    return atomic_write_all([(path, write)], field)[0]


def atomic_write_all(
    files: list[tuple[str | os.PathLike[str], Callable[[IO[bytes]], None]]], field: str = "path"
) -> list[Path]:
    """:func:`atomic_write` for files that belong together: every target checked, then
    every file written to its temporary beside it, and only then each renamed over its
    target. An error before the renames leaves every target as it was."""
    targets = [_writable_target(path, field) for path, _ in files]
    temporaries: list[str] = []
    try:
        for target, (_, write) in zip(targets, files):
            temporaries.append(_write_temporary(target, write))
        for tmp, target in zip(temporaries, targets):
            os.replace(tmp, target)
    except BaseException:
        for tmp in temporaries:
            Path(tmp).unlink(missing_ok=True)
        raise
    for directory in {t.parent for t in targets}:
        _fsync_directory(directory)
    return targets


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
    target = path_argument(what, path)
    if target.name in ("", ".", ".."):
        raise ParameterError(what, f"{os.fspath(path)!r}: not a file name")
    st = _stat_or_none(target, what)
    if st is not None and not stat.S_ISREG(st.st_mode):
        raise ParameterError(what, f"{os.fspath(target)!r}: is {_kind(st)}; give the name of a file to write")
    directory = target.parent if st is not None else _nearest_existing(target, what)
    _probe(directory, target, what)
    return target


def _short_path(p: Path) -> str:
    """``p`` quoted, its middle elided when it is too long to read in a message."""
    text = os.fspath(p)
    return repr(text) if len(text) <= 80 else repr(text[:38] + " … " + text[-38:])


def _stat_or_none(target: Path, what: str) -> os.stat_result | None:
    """``os.stat(target)``, None when it does not exist; other failures (no permission, a
    name too long: the path elided in the message) name ``what``."""
    try:
        return os.stat(target)
    except FileNotFoundError:
        return None
    except OSError as e:
        raise ParameterError(what, f"{_short_path(target)}: {e.strerror}") from None


def check_output_dir(path: str | os.PathLike[str], names: list[str], what: str) -> Path:
    """Refuse a directory path that could not receive the files ``names``: an existing
    file, a path through a file, an existing entry of ``names`` that is not a regular
    file, or no write permission (probed)."""
    target = path_argument(what, path)  # refuses "" (Path("") would be ".")
    st = _stat_or_none(target, what)
    if st is None:
        _probe(_nearest_existing(target, what), target, what)
        return target
    if not stat.S_ISDIR(st.st_mode):
        raise ParameterError(what, f"{os.fspath(target)!r}: is {_kind(st)}; give a directory to write into")
    for name in names:
        inner = _stat_or_none(target / name, what)
        if inner is not None and not stat.S_ISREG(inner.st_mode):
            raise ParameterError(what, f"{os.fspath(target)!r}: {name} in it is {_kind(inner)}, not a file")
    _probe(target, target, what)
    return target


# ---------------------------------------------------------------------- reading TOML files


def read_text_file(path: str | os.PathLike[str], what: str, limit: int, field: str = "source") -> str:
    """The UTF-8 text of the file ``path`` (a ``what``: "scenario file", "campaign file"),
    at most ``limit`` bytes; a missing, oversized or non-UTF-8 file is a
    :class:`ParameterError` naming the path (and, for bad UTF-8, the line); a ``path``
    that is no path at all names the argument ``field``."""
    p = path_argument(field, path)
    st = _stat_or_none(p, field)
    if st is None or not stat.S_ISREG(st.st_mode):
        kind = ": no such file" if st is None else f": it is {_special_kind(st) or 'not a regular file'}"
        # A string that names no file may have been meant as TOML text (from_toml takes both).
        texty = st is None and isinstance(path, str) and not path.lower().endswith(".toml")
        hint = " (nor TOML text: TOML text has a newline or a key = value)" if texty else ""
        raise ParameterError(str(p), f"is not a readable {what}{kind}{hint}")
    if st.st_size > limit:
        raise ParameterError(str(p), f"is larger than {limit // 2**20} MiB: not a {what}")
    try:
        data = p.read_bytes()
    except OSError as e:
        raise ParameterError(str(p), f"cannot be read: {e.strerror}") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data[: e.start].count(b"\n") + 1
        raise ParameterError(str(p), f"is not UTF-8 text (byte {e.start}, line {line}): not a {what}") from None


def toml_source(source: str | os.PathLike[str], what: str, limit: int) -> tuple[str, str, Path | None]:
    """What ``from_toml`` of a ``what`` ("scenario", "campaign") reads: ``source`` is TOML
    text (a string with a newline or a key = value) or the path of a ``what`` file of at
    most ``limit`` bytes (:func:`read_text_file`). Returns the text, its origin for
    messages ("<toml>" or the path) and the file's path (None for text); an empty string
    is refused naming ``source``."""
    if isinstance(source, str) and not source.strip():
        raise ParameterError("source", f"is empty: give the {what}'s TOML text or the path of its TOML file")
    if isinstance(source, str) and ("\n" in source or "=" in source):
        return source, "<toml>", None
    path = path_argument("source", source)
    return read_text_file(source, f"{what} file", limit), os.fspath(path), path


def parse_toml(text: str, origin: str) -> dict[str, object]:
    """The TOML document ``text`` read from ``origin``; a syntax error (with its line and
    column) or nesting too deep to read is a :class:`ParameterError` naming ``origin``."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ParameterError(origin, f"is not valid TOML: {e}") from None
    except RecursionError:
        raise ParameterError(origin, "nests arrays or tables too deeply to read (no scenario or campaign nests more than a few levels)") from None
