"""The marker of an auvcli output folder and the ownership checks of a folder target.

What a folder holds (the marker :data:`MARKER`, the files auvcli wrote and those the user added)
decides whether an output may replace it (:func:`check_folder_target`).
"""

from __future__ import annotations

import hashlib
import json
import os
import stat
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from auvcli.errors import UsageError
from auvcli.output.paths import _protected_reason, _shown, _special_kind
from auvcli.output.temporaries import TMP_RECORD

#: Name of the marker file that identifies a folder written by auvcli.
MARKER = ".auvcli-output.json"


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


def check_folder_target(
    path: Path, *, force: bool, command: str | None, option: str, new_files: set[str] | None = None,
) -> list[str]:
    """Apply the ownership rules to the folder target ``path``; return the user's files to carry over.

    The rules are those of :class:`~auvcli.output.folder.OutputDir` (see its docstring).

    Parameters
    ----------
    path : Path
        The final folder (as :class:`~auvcli.output.folder.OutputDir` resolved it).
    force : bool
        Replace a target that auvcli did not make.
    command : str or None
        The command writing the new output (compared with the marker's).
    option : str
        Name of the option that chose ``path``, for messages.
    new_files : set of str, optional
        The relative paths of the new output, given at the final check to detect a user's
        file that a new output file would replace.

    Returns
    -------
    list of str
        The user's files and empty folders to move into the new output.

    Raises
    ------
    UsageError
        When the target is refused.
    """
    p, opt = path, option
    try:
        st = os.lstat(p)
    except FileNotFoundError:
        return []
    except OSError as exc:
        raise UsageError(f"{opt}: cannot inspect {_shown(p)}: {exc.strerror or exc}") from None
    if stat.S_ISLNK(st.st_mode):
        if not force:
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
        if not force:
            raise UsageError(f"{opt}: {_shown(p)} exists and is not a folder; refusing to replace it "
                             f"(use --force, or choose another path)")
        return []
    marker = _read_marker(p)
    if marker is None:
        try:
            empty = next(p.iterdir(), None) is None
        except OSError as exc:
            raise UsageError(f"{opt}: cannot read folder {_shown(p)}: {exc.strerror or exc}") from None
        if not empty and not force:
            raise UsageError(f"{opt}: folder {_shown(p)} is not empty and was not written by auvcli "
                             f"(no {MARKER}); refusing to overwrite it (use --force, or choose another path)")
        return []
    made_by, making = _command_name(marker.get("command")), _command_name(command)
    if made_by and making and made_by != making and not force:
        raise UsageError(f"{opt}: folder {_shown(p)} holds the output of `auvcli {made_by}`; refusing to replace "
                         f"it with the output of `auvcli {making}` (use --force, or choose another folder)")
    written = marker.get("files")
    if not isinstance(written, dict):
        if not force:
            raise UsageError(f"{opt}: folder {_shown(p)} was written by an older auvcli that did not list its "
                             "files, so files you added cannot be told apart; refusing to replace it "
                             "(use --force, or choose another path)")
        return []
    try:
        user, changed = _survey(p, written)
    except OSError as exc:
        raise UsageError(f"{opt}: cannot read folder {_shown(p)}: {exc.strerror or exc}") from None
    if changed and not force:
        raise UsageError(f"{opt}: in {_shown(p)} you changed {len(changed)} file(s) auvcli wrote: "
                         f"{_names(changed)}; refusing to replace them (use --force, or save them elsewhere)")
    clash = sorted(set(user) & new_files) if new_files is not None else []
    if clash and not force:
        raise UsageError(f"{opt}: in {_shown(p)} file(s) you added have the names of new output files: "
                         f"{_names(clash)}; refusing to overwrite them (move them, or use --force)")
    return [u for u in user if u not in clash]
