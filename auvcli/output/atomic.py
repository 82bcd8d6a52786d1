"""Single files written atomically: a temporary sibling renamed into place (:func:`atomic_file`)."""

from __future__ import annotations

import contextlib
import errno
import os
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

from auvcli.errors import OutputError, UsageError
from auvcli.output.paths import _protected_reason, _shown, _special_kind, check_file_target
from auvcli.output.temporaries import _tmp_prefix


def _umask() -> int:
    # os.umask can only be read by setting it; do it once, at import (single-threaded).
    old = os.umask(0o022)
    os.umask(old)
    return old


_UMASK = _umask()


@contextlib.contextmanager
def atomic_file(
    path: str | os.PathLike[str], mode: str = "w", *, encoding: str | None = "utf-8", newline: str | None = "\n",
    force: bool | None = None, option: str | None = None,
) -> Iterator[IO[Any]]:
    """Open a file for writing that appears at ``path`` only when the block completes.

    The data go to a temporary sibling (``.<name>.tmp-<pid>-<random>`` in the same folder, so
    the final :func:`os.replace` is atomic); on success it is flushed, fsync'ed and renamed
    over ``path``. On any exception, including :class:`KeyboardInterrupt`, the temporary
    file is removed and ``path`` keeps its old content (or stays absent).

    Parameters
    ----------
    path : str or PathLike
        Final file name. Its folder must exist.
    mode : {"w", "wb"}
        Text or binary.
    encoding : str or None
        Text encoding (ignored for binary).
    newline : str or None
        Newline translation for text mode; ``"\\n"`` (default) writes the same bytes on
        every platform.
    force : bool or None
        ``None`` (internal writes): an existing regular file is replaced. ``True``/``False``
        (a user's output file): the rules of :func:`check_file_target` apply again at write
        time. Devices, FIFOs, sockets, folders and inputs in use are never replaced.
    option : str, optional
        Name of the option that chose ``path``, for messages.

    Yields
    ------
    file object
        Open for writing.

    Raises
    ------
    UsageError
        When the folder does not exist, the name is too long or the target is refused (exit 2).
    OutputError
        When writing fails (full disk, read-only place; exit 1); nothing is left behind.

    Examples
    --------
    >>> with atomic_file("table.csv") as fh:  # doctest: +SKIP
    ...     fh.write("a,b\\n1,2\\n")
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_file: mode must be 'w' or 'wb', got {mode!r}")
    target = Path(path)
    label = option or "output"
    if force is not None:
        check_file_target(target, force=force, option=label)
    else:
        try:
            st = os.lstat(target)
        except OSError:
            st = None
        if st is not None:
            special = _special_kind(st.st_mode)
            if special:
                raise UsageError(f"cannot write {_shown(target)}: it is {special}; auvcli never replaces devices, "
                                 "FIFOs or sockets")
            if stat.S_ISDIR(st.st_mode):
                raise UsageError(f"cannot write file {_shown(target)}: it is a folder")
            if not stat.S_ISLNK(st.st_mode) and _protected_reason(target):
                raise UsageError(f"cannot write {_shown(target)}: it is an input in use by this run")
    parent = target.parent if str(target.parent) else Path(".")
    try:
        fd, tmp_name = tempfile.mkstemp(prefix=f"{_tmp_prefix(target)}.tmp-{os.getpid()}-", dir=parent)
    except FileNotFoundError as exc:
        if not parent.is_dir():
            raise UsageError(f"cannot write {_shown(target)}: folder {_shown(parent)} does not exist") from None
        # the folder exists but refuses new files (e.g. /proc): an environmental fault, exit 1
        raise OutputError(f"cannot write {_shown(target)}: folder {_shown(parent)} does not accept new files "
                          f"({exc.strerror or exc})") from None
    except OSError as exc:
        if exc.errno == errno.ENAMETOOLONG:
            raise UsageError(f"cannot write {_shown(target)}: {exc.strerror or exc}") from None
        raise OutputError(f"cannot write {_shown(target)}: {exc.strerror or exc}") from None
    tmp = Path(tmp_name)
    try:
        os.chmod(fd, 0o666 & ~_UMASK)  # mkstemp makes 0600; give the permissions open() would
        if "b" in mode:
            fh: IO[Any] = os.fdopen(fd, "wb")
        else:
            fh = os.fdopen(fd, "w", encoding=encoding, newline=newline)
        with fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise OutputError(f"cannot write {_shown(target)}: {exc.strerror or exc}") from None
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def write_text_atomic(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8, ``\\n`` newlines) to ``path`` atomically; return the path."""
    with atomic_file(path, "w") as fh:
        fh.write(text)
    return Path(path)


