"""Which paths auvcli may write: name lengths, file kinds, inputs in use, single-file targets.

The ownership rules are summarised in :mod:`auvcli.output`.
"""

from __future__ import annotations

import contextlib
import os
import stat
from pathlib import Path

from auvcli.errors import UsageError
from auvcli.resources import display_path


def _shown(path: str | os.PathLike[str]) -> str:
    """A path as a message shows it: quoted, as :func:`auvcli.resources.display_path` shows it."""
    return repr(display_path(path))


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
        import tempfile  # here: reading a config (every command) loads this module, few probe a folder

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
            return f"{what} {_shown(item)}" if q != real else f"{what} {_shown(item)} itself"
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


def _inside(path: str, root: str) -> bool:
    return path == root or path.startswith(root.rstrip(os.sep) + os.sep)
