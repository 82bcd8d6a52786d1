"""Temporary siblings of an output: their names, their ownership record, stale ones of dead processes,
and the folders created (and removed again) for an output.
"""

from __future__ import annotations

import errno
import glob
import hashlib
import json
import os
import secrets
import shutil
from pathlib import Path

from auvcli.errors import OutputError, UsageError
from auvcli.output.paths import _name_bytes, _shown

#: Ownership record inside every temporary folder auvcli creates (pid and token of its name).
TMP_RECORD = ".auvcli-tmp.json"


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
