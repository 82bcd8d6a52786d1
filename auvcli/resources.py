"""Where the shipped configuration files live, and how every input file is found and shown.

In a source checkout they are the repository's ``configs/`` folder; in an installed wheel
the same files are packaged as ``auvcli/configs`` (see ``pyproject.toml``).

Every file a command reads (the config, the vehicle file it names, the mission) is found by
:func:`find_file` and shown by :func:`display_path` (on stderr, on the report pages, in
provenance and in the logs).
"""

from __future__ import annotations

import os
from pathlib import Path


def configs_dir() -> Path:
    """The folder holding ``paper.toml``, ``vehicles/`` and the other shipped configs."""
    pkg = Path(__file__).resolve().parent
    for cand in (pkg / "configs", pkg.parent / "configs"):
        if (cand / "vehicles").is_dir():
            return cand
    return pkg / "configs"


def default_config_path() -> Path:
    """The paper-reproduction config, ``configs/paper.toml``."""
    return configs_dir() / "paper.toml"


def find_file(name: str | os.PathLike[str], base: str | os.PathLike[str],
              shipped: str | os.PathLike[str] | None = None, kind: str = "file") -> tuple[Path | None, list[Path]]:
    """The one rule for finding an input file: ``base / name``, else ``shipped / name``.

    The first candidate that exists (a broken symbolic link, a FIFO or a folder included) is
    the one: when it is not a ``kind`` none is found, and the caller refuses it; the next folder
    is never tried behind the user's back.

    An absolute ``name`` is taken as it is. ``base`` is the folder the name is relative to
    (the working folder for a command-line option, the config file's folder for a path inside
    a config); ``shipped`` (usually :func:`configs_dir`) is the second folder tried.

    Parameters
    ----------
    name : path
        The file (or folder) as written.
    base : path
        Folder a relative ``name`` is relative to.
    shipped : path, optional
        Second folder tried for a relative ``name`` not found under ``base``.
    kind : {"file", "folder"}
        What the path must be.

    Returns
    -------
    tuple of (Path or None, list of Path)
        The first candidate that exists when it is a ``kind`` (``None`` when it is not, or
        none exists) and every candidate tried.
    """
    p = Path(name).expanduser()
    cands = [p] if p.is_absolute() else [Path(base) / p] + ([Path(shipped) / p] if shipped is not None else [])
    check = Path.is_file if kind == "file" else Path.is_dir
    for i, c in enumerate(cands):
        if os.path.lexists(c):  # the first that exists is the one: never skipped when it is unusable
            return (c if check(c) else None), cands[:i + 1]
    return None, cands


def display_path(path: str | os.PathLike[str] | None) -> str:
    """A path as shown and recorded: ``configs/...`` for a shipped file (its place in the
    repository; the same on every installation, also when the package is installed inside
    the working folder, e.g. in ``.venv/``), else relative to the working folder when inside
    it, else absolute (``-`` for ``None``).

    The folders on the way are resolved, the last name is not: a symbolic link named by the
    user is shown by its own name, not by its target's.

    Parameters
    ----------
    path : path or None
        A file path.
    """
    if path is None:
        return "-"
    p = Path(os.path.abspath(path))
    try:
        p = p.parent.resolve() / p.name if p.name else p.resolve()
        roots = ((configs_dir().resolve(), "configs/"), (Path.cwd().resolve(), ""))
    except (OSError, RuntimeError):
        return os.fspath(p)
    for root, prefix in roots:
        if p.is_relative_to(root):
            rel = p.relative_to(root).as_posix()
            return prefix + rel if rel != "." else (prefix.rstrip("/") or ".")
    return os.fspath(p)
