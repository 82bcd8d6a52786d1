"""Atomic, deterministic outputs: single files and whole report folders.

Nothing a command writes is ever half-written. A single file is written to a temporary
sibling and renamed into place (:func:`atomic_file`); a report folder is built in a
temporary sibling folder and swapped into place when the command succeeds
(:class:`OutputDir`). A failure, an exception or Ctrl-C leaves the old output untouched and
no temporary files behind.

Typical use in a command::

    from auvcli.output import OutputDir

    with OutputDir(out, force=force, command="reproduce-paper") as od:
        od.write_csv("eq10.csv", table)            # pandas DataFrame, fixed float format
        od.write_json("checks.json", checks)       # indent 2, allow_nan=False
        prov = od.write_provenance(cfg, seed=seed)  # provenance.json (deterministic part)
        od.save_figure("fig4.png", fig)            # matplotlib, no volatile metadata
        od.write_text("index.html", html)          # may show prov["git"]["revision"]
    # here the folder ``out`` holds the complete report (and a marker file)

Determinism: the same inputs give byte-identical CSV, JSON and text files, including
``provenance.json`` (config, versions, git revision, seed: see :mod:`auvcli.provenance`).
The only volatile file is the marker :data:`MARKER` (``.auvcli-output.json``) that
identifies the folder as an auvcli output; it holds the command, the creation time and the
run's volatile provenance (date, hostname, platform, command line). Compare folders
without it.

Ownership rules (one place, enforced here; README "Where auvcli writes"):

* auvcli writes only regular files and folders. It never replaces or deletes a device,
  FIFO or socket (not even with ``--force``), and never what a symbolic link points to
  (with ``--force`` the link itself is replaced).
* An existing regular file is replaced only with ``--force`` where the caller asks for it
  (``simulate --out run.mcap``; :func:`check_file_target`).
* A folder that holds the working directory or any input in use (the config file, the
  vehicle file: :func:`note_input`) is never replaced, even with ``--force``.
* A folder is an earlier auvcli output when it holds the marker :data:`MARKER`, which lists
  every file auvcli wrote there with its SHA-256 and the command that wrote it. An output of
  another command is replaced only with ``--force``. Replacing it keeps the files and empty
  folders the user added (they are moved into the new output, and a notice names them); a file auvcli wrote
  that the user changed since, or a name clash between a user's file and a new output file,
  makes the run refuse (exit 2, naming the files) unless ``--force``.
* Temporary siblings carry an ownership record (:data:`TMP_RECORD`, with the process id and
  the random token of their name); stale temporaries of dead processes are removed only when
  that record proves auvcli made them, never because of a name alone.
* Faults of the environment while writing (full disk, read-only place, ...) raise
  :class:`~auvcli.errors.OutputError` (exit 1) naming the output; nothing is left half-written
  and an earlier output stays as it was. A bad path (missing folder, a name longer than the
  file system allows, a refused target) is a :class:`~auvcli.errors.UsageError` (exit 2).
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import errno
import glob
import hashlib
import io
import json
import math
import os
import secrets
import shutil
import signal
import stat
import sys
import tempfile
import threading
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import IO, Any

from auvcli.errors import OutputError, UsageError
from auvcli.resources import display_path


def _shown(path: str | os.PathLike[str]) -> str:
    """A path as a message shows it: quoted, as :func:`auvcli.resources.display_path` shows it."""
    return repr(display_path(path))


__all__ = [
    "MARKER",
    "DEFAULT_FLOAT_FORMAT",
    "OutputDir",
    "atomic_file",
    "write_text_atomic",
    "write_bytes_atomic",
    "write_file_set",
    "dumps_json",
    "json_safe",
    "csv_text",
    "is_auvcli_output",
    "Terminated",
    "TMP_RECORD",
    "check_file_target",
    "note_input",
    "writable_dir",
]

#: Name of the marker file that identifies a folder written by auvcli.
MARKER = ".auvcli-output.json"

#: Ownership record inside every temporary folder auvcli creates (pid and token of its name).
TMP_RECORD = ".auvcli-tmp.json"

#: printf-style float format for CSV files: 12 significant digits, same bytes every run.
DEFAULT_FLOAT_FORMAT = "%.12g"


# --------------------------------------------------------------------------------------
# helpers


def _umask() -> int:
    # os.umask can only be read by setting it; do it once, at import (single-threaded).
    old = os.umask(0o022)
    os.umask(old)
    return old


_UMASK = _umask()


#: Signals held back while a folder is swapped into place or a temporary one removed.
_DEFERRED_SIGNALS = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM") if hasattr(signal, n))


def _physical(path: Path) -> Path:
    """``path`` with its folders resolved on disk (links and ``..`` as the OS reads them), its last
    name kept as given (a link there is the target itself, never followed).

    A report folder is swapped in by renaming: ``--out mission/../mission`` names the folder
    *through itself*, so once the old folder was renamed aside the path no longer led anywhere
    and the earlier output was left in a hidden ``.old`` sibling. Every rename then works on the
    one physical place the user meant.
    """
    if path.name in ("", ".", ".."):
        return path.resolve()
    return path.parent.resolve() / path.name


class Terminated(KeyboardInterrupt):
    """SIGTERM received inside an :class:`OutputDir` block: handled like Ctrl-C (exit 130)."""


def _raise_terminated(signum: int, frame: Any) -> None:
    raise Terminated(f"terminated by signal {signum}")


@contextlib.contextmanager
def _sigint_deferred() -> Iterator[None]:
    """Delay Ctrl-C (SIGINT) and SIGTERM until the block has finished, so a rename pair is not cut in half.

    Only possible in the main thread; elsewhere the block runs unprotected. The first signal
    received is delivered to its previous handler afterwards (Ctrl-C with the default
    handler raises KeyboardInterrupt).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    received: list[Any] = []
    olds: dict[int, Any] = {}
    try:
        for sig in _DEFERRED_SIGNALS:
            olds[sig] = signal.signal(sig, lambda signum, frame: received.append((signum, frame)))
    except (ValueError, OSError):  # pragma: no cover - signals unavailable
        for sig, old in olds.items():
            signal.signal(sig, old)
        yield
        return
    try:
        yield
    finally:
        for sig, old in olds.items():
            signal.signal(sig, old)
        if received:
            signum, frame = received[0]
            old = olds.get(signum)
            if callable(old):
                old(signum, frame)
            elif old == signal.SIG_DFL:
                signal.raise_signal(signum)  # the default action, now that the block is done


def _name_max(folder: Path) -> int:
    """The longest file name (bytes) the file system of ``folder`` (or its nearest existing parent) allows."""
    p = folder
    while True:
        try:
            return int(os.pathconf(p, "PC_NAME_MAX"))
        except (OSError, ValueError, AttributeError):
            if p.parent == p or not str(p):
                return 255
            p = p.parent


def _name_bytes(name: str) -> int:
    return len(os.fsencode(name))


def _tmp_prefix(target: Path) -> str:
    """``.<name>`` for the temporary siblings of ``target``, hashed when the name is long.

    A legal 255-byte name must still get a legal temporary sibling: names longer than 100
    bytes are replaced by their first characters and a hash of the whole.
    """
    name = target.name
    if _name_bytes(name) <= 100:
        return "." + name
    digest = hashlib.sha256(os.fsencode(name)).hexdigest()[:16]
    head = name
    while _name_bytes(head) > 60:
        head = head[:-1]
    return f".{head}~{digest}"


def _tmp_name(target: Path, tag: str, token: str | None = None) -> Path:
    """A fresh hidden sibling name ``.<name>.<tag>-<pid>-<token>`` of ``target`` (within NAME_MAX)."""
    token = secrets.token_hex(4) if token is None else token
    return target.parent / f"{_tmp_prefix(target)}.{tag}-{os.getpid()}-{token}"


def _check_name(path: Path, option: str) -> None:
    """A usage error when the last component of ``path`` is longer than its file system allows."""
    n, limit = _name_bytes(path.name), _name_max(path.parent if str(path.parent) else Path("."))
    if n > limit:
        raise UsageError(f"{option}: name {path.name[:40]!r}... is {n} bytes long; this file system allows "
                         f"{limit}; choose a shorter name")
    for part in path.parent.parts:
        if _name_bytes(part) > limit:
            raise UsageError(f"{option}: folder name {part[:40]!r}... in {str(path)[:60]!r}... is "
                             f"{_name_bytes(part)} bytes long; this file system allows {limit}")


_KINDS = ((stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
          (stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISSOCK, "a socket"))


def _special_kind(mode: int) -> str | None:
    """``"a character device"`` etc. for a file type auvcli never replaces, else None."""
    for test, what in _KINDS:
        if test(mode):
            return what
    return None


def writable_dir(path: str | os.PathLike[str]) -> str | None:
    """``path`` as a string when it is (or can be made) a folder this process can write into, else None.

    Missing folders are created (mode 0700 for the last one). Writability is probed by
    creating and removing a file, which also detects read-only file systems and root-owned
    folders under a non-root user.

    Parameters
    ----------
    path : str or PathLike
        Candidate folder.

    Returns
    -------
    str or None
    """
    p = Path(path)
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        p.mkdir(mode=0o700, exist_ok=True)
        if p.is_symlink() or not p.is_dir():
            return None
        fd, probe = tempfile.mkstemp(prefix=".auvcli-probe-", dir=p)
        os.close(fd)
        os.unlink(probe)
    except OSError:
        return None
    return str(p)


# -- inputs in use ---------------------------------------------------------------------

_INPUTS: set[str] = set()


def note_input(path: str | os.PathLike[str]) -> None:
    """Record a file read by this run (config, vehicle file): no output may replace it or a folder holding it.

    Parameters
    ----------
    path : str or PathLike
        The file (resolved to its real path).
    """
    with contextlib.suppress(OSError, ValueError):
        _INPUTS.add(os.path.realpath(path))


def _protected_reason(path: Path) -> str | None:
    """Why ``path`` must never be replaced (it is or holds the working folder or an input in use), else None."""
    try:
        real = Path(os.path.realpath(path))
    except (OSError, ValueError):
        return None
    held: list[tuple[str, str]] = []
    with contextlib.suppress(OSError):
        held.append(("the current working folder", os.path.realpath(os.getcwd())))
    held.extend(("the input file", f) for f in sorted(_INPUTS))
    for what, item in held:
        q = Path(item)
        if q == real or real in q.parents:
            return f"{what} {item!r}" if q != real else f"{what} {item!r} itself"
    return None


def check_file_target(path: str | os.PathLike[str], *, force: bool = False, option: str = "--out") -> Path:
    """Check, before any work, that a single output file may be written at ``path``.

    Refused (:class:`UsageError`, exit 2): a missing folder, a name too long for the file
    system, a folder, a device, FIFO or socket (even with ``force``), an input in use (even with
    ``force``), and without ``force`` an existing regular file or symbolic link (auvcli cannot
    tell that it wrote it).

    Parameters
    ----------
    path : str or PathLike
        The output file.
    force : bool
        Allow replacing an existing regular file (or a symbolic link itself, not its target).
    option : str
        Name of the option that chose ``path``, for messages.

    Returns
    -------
    Path
    """
    target = Path(path)
    if target.name in ("", ".", ".."):
        raise UsageError(f"{option}: {str(target)!r} is not a file name")
    _check_name(target, option)
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.is_dir():
        raise UsageError(f"{option}: cannot write {_shown(target)}: folder {_shown(parent)} does not exist")
    try:
        st = os.lstat(target)
    except FileNotFoundError:
        return target
    except OSError as exc:
        raise UsageError(f"{option}: cannot inspect {_shown(target)}: {exc.strerror or exc}") from None
    named = option.startswith("-")  # an option names the file; else (init) the command names it in a folder
    special = _special_kind(st.st_mode)
    if special:
        raise UsageError(f"{option}: {_shown(target)} is {special}; auvcli writes only regular files and never "
                         f"replaces devices, FIFOs or sockets (not even with --force); "
                         f"choose {'a file name' if named else 'another folder'}")
    if stat.S_ISDIR(st.st_mode):
        raise UsageError(f"{option}: cannot write file {_shown(target)}: it is a folder")
    reason = _protected_reason(target) if not stat.S_ISLNK(st.st_mode) else None
    if reason:
        raise UsageError(f"{option}: {_shown(target)} is {reason}, in use by this run; refusing to replace it "
                         "(even with --force)")
    if not force:
        what = "a symbolic link" if stat.S_ISLNK(st.st_mode) else "an existing file"
        raise UsageError(f"{option}: {_shown(target)} is {what}; refusing to overwrite it "
                         f"(use --force to replace it, or choose {'another name' if named else 'another folder'})")
    return target


def _rm(path: Path) -> None:
    """Remove a file, symlink or folder tree; never raises."""
    try:
        if path.is_symlink() or path.is_file():
            path.unlink()
        elif path.is_dir():
            shutil.rmtree(path, ignore_errors=True)
    except OSError:
        pass


def _pid_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True
    return True


def _write_tmp_record(folder: Path, token: str) -> None:
    """The ownership record of a temporary folder: proof for a later stale-temporary clean-up."""
    rec = {"tool": "auvcli", "pid": os.getpid(), "token": token}
    (folder / TMP_RECORD).write_text(json.dumps(rec) + "\n", encoding="utf-8")


def _owned_stale_tmp(p: Path, pid: int, token: str) -> bool:
    """Whether ``p`` is a temporary folder made by a dead auvcli process (its record says so)."""
    try:
        if p.is_symlink() or not p.is_dir():
            return False
        rec_path = p / TMP_RECORD
        if rec_path.is_symlink() or not rec_path.is_file():
            return False
        rec = json.loads(rec_path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return (isinstance(rec, dict) and rec.get("tool") == "auvcli" and rec.get("pid") == pid
            and rec.get("token") == token and not _pid_alive(pid))


def _remove_stale_siblings(target: Path) -> None:
    """Delete temporary folders of ``target`` left by dead auvcli processes (kill -9).

    Only folders whose ownership record (:data:`TMP_RECORD`) matches their name's pid and
    token are removed; a user's folder that merely looks like one is left alone.
    """
    prefix = _tmp_prefix(target)
    try:
        siblings = list(target.parent.glob(f"{glob.escape(prefix)}.tmp-*-*"))
    except OSError:
        return
    for p in siblings:
        parts = p.name[len(prefix) + 1:].split("-")  # "tmp-<pid>-<token>"
        if len(parts) != 3 or parts[0] != "tmp" or not parts[1].isdigit():
            continue
        if _owned_stale_tmp(p, int(parts[1]), parts[2]):
            _rm(p)


#: Why a folder cannot be created that is the request's fault (a usage error, exit 2); any other
#: failure (read-only file system, full disk, no permission) is the environment's (exit 1).
_USAGE_ERRNOS = frozenset({errno.ENOTDIR, errno.ENAMETOOLONG, errno.ELOOP, errno.EINVAL})


def _mkdirs(path: Path, option: str | None = None) -> list[Path]:
    """Create ``path`` and missing parents; return the folders created (deepest last).

    A failure removes the folders this call created and raises :class:`UsageError` for a bad
    path (:data:`_USAGE_ERRNOS`), else :class:`OutputError`; ``option`` prefixes the message.
    """
    created: list[Path] = []
    missing = []
    p = path
    while not p.exists():
        missing.append(p)
        if p.parent == p:
            break
        p = p.parent
    for d in reversed(missing):
        try:
            d.mkdir()
        except FileExistsError:
            continue
        except OSError as exc:
            _rmdirs(created)
            err = UsageError if exc.errno in _USAGE_ERRNOS else OutputError
            where = f"{option}: " if option else ""
            raise err(f"{where}cannot create output folder {_shown(d)}: {exc.strerror or exc}") from None
        created.append(d)
    return created


def _rmdirs(created: list[Path]) -> None:
    """Remove folders made by :func:`_mkdirs` if they are still empty."""
    for d in reversed(created):
        try:
            d.rmdir()
        except OSError:
            break


# --------------------------------------------------------------------------------------
# single files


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


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; return the path."""
    with atomic_file(path, "wb") as fh:
        fh.write(data)
    return Path(path)


def _inside(path: str, root: str) -> bool:
    return path == root or path.startswith(root.rstrip(os.sep) + os.sep)


def _check_file_set(root: Path, rels: Sequence[str], force: bool, option: str) -> None:
    """The checks of :func:`write_file_set`, before anything is written (:class:`UsageError` naming the path)."""
    _check_name(root, option)
    try:
        st = os.lstat(root)
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise UsageError(f"{option}: cannot inspect {_shown(root)}: {exc.strerror or exc}") from None
    if st is not None and not root.is_dir():
        if stat.S_ISLNK(st.st_mode):
            raise UsageError(f"{option}: {_shown(root)} is a symbolic link to {os.readlink(root)!r}, which is not "
                             "an existing folder; name a folder")
        raise UsageError(f"{option}: {_shown(root)} is not a folder; name a folder")
    st_root, real_root = st, os.path.realpath(root)
    existing = []
    for rel in rels:
        target = root / rel
        _check_name(target, option)
        folder, missing = root, st_root is None
        for part in Path(rel).parent.parts:
            folder = folder / part
            try:
                st = os.lstat(folder)
            except FileNotFoundError:
                missing = True  # created, with the folders below it
                break
            except OSError as exc:
                raise UsageError(f"{option}: cannot inspect {_shown(folder)}: {exc.strerror or exc}") from None
            if stat.S_ISLNK(st.st_mode) and not (folder.is_dir() and _inside(os.path.realpath(folder), real_root)):
                raise UsageError(f"{option}: {_shown(folder)} is a symbolic link to {os.readlink(folder)!r}, not a "
                                 f"folder inside {_shown(root)}; refusing to write {_shown(target)} there (not even "
                                 "with --force)")
            if not stat.S_ISLNK(st.st_mode) and not stat.S_ISDIR(st.st_mode):
                what = _special_kind(st.st_mode) or "a file"
                raise UsageError(f"{option}: {_shown(folder)} is {what}, not a folder; cannot write {_shown(target)} "
                                 "(move it away, or choose another folder)")
        if not missing:
            check_file_target(target, force=True, option=option)  # what is refused even with --force first
            existing.append(target)
    for target in existing if not force else ():
        check_file_target(target, force=False, option=option)


def write_file_set(
    folder: str | os.PathLike[str], files: Sequence[tuple[str, bytes]], *, force: bool = False, option: str = "output",
) -> list[Path]:
    """Write several files into ``folder`` all or nothing (``auvcli init``).

    Every target is checked first, as :func:`check_file_target` checks a single output file
    (a device, FIFO, socket, folder or input in use is never replaced; an existing file or
    symbolic link only with ``force``, and then the link itself, not what it points to); a
    sub-folder on the way must be a folder inside ``folder`` (a file, or a symbolic link to a
    place outside, is refused even with ``force``). The files are then written into one
    temporary folder inside ``folder`` (``.auvcli-files.tmp-<pid>-<token>``, with the ownership
    record :data:`TMP_RECORD`; a stale one of a dead process is removed) and renamed into place
    with Ctrl-C held back; if a write or a rename fails, the files already placed are taken back
    and the replaced ones restored.

    Parameters
    ----------
    folder : str or PathLike
        The folder to write into (created with its parents when missing).
    files : sequence of (str, bytes)
        Relative path (``/``-separated, may name a sub-folder) and content of each file.
    force : bool
        Replace existing regular files (and symbolic links themselves).
    option : str
        Name of the command or option, for messages.

    Returns
    -------
    list of Path
        The files written, in the order given.

    Raises
    ------
    UsageError
        A target is refused (exit 2); nothing is written.
    OutputError
        Writing failed (full disk, read-only place; exit 1); nothing is changed.
    """
    root = Path(folder)
    rels = [rel for rel, _ in files]
    _check_file_set(root, rels, force, option)
    created = _mkdirs(root, option)
    anchor = root / "auvcli-files"
    _remove_stale_siblings(anchor)
    token = secrets.token_hex(4)
    stage = _tmp_name(anchor, "tmp", token)
    placed: list[Path] = []
    backups: list[tuple[Path, Path]] = []
    made: list[Path] = []
    current, mine = root, None
    try:
        stage.mkdir()
        mine = stage
        _write_tmp_record(stage, token)
        for rel, data in files:
            current = root / rel
            p = stage / rel
            p.parent.mkdir(parents=True, exist_ok=True)
            with open(p, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
        with _sigint_deferred():
            try:
                for rel, _ in files:
                    current = root / rel
                    made += _mkdirs(current.parent)
                    if os.path.lexists(current):
                        old = stage / ".old" / rel
                        old.parent.mkdir(parents=True, exist_ok=True)
                        os.rename(current, old)
                        backups.append((old, current))
                    os.rename(stage / rel, current)
                    placed.append(current)
            except BaseException:
                for p in reversed(placed):
                    with contextlib.suppress(OSError):
                        p.unlink()
                for old, p in reversed(backups):
                    try:
                        os.rename(old, p)
                    except OSError:  # never delete a user's file: the temporary folder keeps it, unowned
                        mine = None
                        with contextlib.suppress(OSError):
                            (stage / TMP_RECORD).unlink()
                _rmdirs(made)
                raise
    except (OSError, UsageError) as exc:
        detail = (exc.strerror or str(exc)) if isinstance(exc, OSError) else str(exc)
        _abandon_set(mine, created)
        where = ("nothing was changed" if mine is not None or not backups else
                 f"the files it replaced are in {str(stage / '.old')!r}")
        raise OutputError(f"{option}: cannot write {_shown(current)}: {detail}; {where}") from None
    except BaseException:
        _abandon_set(mine, created)
        raise
    with _sigint_deferred():
        _rm(stage)
    return [root / rel for rel in rels]


def _abandon_set(stage: Path | None, created: list[Path]) -> None:
    """Remove the temporary folder this run made (``None``: it made none) and the folders created for it."""
    with _sigint_deferred():
        if stage is not None:
            _rm(stage)
        _rmdirs(created)


# --------------------------------------------------------------------------------------
# deterministic serialisation


def _json_default(o: Any) -> Any:
    import numpy as np

    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, complex):
        return {"re": o.real, "im": o.imag}
    if isinstance(o, np.complexfloating):
        return {"re": float(o.real), "im": float(o.imag)}
    if isinstance(o, (Path, os.PathLike)):
        return os.fspath(o)
    if isinstance(o, (set, frozenset)):
        return sorted(o)
    if isinstance(o, (_dt.datetime, _dt.date)):
        return o.isoformat()
    if hasattr(o, "__dataclass_fields__"):
        import dataclasses

        return {f.name: getattr(o, f.name) for f in dataclasses.fields(o)}
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def dumps_json(obj: Any, *, sort_keys: bool = False) -> str:
    """Deterministic JSON text: indent 2, ``allow_nan=False``, newline at the end.

    Key order is the insertion order of the dicts (part of each output's schema, and the
    same for the same inputs); pass ``sort_keys=True`` for maps whose order is arbitrary.
    NumPy scalars and arrays, paths, sets, dataclasses and datetimes are converted.

    Parameters
    ----------
    obj : any
        The value to encode.
    sort_keys : bool
        Sort the keys of every dict.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        On NaN or infinity (JSON has neither); convert them first with :func:`json_safe`
        if ``null`` is what the schema means.
    """
    return json.dumps(obj, indent=2, allow_nan=False, default=_json_default, sort_keys=sort_keys,
                      ensure_ascii=False) + "\n"


def json_safe(obj: Any) -> Any:
    """A copy of ``obj`` with every non-finite float (NaN, +-inf) replaced by ``None``.

    Also turns NumPy arrays and scalars into lists and Python numbers and tuples into lists.
    """
    import numpy as np

    if isinstance(obj, Mapping):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, np.ndarray):
        return json_safe(obj.tolist())
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def csv_text(
    data: Any, *, float_format: str = DEFAULT_FLOAT_FORMAT, index: bool = False, columns: Sequence[str] | None = None,
) -> str:
    """Deterministic CSV text of a table.

    Parameters
    ----------
    data : pandas.DataFrame, mapping of columns, or sequence of row dicts
        The table.
    float_format : str
        printf-style format for float cells (default ``%.12g``); the same numbers always
        give the same bytes. NaN is written as an empty cell.
    index : bool
        Write the DataFrame index as the first column.
    columns : sequence of str, optional
        Column order (default: the table's own).

    Returns
    -------
    str
        ``\\n``-terminated lines, header first.
    """
    import pandas as pd

    df = data if isinstance(data, pd.DataFrame) else pd.DataFrame(data)
    buf = io.StringIO()
    df.to_csv(buf, index=index, columns=columns, float_format=float_format, lineterminator="\n")
    return buf.getvalue()


# --------------------------------------------------------------------------------------
# report folders


def _read_marker(folder: Path) -> dict | None:
    m = folder / MARKER
    try:
        if m.is_symlink() or not m.is_file():
            return None
        data = json.loads(m.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and data.get("tool") == "auvcli" else None


def _file_hashes(folder: Path) -> dict[str, str]:
    """``{relative posix path: sha256}`` of every file under ``folder`` except the marker."""
    out: dict[str, str] = {}
    for dirpath, dirnames, filenames in os.walk(folder):
        dirnames.sort()
        for f in sorted(filenames):
            full = Path(dirpath) / f
            rel = full.relative_to(folder).as_posix()
            if rel in (MARKER, TMP_RECORD) or full.is_symlink():
                continue
            out[rel] = _sha256(full)
    return out


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _survey(folder: Path, written: Mapping[str, Any]) -> tuple[list[str], list[str]]:
    """Files under an earlier output ``folder``: (added by the user, written by auvcli but changed since).

    The user's items are files, symbolic links and empty folders (a folder auvcli never wrote
    into that holds nothing: listed like a file, so that it is kept and named too).
    """
    user, changed = [], []
    held = {d.as_posix() for rel in written for d in Path(rel).parents}
    for dirpath, dirnames, filenames in os.walk(folder):
        dirnames.sort()
        here = Path(dirpath)
        empty = [d for d in dirnames if not (here / d).is_symlink() and _empty_dir(here / d)
                 and (here / d).relative_to(folder).as_posix() not in held]
        entries = sorted(filenames) + sorted(d for d in dirnames if (here / d).is_symlink()) + empty
        for f in entries:
            full = Path(dirpath) / f
            rel = full.relative_to(folder).as_posix()
            if rel == MARKER:
                continue
            if rel not in written or full.is_symlink() or not full.is_file():
                user.append(rel)
            elif _sha256(full) != written[rel]:
                changed.append(rel)
    return user, changed


def _empty_dir(path: Path) -> bool:
    """Whether ``path`` is a folder holding nothing (False when it cannot be read)."""
    try:
        with os.scandir(path) as it:
            return next(it, None) is None
    except OSError:
        return False


def _carry_over(old: Path, new: Path, rels: Sequence[str]) -> list[str]:
    """Move the user's files ``rels`` from the earlier output ``old`` into ``new``; return those not moved.

    An empty folder of the user's whose name the new output already has as a folder is kept as it is.
    """
    left = []
    for rel in rels:
        src, dst = old / rel, new / rel
        try:
            if (dst.is_dir() and not dst.is_symlink() and not src.is_symlink() and src.is_dir()
                    and _empty_dir(src)):
                continue
            if os.path.lexists(dst):
                left.append(rel)
                continue
            dst.parent.mkdir(parents=True, exist_ok=True)
            os.rename(src, dst)
        except OSError:
            left.append(rel)
    return left


def _names(rels: Sequence[str], limit: int = 5, root: Path | None = None) -> str:
    """``a, b/, c and 3 more`` (a folder under ``root`` gets a trailing slash)."""
    def shown_name(rel: str) -> str:
        p = None if root is None else root / rel
        return rel + "/" if p is not None and p.is_dir() and not p.is_symlink() else rel

    shown = ", ".join(shown_name(r) for r in rels[:limit])
    return shown + (f" and {len(rels) - limit} more" if len(rels) > limit else "")


def _command_name(command: Any) -> str | None:
    """The auvcli command of a marker's ``command``, else None.

    ``"follow"``, ``"auvcli reproduce-paper --out x"`` and the Python API's
    ``"auvcli.reproduce_paper (Python API)"`` give ``follow``, ``reproduce-paper``, ``reproduce-paper``.
    """
    if not isinstance(command, str):
        return None
    words = command.split()
    if words and words[0].rsplit("/", 1)[-1] == "auvcli":
        words = words[1:]
    if not words:
        return None
    return words[0].removeprefix("auvcli.").replace("_", "-")


def _count(rels: Sequence[str], root: Path) -> str:
    """``3 file(s)``, ``1 empty folder(s)`` or ``2 file(s) and 1 empty folder(s)`` of ``rels`` under ``root``."""
    n_dirs = sum(1 for r in rels if (root / r).is_dir() and not (root / r).is_symlink())
    parts = [f"{len(rels) - n_dirs} file(s)"] if len(rels) > n_dirs else []
    return " and ".join(parts + ([f"{n_dirs} empty folder(s)"] if n_dirs else []))


def is_auvcli_output(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is a folder written by auvcli (holds a valid :data:`MARKER` file)."""
    p = Path(path)
    return p.is_dir() and not p.is_symlink() and _read_marker(p) is not None


class OutputDir:
    """A report folder that appears complete or not at all.

    Files are written into a temporary sibling folder (``.<name>.tmp-<pid>-<random>`` in the
    same parent). When the ``with`` block finishes without an exception the folder receives
    the marker file :data:`MARKER` and replaces ``path``: an earlier auvcli output there is
    moved aside, the new folder moved in, and the old one deleted (Ctrl-C is held back during
    the two renames). On an exception, Ctrl-C or SIGTERM (inside the block, in the main thread,
    SIGTERM raises :class:`Terminated`, a KeyboardInterrupt; the previous handler is restored
    afterwards) the temporary folder is deleted and ``path``
    is untouched; parent folders created for the output are removed again.

    The target is checked on entry (before any work) and again before the swap:

    * absent, or an empty folder: fine;
    * a folder holding :data:`MARKER` (an earlier auvcli output of the same command): replaced;
      files and empty folders the user added there are moved into the new output (a notice names
      them); an output of another command is refused unless ``force=True``; a file auvcli wrote and
      the user changed, or a user's file with the name of a new output file, is refused
      (:class:`UsageError`) unless ``force=True``;
    * a device, FIFO or socket, or a folder holding the working directory or an input in use
      (:func:`note_input`): always refused, even with ``force``;
    * anything else (a non-empty foreign folder, a file, a symlink): :class:`UsageError`
      (exit status 2) unless ``force=True``, in which case it is replaced (a symlink itself is
      removed, not what it points to).

    A fault of the environment while writing (full disk, read-only place) raises
    :class:`~auvcli.errors.OutputError` (exit 1) naming the output; the temporary folder is
    removed and an earlier output is untouched.

    Parameters
    ----------
    path : str or PathLike
        The final folder, e.g. ``reports/paper``.
    force : bool
        Replace a target that auvcli did not make (the command's ``--force``).
    command : str, optional
        Command name or line, recorded in the marker. An earlier output of another command
        (its marker names another one) is replaced only with ``force``.
    option : str
        Name of the command-line option that chose ``path``, used in error messages.

    Attributes
    ----------
    path : Path
        The final folder.
    tmp : Path or None
        The folder being written while inside the ``with`` block.

    Examples
    --------
    >>> with OutputDir("reports/paper", command="reproduce-paper") as od:  # doctest: +SKIP
    ...     od.write_json("checks.json", [{"id": "eq10.A", "status": "pass"}])
    ...     od.write_csv("eq10.csv", df)
    """

    def __init__(
        self, path: str | os.PathLike[str], force: bool = False, *, command: str | None = None, option: str = "--out",
    ) -> None:
        self.path = _physical(Path(path))
        self.force = bool(force)
        self.command = command
        self.option = option
        self.tmp: Path | None = None
        self._created_parents: list[Path] = []
        self._run: dict[str, Any] | None = None
        self._old_sigterm: tuple[Any] | None = None

    # -- checks ------------------------------------------------------------------------
    def _check_target(self, new_files: set[str] | None = None) -> list[str]:
        """Apply the ownership rules to the target; return the user's files to carry over.

        ``new_files`` (the relative paths of the new output) is given at the final check, to
        detect a user's file that a new output file would replace.
        """
        p, opt = self.path, self.option
        try:
            st = os.lstat(p)
        except FileNotFoundError:
            return []
        except OSError as exc:
            raise UsageError(f"{opt}: cannot inspect {_shown(p)}: {exc.strerror or exc}") from None
        if stat.S_ISLNK(st.st_mode):
            if not self.force:
                raise UsageError(f"{opt}: {_shown(p)} is a symbolic link; refusing to replace it "
                                 f"(use --force to replace the link)")
            return []
        special = _special_kind(st.st_mode)
        if special:
            raise UsageError(f"{opt}: {_shown(p)} is {special}; auvcli writes only regular files and folders and "
                             "never replaces devices, FIFOs or sockets (not even with --force); choose a folder name")
        reason = _protected_reason(p)
        if reason:
            raise UsageError(f"{opt}: {_shown(p)} holds {reason}; refusing to replace it (even with --force); "
                             "choose another output folder")
        if not stat.S_ISDIR(st.st_mode):
            if not self.force:
                raise UsageError(f"{opt}: {_shown(p)} exists and is not a folder; refusing to replace it "
                                 f"(use --force, or choose another path)")
            return []
        marker = _read_marker(p)
        if marker is None:
            try:
                empty = next(p.iterdir(), None) is None
            except OSError as exc:
                raise UsageError(f"{opt}: cannot read folder {_shown(p)}: {exc.strerror or exc}") from None
            if not empty and not self.force:
                raise UsageError(f"{opt}: folder {_shown(p)} is not empty and was not written by auvcli "
                                 f"(no {MARKER}); refusing to overwrite it (use --force, or choose another path)")
            return []
        made_by, making = _command_name(marker.get("command")), _command_name(self.command)
        if made_by and making and made_by != making and not self.force:
            raise UsageError(f"{opt}: folder {_shown(p)} holds the output of `auvcli {made_by}`; refusing to replace "
                             f"it with the output of `auvcli {making}` (use --force, or choose another folder)")
        written = marker.get("files")
        if not isinstance(written, dict):
            if not self.force:
                raise UsageError(f"{opt}: folder {_shown(p)} was written by an older auvcli that did not list its "
                                 "files, so files you added cannot be told apart; refusing to replace it "
                                 "(use --force, or choose another path)")
            return []
        try:
            user, changed = _survey(p, written)
        except OSError as exc:
            raise UsageError(f"{opt}: cannot read folder {_shown(p)}: {exc.strerror or exc}") from None
        if changed and not self.force:
            raise UsageError(f"{opt}: in {_shown(p)} you changed {len(changed)} file(s) auvcli wrote: "
                             f"{_names(changed)}; refusing to replace them (use --force, or save them elsewhere)")
        clash = sorted(set(user) & new_files) if new_files is not None else []
        if clash and not self.force:
            raise UsageError(f"{opt}: in {_shown(p)} file(s) you added have the names of new output files: "
                             f"{_names(clash)}; refusing to overwrite them (move them, or use --force)")
        return [u for u in user if u not in clash]

    def precheck(self) -> None:
        """Apply the checks of entering the block now, before any work (nothing is created).

        Raises
        ------
        UsageError
            When the target is refused (see the class docstring).
        """
        if self.path.name in ("", ".", ".."):
            raise UsageError(f"{self.option}: {str(self.path)!r} is not allowed as an output folder; name a folder")
        _check_name(self.path, self.option)
        self._check_target()

    # -- context manager ---------------------------------------------------------------
    def __enter__(self) -> OutputDir:
        self.precheck()
        self._created_parents = _mkdirs(self.path.parent)
        _remove_stale_siblings(self.path)
        token = secrets.token_hex(4)
        tmp = _tmp_name(self.path, "tmp", token)
        try:
            tmp.mkdir()
            _write_tmp_record(tmp, token)
        except OSError as exc:
            if tmp.is_dir() and not tmp.is_symlink():
                _rm(tmp)
            _rmdirs(self._created_parents)
            err = UsageError if exc.errno == errno.ENAMETOOLONG else OutputError
            raise err(f"{self.option}: cannot create a folder beside {_shown(self.path)}: "
                      f"{exc.strerror or exc}") from None
        self.tmp = tmp
        self._install_sigterm()
        return self

    def _install_sigterm(self) -> None:
        """While the block runs (main thread only): SIGTERM raises :class:`Terminated`, like Ctrl-C."""
        self._old_sigterm = None
        if not hasattr(signal, "SIGTERM") or threading.current_thread() is not threading.main_thread():
            return
        try:
            self._old_sigterm = (signal.signal(signal.SIGTERM, _raise_terminated),)
        except (ValueError, OSError):  # pragma: no cover - signals unavailable
            self._old_sigterm = None

    def _restore_sigterm(self) -> None:
        old, self._old_sigterm = getattr(self, "_old_sigterm", None), None
        if old is not None:
            try:
                signal.signal(signal.SIGTERM, old[0])
            except (ValueError, OSError):  # pragma: no cover
                pass

    def __exit__(self, exc_type, exc, tb) -> bool:
        try:
            return self._finish(exc_type, exc)
        finally:
            self._restore_sigterm()

    def _fault(self, tmp: Path, exc: BaseException) -> OutputError:
        """One line naming the output for an environmental fault while writing into ``tmp``."""
        if isinstance(exc, OSError):
            detail = exc.strerror or str(exc)
            name = exc.filename
            if name is not None:
                with contextlib.suppress(ValueError, TypeError):
                    detail += f" (writing {Path(os.fsdecode(name)).relative_to(tmp).as_posix()})"
        else:
            detail = str(exc).replace(str(tmp), str(self.path))
        return OutputError(f"{self.option}: cannot write {_shown(self.path)}: {detail}; nothing was written"
                           + (" and the earlier output is unchanged" if self.path.exists() else ""))

    def _finish(self, exc_type, exc=None) -> bool:
        tmp = self.tmp
        self.tmp = None
        if tmp is None:
            return False
        if exc_type is not None:
            self._abandon(tmp)
            if isinstance(exc, (OSError, OutputError)) and not isinstance(exc, (BrokenPipeError,)):
                raise self._fault(tmp, exc) from None
            return False
        try:
            with contextlib.suppress(FileNotFoundError):
                (tmp / TMP_RECORD).unlink()
            files = self._write_marker(tmp)
            carry = self._check_target(set(files))
            self._swap_in(tmp, carry)
        except (OSError, OutputError) as err:
            self._abandon(tmp)
            raise OutputError(f"{self.option}: cannot put the output in place at {_shown(self.path)}: "
                              f"{getattr(err, 'strerror', None) or err}; the earlier output is unchanged") from None
        except BaseException:
            self._abandon(tmp)
            raise
        return False

    def _abandon(self, tmp: Path) -> None:
        with _sigint_deferred():  # a second Ctrl-C / SIGTERM must not leave half a temp folder
            _rm(tmp)
            _rmdirs(self._created_parents)

    def _write_marker(self, tmp: Path) -> dict[str, str]:
        from auvcli import __version__

        files = _file_hashes(tmp)
        meta = {
            "tool": "auvcli",
            "version": __version__,
            "command": self.command,
            "created": _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat(),
        }
        if self._run is not None:
            meta["run"] = self._run
        meta["files"] = files
        write_text_atomic(tmp / MARKER, dumps_json(json_safe(meta)))
        return files

    def _swap_in(self, tmp: Path, carry: Sequence[str] = ()) -> None:
        target = self.path
        old: Path | None = None
        left: list[str] = []
        try:
            with _sigint_deferred():
                if not target.exists() and not target.is_symlink():
                    os.rename(tmp, target)
                    return
                if target.is_symlink() or not target.is_dir():
                    target.unlink()  # only reached with force (checked above)
                    os.rename(tmp, target)
                    return
                old = _tmp_name(target, "old")
                os.rename(target, old)
                try:
                    os.rename(tmp, target)
                except BaseException:
                    os.rename(old, target)  # put the earlier output back
                    old = None
                    raise
                left = _carry_over(old, target, carry)
        finally:
            if old is not None:
                if left:  # never delete a user's file: keep the old folder and say where
                    self.notice(f"could not move {_count(left, old)} you added into the new output; they are in "
                                f"{_shown(old)}: {_names(left, root=old)}")
                else:
                    _rm(old)
        if carry:
            moved = [c for c in carry if c not in left]
            if moved:
                self.notice(f"kept {_count(moved, target)} you added to {_shown(target)}: {_names(moved, root=target)}")

    def notice(self, message: str) -> None:
        """Tell the user something (one line on stderr); the output is not affected.

        Parameters
        ----------
        message : str
            The text, without the ``auvcli:`` prefix.
        """
        with contextlib.suppress(OSError, ValueError, AttributeError):
            sys.stderr.write(f"auvcli: {message}\n")
            sys.stderr.flush()

    # -- writing -----------------------------------------------------------------------
    def write_provenance(
        self, config: Any, *, seed: int | None = None, command: str | Sequence[str] | None = None,
        extra: Mapping[str, Any] | None = None, relpath: str | os.PathLike[str] = "provenance.json",
    ) -> dict[str, Any]:
        """Record what produced this output, keeping ``provenance.json`` byte-identical.

        Writes the deterministic record (:func:`auvcli.provenance.deterministic_provenance`:
        resolved config with file hashes, package versions, git revision + dirty flag, seed,
        ``extra``) to ``relpath``, and puts the volatile part
        (:func:`auvcli.provenance.volatile_provenance`: date, hostname, platform, command
        line) under ``"run"`` in the marker file :data:`MARKER`, which is allowed to change
        between runs.

        Parameters
        ----------
        config : auvcli.config.scenario.Config or None
            The loaded config.
        seed : int, optional
            Random seed of the run.
        command : str or sequence of str, optional
            The command line for the marker (default: this process's ``sys.argv``).
        extra : mapping, optional
            Further deterministic facts (e.g. ``{"speeds_mps": [...], "backend": "numba"}``).
        relpath : str or PathLike
            File name inside the folder (default ``provenance.json``).

        Returns
        -------
        dict
            The deterministic record as written (for an ``index.html`` provenance section).
        """
        from auvcli.provenance import deterministic_provenance, volatile_provenance

        rec = json_safe(deterministic_provenance(config, seed, extra=None if extra is None else dict(extra)))
        self.write_json(relpath, rec)
        self._run = volatile_provenance(command)
        return rec

    def _require_open(self) -> Path:
        if self.tmp is None:
            raise RuntimeError("OutputDir: write only inside the 'with' block")
        return self.tmp

    def file(self, relpath: str | os.PathLike[str]) -> Path:
        """Path of ``relpath`` inside the folder being built (sub-folders are created).

        Use it for writers that need a file name (e.g. an MCAP writer); the file may be
        written non-atomically, since the whole folder is swapped in at the end.
        """
        root = self._require_open()
        rel = Path(relpath)
        if rel.is_absolute() or ".." in rel.parts or not rel.parts:
            raise ValueError(f"OutputDir: {str(relpath)!r} must be a relative path inside the folder")
        p = root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        return p

    def write_text(self, relpath: str | os.PathLike[str], text: str) -> Path:
        """Write ``text`` (UTF-8, ``\\n`` newlines) to ``relpath``; return the temporary path."""
        p = self.file(relpath)
        with p.open("w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
        return p

    def write_bytes(self, relpath: str | os.PathLike[str], data: bytes) -> Path:
        """Write ``data`` to ``relpath``; return the temporary path."""
        p = self.file(relpath)
        p.write_bytes(data)
        return p

    def write_json(self, relpath: str | os.PathLike[str], obj: Any, *, sort_keys: bool = False) -> Path:
        """Write ``obj`` as deterministic JSON (see :func:`dumps_json`); return the temporary path."""
        return self.write_text(relpath, dumps_json(obj, sort_keys=sort_keys))

    def write_csv(
        self, relpath: str | os.PathLike[str], data: Any, *, float_format: str = DEFAULT_FLOAT_FORMAT,
        index: bool = False, columns: Sequence[str] | None = None,
    ) -> Path:
        """Write a table as deterministic CSV (see :func:`csv_text`); return the temporary path."""
        return self.write_text(relpath, csv_text(data, float_format=float_format, index=index, columns=columns))

    def save_figure(self, relpath: str | os.PathLike[str], fig: Any, **savefig_kwargs: Any) -> Path:
        """Save a matplotlib figure without volatile metadata (no date, no version string).

        Extra keyword arguments go to ``fig.savefig`` (e.g. ``dpi=120``).
        """
        p = self.file(relpath)
        fmt = savefig_kwargs.pop("format", None) or p.suffix.lstrip(".").lower() or "png"
        metadata = {"png": {"Software": None}, "svg": {"Date": None, "Creator": None},
                    "pdf": {"CreationDate": None, "Producer": None, "Creator": None}}.get(fmt)
        if metadata is not None and "metadata" not in savefig_kwargs:
            savefig_kwargs["metadata"] = metadata
        fig.savefig(p, format=fmt, **savefig_kwargs)
        return p
