"""Every file the command line writes is claimed here, and written here unless a library writes it.

The rules (docs/recording-format.md, "Outputs"): an existing file is not replaced without
``force``; a symbolic link is never followed (with ``force`` the link itself is replaced, not its
target); an output that is one of the inputs is refused; a missing parent directory is an error
unless the caller creates it and says so (the default ``runs/``); names built from user text (a
scenario's name) are reduced to a safe file name. Whole files (:func:`write_atomic`) are written to
a temporary file beside the target and renamed onto it, so a failure leaves the target as it was;
streams (:func:`open_stream`, a recording) are created exclusively and written in place, so what is
written before a failure stays readable. ``ENOSPC`` and other I/O errors become one
:class:`OutputError` line naming the file.
"""

from __future__ import annotations

import contextlib
import errno
import io
import os
import re
import stat
import sys
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import BinaryIO

from model.errors import Lgp30Error

_UNSAFE = re.compile(r"[^A-Za-z0-9._+-]+")
_NO_FOLLOW = getattr(os, "O_NOFOLLOW", 0)
_CLOEXEC = getattr(os, "O_CLOEXEC", 0)


class OutputError(Lgp30Error):
    """An output file cannot be claimed or written (exists, is a link or an input, disk full)."""


def safe_name(name: str) -> str:
    """``name`` as one file name.

    Runs of characters other than letters, digits, ``._+-`` become ``_``, leading dots and separators
    go (``../../x`` gives ``x``); never empty.

    Parameters
    ----------
    name : str
        User text (a scenario's name).

    Returns
    -------
    str
        The file name (``unnamed`` if nothing is left).
    """
    cleaned = _UNSAFE.sub("_", name).lstrip("._")
    return cleaned or "unnamed"


def io_error(path: str | os.PathLike[str], exc: OSError) -> OutputError:
    """The one-line error of a failed write to ``path`` (``disk full`` for ENOSPC).

    Parameters
    ----------
    path : str or os.PathLike
        The file written.
    exc : OSError
        The error of the write.

    Returns
    -------
    OutputError
        The error to raise.
    """
    reason = "disk full" if exc.errno == errno.ENOSPC else (exc.strerror or str(exc))
    return OutputError(f"cannot write {os.fspath(path)}: {reason}")


def claim(
    path: str | os.PathLike[str],
    *,
    force: bool = False,
    inputs: Iterable[str | os.PathLike[str]] = (),
    make_parent: bool = False,
) -> Path:
    """Check that ``path`` may be written; returns it as a :class:`Path`.

    Parameters
    ----------
    path : str or os.PathLike
        The output file.
    force : bool, optional
        Replace an existing file (or a symbolic link itself).
    inputs : iterable of str or os.PathLike, optional
        The command's input files, which the output must not be.
    make_parent : bool, optional
        Create a missing parent directory (a line on stderr says so).

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    OutputError
        If it is one of ``inputs``, a symbolic link (without ``force``; with it the link is removed, so
        that no writer follows it), a directory, an existing file (without ``force``), or if its parent
        directory is missing (unless ``make_parent``: then the directory is created and a line on stderr
        says so).
    """
    target = Path(path)
    for source in inputs:
        if _same_file(target, Path(source)):
            raise OutputError(f"{target} is also an input ({source}): refusing to overwrite it")
    try:
        info = target.lstat()
    except FileNotFoundError:
        info = None
    if info is not None:
        if stat.S_ISLNK(info.st_mode):
            if not force:
                raise OutputError(
                    f"{target} is a symbolic link (to {os.readlink(target)}): refusing to follow it; "
                    "--force replaces the link itself"
                )
            target.unlink()
        elif stat.S_ISDIR(info.st_mode):
            raise OutputError(f"{target} is a directory, not a file")
        if not force:
            raise OutputError(f"{target} exists: refusing to overwrite it without --force")
    parent = target.parent
    if not parent.is_dir():
        if parent.exists():
            raise OutputError(f"{parent} (parent of {target}) is not a directory")
        if not make_parent:
            raise OutputError(f"{parent} (parent of {target}) does not exist")
        try:
            parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise io_error(parent, exc) from None
        print(f"lgp30: created directory {parent}", file=sys.stderr)
    return target


def open_stream(path: str | os.PathLike[str], *, force: bool = False) -> BinaryIO:
    """A claimed ``path`` (see :func:`claim`) opened for writing in place, never through a link.

    Without ``force`` the file is created exclusively (an existing one is never truncated, even if
    it appeared after :func:`claim`); with ``force`` a link is removed first and a regular file or a
    device (``/dev/full``) is truncated.

    Parameters
    ----------
    path : str or os.PathLike
        The output file.
    force : bool, optional
        Replace an existing file.

    Returns
    -------
    typing.BinaryIO
        The file, written in place.

    Raises
    ------
    OutputError
        If the file exists (without ``force``), is a symbolic link, or cannot be opened.
    """
    target = Path(path)
    if force and target.is_symlink():
        target.unlink()
    flags = os.O_WRONLY | os.O_CREAT | _NO_FOLLOW | _CLOEXEC | (os.O_TRUNC if force else os.O_EXCL)
    try:
        fd = os.open(target, flags, 0o666)
    except FileExistsError:
        raise OutputError(f"{target} exists: refusing to overwrite it without --force") from None
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise OutputError(f"{target} is a symbolic link: refusing to follow it") from None
        raise io_error(target, exc) from None
    return _File(fd, os.fspath(target))


def write_atomic(path: str | os.PathLike[str], data: bytes, *, force: bool = False) -> None:
    """Write ``data`` to a claimed ``path`` whole or not at all (see :func:`atomic`).

    Parameters
    ----------
    path : str or os.PathLike
        The output file.
    data : bytes
        Its content.
    force : bool, optional
        Replace an existing file.
    """
    with atomic(path, force=force) as out:
        out.write(data)


@contextlib.contextmanager
def atomic(path: str | os.PathLike[str], *, force: bool = False) -> Iterator[BinaryIO]:
    """A binary file that replaces ``path`` when the block ends without error.

    It is a temporary file beside ``path``, renamed onto it at the end (without ``force``, linked:
    a file that appeared meanwhile is not replaced); on any error it is removed and ``path`` is left
    as it was. A ``path`` that is a device (``/dev/null``, ``/dev/full``) is written directly.

    Parameters
    ----------
    path : str or os.PathLike
        The output file.
    force : bool, optional
        Replace an existing file.

    Yields
    ------
    typing.BinaryIO
        The file to write.

    Raises
    ------
    OutputError
        For I/O errors (one line), or a file that appeared meanwhile (without ``force``).
    """
    target = Path(path)
    if force and target.exists() and not target.is_symlink() and not target.is_file():
        out = open_stream(target, force=True)
        try:
            with out:
                yield out
        except OSError as exc:  # from a write, or from the flush of close
            raise io_error(target, exc) from None
        return
    temporary = target.with_name(f".{target.name}.{os.getpid()}.part")
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | _NO_FOLLOW | _CLOEXEC
    try:
        out = _File(os.open(temporary, flags, 0o666), os.fspath(target))
    except OSError as exc:
        raise io_error(target, exc) from None
    try:
        with out:
            try:
                yield out
                out.flush()
                os.fsync(out.fileno())
            except OSError as exc:
                raise io_error(target, exc) from None
        _install(temporary, target, force)
    finally:
        with contextlib.suppress(FileNotFoundError):
            temporary.unlink()


def _install(temporary: Path, target: Path, force: bool) -> None:
    """Move the written ``temporary`` onto ``target`` (replacing it only with ``force``)."""
    try:
        if force:
            os.replace(temporary, target)
            return
        try:
            os.link(temporary, target, follow_symlinks=False)
        except FileExistsError:
            raise OutputError(f"{target} exists: refusing to overwrite it without --force") from None
        except OSError as exc:
            if exc.errno not in (errno.EPERM, errno.ENOTSUP, errno.EXDEV, errno.EMLINK):
                raise
            if target.exists() or target.is_symlink():  # a file system without hard links
                raise OutputError(f"{target} exists: refusing to overwrite it without --force") from None
            os.replace(temporary, target)
    except OutputError:
        raise
    except OSError as exc:
        raise io_error(target, exc) from None


def _same_file(a: Path, b: Path) -> bool:
    """Whether ``a`` and ``b`` name the same file (through links or other spellings)."""
    try:
        return a.samefile(b)
    except OSError:
        return a.resolve() == b.resolve()


class _File(io.RawIOBase):
    """A file descriptor written through a buffer that :meth:`flush` hands whole to :func:`os.write`.

    Bytes reach the file only when the writer flushes (or the buffer reaches ``BUFFER_BYTES``), so
    a recording grows chunk by chunk. A failed write drops the unwritten bytes instead of trying
    them again on the next flush or on close: the writer decides what stays (the recorder cuts the
    file back to its last complete chunk).
    """

    BUFFER_BYTES = 1 << 20

    def __init__(self, fd: int, name: str) -> None:
        super().__init__()
        self._fd = fd
        self._pending = bytearray()
        self.name = name

    def writable(self) -> bool:
        return True

    def seekable(self) -> bool:
        return True

    def fileno(self) -> int:
        return self._fd

    def write(self, data: bytes | bytearray | memoryview) -> int:
        self._pending += data
        if len(self._pending) >= self.BUFFER_BYTES:
            self.flush()
        return memoryview(data).nbytes

    def flush(self) -> None:
        """Write the buffer (looping over short writes), or drop it and raise the OSError."""
        pending, self._pending = memoryview(self._pending), bytearray()
        done = 0
        while done < len(pending):
            done += os.write(self._fd, pending[done:])

    def seek(self, offset: int, whence: int = os.SEEK_SET) -> int:
        self.flush()
        return os.lseek(self._fd, offset, whence)

    def tell(self) -> int:
        return os.lseek(self._fd, 0, os.SEEK_CUR) + len(self._pending)

    def truncate(self, size: int | None = None) -> int:
        self.flush()
        size = self.tell() if size is None else size
        os.ftruncate(self._fd, size)
        return size

    def close(self) -> None:
        if not self.closed:
            try:
                self.flush()
            finally:
                os.close(self._fd)
                super().close()
