"""Result folders that a reader never sees half-written (private module).

``auvlab paper`` (and :func:`auvlab.paper.write_outputs`) write a whole folder of results. Three
rules keep it consistent:

1. **Check first.** :func:`check_output_dir` refuses an empty path, a path that is a file or lies
   under a file, a folder that cannot be written, and an existing folder that is not an earlier
   result (it would be replaced as a whole) — before any simulation runs.
2. **One writer.** :class:`OutputLock` takes an exclusive ``flock`` on a lock file beside the
   folder; a second run into the same folder is refused at once, naming the holder's pid. The
   lock is released by the kernel when its process ends, however it ends.
3. **Write aside, then swap.** Files are written into a temporary folder beside the target, and
   the finished folder replaces the target in one ``rename`` (an atomic exchange where Linux's
   ``renameat2(RENAME_EXCHANGE)`` is available; elsewhere the old folder is moved aside first, so a
   reader sees the old complete folder, briefly none, then the new complete one — never a mix).

JSON written here is strict (:func:`strict_json`): NaN and ±inf, which the JSON standard does
not have, are written as ``null`` ("not available").
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import json
import math
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from .exceptions import ConfigurationError

__all__ = [
    "OutputBusyError",
    "OutputLock",
    "atomic_dir",
    "check_output_dir",
    "json_safe",
    "strict_json",
]

RESULT_MARKER = "summary.json"
"""A folder holding this file is taken as an earlier result that may be replaced as a whole."""


class OutputBusyError(ConfigurationError):
    """Another process is writing into the same output folder."""


def check_output_dir(path: str | os.PathLike[str], name: str = "out_dir") -> Path:
    """The absolute output folder for ``path``, after every check that needs no simulation.

    Raises
    ------
    ConfigurationError
        ``path`` empty or not a path; an existing file; under a file; an existing folder that
        holds other things than an earlier result; a parent folder that cannot be written.

    Examples
    --------
    >>> check_output_dir("")
    Traceback (most recent call last):
    ...
    auvlab.exceptions.ConfigurationError: out_dir: expected a folder path, got ''
    """
    if not isinstance(path, (str, os.PathLike)) or not str(os.fspath(path)).strip():
        raise ConfigurationError(f"{name}: expected a folder path, got {path!r}")
    out = Path(os.path.abspath(os.fspath(path)))
    if out.exists() and not out.is_dir():
        raise ConfigurationError(f"{name}: {str(path)!r} exists and is a file; expected a folder")
    ancestor = out.parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise ConfigurationError(
            f"{name}: {str(path)!r} lies under the file {str(ancestor)!r}; expected a folder path"
        )
    if out.is_dir():
        entries = sorted(p.name for p in out.iterdir())
        if entries and RESULT_MARKER not in entries:
            raise ConfigurationError(
                f"{name}: {str(path)!r} is a folder holding other files (e.g. {entries[0]!r}); "
                "expected a new or empty folder or an earlier auvlab result (it is replaced as a "
                "whole)"
            )
    _probe_writable(ancestor if not out.parent.exists() else out.parent, name, path)
    return out


def _probe_writable(folder: Path, name: str, path: str | os.PathLike[str]) -> None:
    """Create and remove a folder in ``folder`` (``os.access`` says yes to root on read-only)."""
    try:
        probe = tempfile.mkdtemp(prefix=".auvlab-probe-", dir=folder)
    except OSError as exc:
        reason = os.strerror(exc.errno) if exc.errno else type(exc).__name__
        raise ConfigurationError(
            f"{name}: cannot write the results for {str(path)!r}: creating a folder in "
            f"{str(folder)!r} fails ({reason}); expected a writable location"
        ) from None
    os.rmdir(probe)


def _lock_path(out: Path) -> Path:
    return out.parent / f".{out.name}.auvlab-lock"


_HELD: dict[Path, int] = {}  # locks this process holds: path -> nesting depth


class OutputLock:
    """An exclusive, non-blocking lock on the output folder ``out`` (re-entrant in a process).

    Raises :class:`OutputBusyError` on entry when another process holds it.
    """

    def __init__(self, out: Path, name: str = "out_dir") -> None:
        self.out, self.name = Path(out), name
        self._fd: int | None = None

    def __enter__(self) -> OutputLock:
        if self.out in _HELD:
            _HELD[self.out] += 1
            return self
        import fcntl

        path = _lock_path(self.out)
        self.out.parent.mkdir(parents=True, exist_ok=True)
        while True:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "unknown"
                os.close(fd)
                if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                    raise OutputBusyError(
                        f"{self.name}: another auvlab run (pid {holder}) is writing into "
                        f"{str(self.out)!r}; wait for it to finish or choose another folder"
                    ) from None
                raise
            # the holder before us may have removed the file after we opened it: lock the file
            # that is at the path now, or try again
            try:
                same = os.path.samestat(os.fstat(fd), os.stat(path))
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.pwrite(fd, str(os.getpid()).encode(), 0)
        self._fd = fd
        _HELD[self.out] = 1
        return self

    def __exit__(self, *exc: object) -> None:
        depth = _HELD.get(self.out, 0)
        if depth > 1:
            _HELD[self.out] = depth - 1
            return
        _HELD.pop(self.out, None)
        if self._fd is not None:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(_lock_path(self.out))  # while still locked: no one can take it half-way
            os.close(self._fd)
            self._fd = None


_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux renameat2); False where that is not available."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    renameat2.argtypes = [
        ctypes.c_int,
        ctypes.c_char_p,
        ctypes.c_int,
        ctypes.c_char_p,
        ctypes.c_uint,
    ]
    rc = renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE)
    if rc == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP):
        return False  # kernel or file system without the exchange
    raise OSError(err, os.strerror(err), str(b))


@contextlib.contextmanager
def atomic_dir(out: Path, name: str = "out_dir") -> Iterator[Path]:
    """Yield a fresh temporary folder beside ``out``; on success it replaces ``out`` whole.

    On any exception (an interrupt included) the temporary folder is removed and ``out`` is left
    as it was.
    """
    with OutputLock(out, name):
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=out.parent))
        try:
            yield tmp
            if out.is_dir() and _exchange(tmp, out):
                shutil.rmtree(tmp, ignore_errors=True)  # tmp now holds the old result
            elif out.is_dir():
                old = out.parent / f".{out.name}.old-{os.getpid()}"
                os.rename(out, old)
                try:
                    os.rename(tmp, out)
                except BaseException:
                    os.rename(old, out)
                    raise
                shutil.rmtree(old, ignore_errors=True)
            else:
                os.rename(tmp, out)
        finally:
            if tmp.exists():
                shutil.rmtree(tmp, ignore_errors=True)


def json_safe(value: Any) -> Any:
    """``value`` with NaN/±inf replaced by ``None`` and numpy scalars by Python numbers.

    Examples
    --------
    >>> json_safe({"a": float("nan"), "b": [1.0, float("inf")], "c": (2, None)})
    {'a': None, 'b': [1.0, None], 'c': [2, None]}
    """
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if hasattr(value, "item") and callable(value.item) and getattr(value, "ndim", 1) == 0:
        value = value.item()  # numpy scalar
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def strict_json(value: Any) -> str:
    """Standard JSON text of ``value`` (no NaN/Infinity tokens: they become ``null``)."""
    return json.dumps(json_safe(value), indent=2, allow_nan=False)
