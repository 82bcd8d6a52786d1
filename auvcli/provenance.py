"""Provenance records: what produced an output (config, software, revision, seed).

A record has two parts:

``deterministic``
    The resolved config (the scenario's parsed TOML, every section with its defaults
    applied, the config and vehicle files with their SHA-256), the package versions, the git
    revision of the auvcli checkout (+ dirty flag; both ``None`` outside a checkout) and the
    seed. Identical for identical inputs on the same installation and checkout state, so it
    is what ``provenance.json`` holds and what ``--json`` outputs embed: two runs with the
    same inputs give byte-identical files.
``volatile``
    Date, hostname, platform and the command line. It changes from run to run, so it never
    goes into ``provenance.json``: :meth:`auvcli.output.folder.OutputDir.write_provenance` puts it
    into the folder's marker file (``.auvcli-output.json``), the one file allowed to change.

Use::

    with OutputDir(out, command="montecarlo") as od:
        rec = od.write_provenance(cfg, seed=1, extra={"backend": "numba"})  # provenance.json
        ...                                                  # rec: the deterministic record
    result["provenance"] = deterministic_provenance(cfg, seed=1)   # for --json

:func:`provenance` (both parts in one dict) remains for callers that show everything at once
(e.g. a terminal); do not write it into files that must be byte-identical.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import functools
import hashlib
import math
import os
import platform
import socket
import subprocess
import sys
from collections.abc import Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

__all__ = [
    "PACKAGES",
    "provenance",
    "deterministic_provenance",
    "volatile_provenance",
    "package_versions",
    "git_revision",
    "git_text",
    "NOT_A_CHECKOUT",
    "file_sha256",
    "resolved_config",
]

#: Distributions whose versions are recorded (besides Python itself).
PACKAGES: tuple[str, ...] = (
    "auvcli", "numpy", "scipy", "control", "pandas", "matplotlib", "mcap", "numba", "typer",
)


def file_sha256(path: str | os.PathLike[str] | None) -> str | None:
    """SHA-256 hex digest of a file's bytes, or ``None`` when it cannot be read."""
    if path is None:
        return None
    h = hashlib.sha256()
    try:
        with open(path, "rb") as fh:
            for chunk in iter(lambda: fh.read(1 << 16), b""):
                h.update(chunk)
    except OSError:
        return None
    return h.hexdigest()


def _version(name: str) -> str | None:
    """Installed version of distribution ``name`` (``None`` when not installed).

    An imported module's ``__version__`` (the same string as its distribution's metadata, tested:
    reading the metadata searches ``sys.path``, a few ms a package), else the metadata.
    """
    v = getattr(sys.modules.get(name), "__version__", None) if name != "auvcli" else None
    if isinstance(v, str):
        return v
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        if name == "auvcli":
            from auvcli import __version__

            return __version__
        return None


@functools.lru_cache(maxsize=1)
def _versions() -> tuple[tuple[str, str | None], ...]:
    return (("python", platform.python_version()), *((name, _version(name)) for name in PACKAGES))


def package_versions() -> dict[str, str | None]:
    """Versions of Python and of :data:`PACKAGES` (``None`` for a package not installed)."""
    return dict(_versions())


def _git(args: Sequence[str], cwd: Path) -> str | None:
    env = {k: v for k, v in os.environ.items() if k not in ("GIT_DIR", "GIT_WORK_TREE")}
    # Only ``cwd`` itself may be the work tree: git does not look for a repository above it.
    env.update(GIT_OPTIONAL_LOCKS="0", LC_ALL="C", GIT_CEILING_DIRECTORIES=os.fspath(cwd.parent))
    try:
        res = subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True, timeout=5, env=env)
    except (OSError, subprocess.SubprocessError, ValueError):
        return None
    return res.stdout.strip() if res.returncode == 0 else None


@functools.lru_cache(maxsize=1)
def _git_info() -> tuple[str | None, bool | None]:
    root = Path(__file__).resolve().parent.parent
    # Only a source checkout of auvcli counts (not an installed copy that happens to sit
    # inside some other repository): ``root`` must hold the repository (``.git``), and git
    # is kept from looking above it. One process gives the commit and the changed tracked files.
    if not (root / ".git").exists():
        return None, None
    status = _git(["status", "--porcelain=v2", "--branch", "--untracked-files=no"], root)
    if status is None:
        return None, None
    lines = status.splitlines()
    rev = next((ln.split()[2] for ln in lines if ln.startswith("# branch.oid ")), None)
    if rev is None or rev == "(initial)":
        return None, None
    return rev, any(not ln.startswith("#") for ln in lines)


def git_revision() -> dict[str, Any]:
    """Git revision of the auvcli source checkout.

    Returns
    -------
    dict
        ``{"revision": "<40 hex>" | None, "dirty": bool | None}``; both ``None`` when the
        package is not running from a git checkout or git is unavailable. Never raises.
    """
    try:
        rev, dirty = _git_info()
    except Exception:  # noqa: BLE001 - provenance must never fail a command
        rev, dirty = None, None
    return {"revision": rev, "dirty": dirty}


#: The words for "no revision" everywhere (pages, terminal): never "None".
NOT_A_CHECKOUT = "not a git checkout"


def git_text(git: dict[str, Any] | None) -> str:
    """The git part of a provenance record as words: ``<revision>[ (uncommitted changes)]`` or
    :data:`NOT_A_CHECKOUT`.

    Parameters
    ----------
    git : dict or None
        ``{"revision", "dirty"}`` as from :func:`git_revision`.
    """
    git = git or {}
    rev = git.get("revision")
    if not rev:
        return NOT_A_CHECKOUT
    return str(rev) + (" (uncommitted changes)" if git.get("dirty") else "")


def _plain(o: Any) -> Any:
    """Convert a section value into JSON-ready plain data (dicts, lists, str, numbers)."""
    if dataclasses.is_dataclass(o) and not isinstance(o, type):
        return {f.name: _plain(getattr(o, f.name)) for f in dataclasses.fields(o)}
    if isinstance(o, dict):
        return {str(k): _plain(v) for k, v in o.items()}
    if isinstance(o, (list, tuple, set, frozenset)):
        seq = sorted(o, key=repr) if isinstance(o, (set, frozenset)) else o
        return [_plain(v) for v in seq]
    if isinstance(o, (Path, os.PathLike)):
        return os.fspath(o)
    if isinstance(o, (_dt.datetime, _dt.date, _dt.time)):
        return o.isoformat()
    try:
        import numpy as np

        if isinstance(o, np.ndarray):
            return _plain(o.tolist())
        if isinstance(o, np.bool_):
            return bool(o)
        if isinstance(o, np.generic):
            o = o.item()
    except ImportError:  # pragma: no cover
        pass
    if isinstance(o, complex):
        return {"re": _plain(o.real), "im": _plain(o.imag)}
    if isinstance(o, float) and not math.isfinite(o):
        return None
    if o is None or isinstance(o, (bool, int, float, str)):
        return o
    return repr(o)


def _shown(path: Any) -> str | None:
    """A path as recorded (:func:`auvcli.resources.display_path`; ``None`` stays ``None``)."""
    from auvcli.resources import display_path

    return None if path is None else display_path(path)


def resolved_config(config: Any) -> dict[str, Any]:
    """The config part of a provenance record.

    Parameters
    ----------
    config : auvcli.config.scenario.Config
        A loaded config.

    Returns
    -------
    dict
        ``file`` (path of the scenario, relative to the working folder where it lies inside it,
        else ``configs/...`` for a shipped file, else absolute), ``origin`` (how it was chosen:
        ``--config``, ``auvcli.toml`` found in the working folder, or ``shipped``),
        ``sha256`` (of its bytes), ``vehicle``
        (``file``, ``sha256``, ``water_density_kg_m3``, ``model``: the registered vehicle model,
        ``title``: its file's ``[source] name``),
        ``scenario`` (the parsed TOML as written) and ``sections`` (every section reader's result, defaults applied).
    """
    path = getattr(config, "path", None)
    vehicle = getattr(config, "vehicle", None)
    vfile = getattr(vehicle, "file", None)
    sections = getattr(config, "sections", {}) or {}
    return {
        "file": _shown(path),
        "origin": getattr(config, "origin", None),
        "sha256": file_sha256(path),
        "vehicle": {
            "file": _shown(vfile),
            "sha256": file_sha256(vfile),
            "water_density_kg_m3": _plain(getattr(vehicle, "water_density", None)),
            "model": getattr(vehicle, "model", None),
            "title": getattr(vehicle, "title", None),
        },
        "scenario": _plain(getattr(config, "raw", {})),
        "sections": {name: _plain(sections[name]) for name in sorted(sections)},
    }


def deterministic_provenance(
    config: Any, seed: int | None = None, *, extra: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The part of the provenance that is the same for the same inputs.

    Parameters
    ----------
    config : auvcli.config.scenario.Config or None
        The loaded config (``None`` when the command used none).
    seed : int, optional
        Random seed of the run.
    extra : dict, optional
        Further deterministic facts about the run (e.g. the speed grid, the backend); stored
        under ``"extra"`` as plain JSON data. Nothing volatile (dates, hosts) belongs here.

    Returns
    -------
    dict
        ``{"config": ..., "versions": ..., "git": {"revision", "dirty"}, "seed": ...}``, plus
        ``"extra"`` when given (JSON-ready, key order fixed). The git revision is stable for a
        given checkout state (``dirty`` is whether tracked files differ from that revision).
    """
    rec: dict[str, Any] = {
        "config": None if config is None else resolved_config(config),
        "versions": package_versions(),
        "git": git_revision(),
        "seed": None if seed is None else int(seed),
    }
    if extra is not None:
        rec["extra"] = _plain(extra)
    return rec


def _platform_text() -> str:
    """:func:`platform.platform` without its ``uname -p`` process on Linux.

    On Linux that string is ``<system>-<release>-<machine>-with-<libc><version>``: the processor
    field, which GNU ``uname -p`` prints as ``unknown`` or as the machine, is dropped either way.
    """
    u, join = os.uname(), getattr(platform, "_platform", None)  # the joining and cleaning of platform()
    if u.sysname != "Linux" or join is None:
        return platform.platform()
    lib, version = platform.libc_ver()
    return join(u.sysname, u.release, u.machine, "", "with", lib + version)


def volatile_provenance(command: str | Sequence[str] | None = None) -> dict[str, Any]:
    """The part that changes from run to run: date, host, platform, command line.

    Parameters
    ----------
    command : str or sequence of str, optional
        The command line; default ``["auvcli", *sys.argv[1:]]``.

    Returns
    -------
    dict
        ``{"date": ISO-8601 UTC, "hostname", "platform", "command": [...]}``. The git revision
        is in the deterministic part.
    """
    if command is None:
        cmd = ["auvcli", *sys.argv[1:]]
    elif isinstance(command, str):
        cmd = [command]
    else:
        cmd = [str(c) for c in command]
    try:
        host = socket.gethostname()
    except OSError:  # pragma: no cover
        host = None
    return {
        "date": _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat(),
        "hostname": host,
        "platform": _platform_text(),
        "command": cmd,
    }


def provenance(config: Any, seed: int | None = None, command: str | Sequence[str] | None = None) -> dict[str, Any]:
    """A full provenance record for an output.

    Parameters
    ----------
    config : auvcli.config.scenario.Config or None
        The loaded config.
    seed : int, optional
        Random seed of the run.
    command : str or sequence of str, optional
        The command line (default: this process's arguments).

    Returns
    -------
    dict
        ``{"deterministic": deterministic_provenance(config, seed),
        "volatile": volatile_provenance(command)}``. For a report folder use
        :meth:`auvcli.output.folder.OutputDir.write_provenance` instead, which writes the
        deterministic part to ``provenance.json`` and the volatile part to the marker file.

    Notes
    -----
    Never raises for a missing git, an uninstalled package or an unreadable file: the
    field concerned is ``None``.
    """
    return {"deterministic": deterministic_provenance(config, seed), "volatile": volatile_provenance(command)}
