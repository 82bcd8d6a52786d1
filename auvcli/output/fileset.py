"""Several files written into a folder all or nothing (:func:`write_file_set`, ``auvcli init``)."""

from __future__ import annotations

import contextlib
import os
import secrets
import stat
from collections.abc import Sequence
from pathlib import Path

from auvcli.errors import OutputError, UsageError
from auvcli.output.paths import _check_name, _inside, _shown, _special_kind, check_file_target
from auvcli.output.signals import _sigint_deferred
from auvcli.output.temporaries import (
    TMP_RECORD,
    _mkdirs,
    _remove_stale_siblings,
    _rm,
    _rmdirs,
    _tmp_name,
    _write_tmp_record,
)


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
