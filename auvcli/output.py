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
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import glob
import io
import json
import math
import os
import secrets
import shutil
import signal
import tempfile
import threading
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import IO, Any

from auvcli.errors import UsageError

__all__ = [
    "MARKER",
    "DEFAULT_FLOAT_FORMAT",
    "OutputDir",
    "atomic_file",
    "write_text_atomic",
    "write_bytes_atomic",
    "dumps_json",
    "json_safe",
    "csv_text",
    "is_auvcli_output",
    "Terminated",
]

#: Name of the marker file that identifies a folder written by auvcli.
MARKER = ".auvcli-output.json"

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


def _tmp_name(target: Path, tag: str) -> Path:
    """A fresh hidden sibling name ``.<name>.<tag>-<pid>-<random>`` of ``target``."""
    return target.parent / f".{target.name}.{tag}-{os.getpid()}-{secrets.token_hex(4)}"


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


def _remove_stale_siblings(target: Path) -> None:
    """Delete temporary siblings of ``target`` left by auvcli processes that no longer run (kill -9)."""
    try:
        siblings = list(target.parent.glob(f".{glob.escape(target.name)}.*-*-*"))
    except OSError:
        return
    for p in siblings:
        rest = p.name[len(target.name) + 2:]  # "<tag>-<pid>-<hex>"
        parts = rest.split("-")
        if len(parts) != 3 or parts[0] not in ("tmp", "old") or not parts[1].isdigit():
            continue
        if not _pid_alive(int(parts[1])):
            _rm(p)


def _mkdirs(path: Path) -> list[Path]:
    """Create ``path`` and missing parents; return the folders created (deepest last)."""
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
            raise UsageError(f"cannot create output folder {str(d)!r}: {exc.strerror or exc}") from None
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

    Yields
    ------
    file object
        Open for writing.

    Raises
    ------
    UsageError
        When the folder does not exist or is not writable (exit status 2).

    Examples
    --------
    >>> with atomic_file("table.csv") as fh:  # doctest: +SKIP
    ...     fh.write("a,b\\n1,2\\n")
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_file: mode must be 'w' or 'wb', got {mode!r}")
    target = Path(path)
    if target.is_dir():
        raise UsageError(f"cannot write file {str(target)!r}: it is a folder")
    try:
        fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.tmp-{os.getpid()}-", dir=target.parent or ".")
    except FileNotFoundError:
        raise UsageError(f"cannot write {str(target)!r}: folder {str(target.parent)!r} does not exist") from None
    except OSError as exc:
        raise UsageError(f"cannot write {str(target)!r}: {exc.strerror or exc}") from None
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
    * a folder holding :data:`MARKER` (an earlier auvcli output): replaced;
    * anything else (a non-empty foreign folder, a file, a symlink): :class:`UsageError`
      (exit status 2) unless ``force=True``, in which case it is replaced (a symlink itself is
      removed, not what it points to).

    Parameters
    ----------
    path : str or PathLike
        The final folder, e.g. ``reports/paper``.
    force : bool
        Replace a target that auvcli did not make (the command's ``--force``).
    command : str, optional
        Command name or line, recorded in the marker.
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
        self.path = Path(path)
        self.force = bool(force)
        self.command = command
        self.option = option
        self.tmp: Path | None = None
        self._created_parents: list[Path] = []
        self._run: dict[str, Any] | None = None
        self._old_sigterm: tuple[Any] | None = None

    # -- checks ------------------------------------------------------------------------
    def _check_target(self) -> None:
        p = self.path
        if p.is_symlink():
            if not self.force:
                raise UsageError(f"{self.option}: {str(p)!r} is a symbolic link; refusing to replace it "
                                 f"(use --force to replace the link)")
            return
        if not p.exists():
            return
        if not p.is_dir():
            if not self.force:
                raise UsageError(f"{self.option}: {str(p)!r} exists and is not a folder; refusing to replace it "
                                 f"(use --force, or choose another path)")
            return
        if _read_marker(p) is not None:
            return
        try:
            empty = next(p.iterdir(), None) is None
        except OSError as exc:
            raise UsageError(f"{self.option}: cannot read folder {str(p)!r}: {exc.strerror or exc}") from None
        if not empty and not self.force:
            raise UsageError(f"{self.option}: folder {str(p)!r} is not empty and was not written by auvcli "
                             f"(no {MARKER}); refusing to overwrite it (use --force, or choose another path)")

    # -- context manager ---------------------------------------------------------------
    def __enter__(self) -> OutputDir:
        if self.path.name in ("", ".", ".."):
            raise UsageError(f"{self.option}: {str(self.path)!r} is not allowed as an output folder; name a folder")
        self._check_target()
        self._created_parents = _mkdirs(self.path.parent)
        _remove_stale_siblings(self.path)
        tmp = _tmp_name(self.path, "tmp")
        try:
            tmp.mkdir()
        except OSError as exc:
            _rmdirs(self._created_parents)
            raise UsageError(f"{self.option}: cannot create a folder beside {str(self.path)!r}: "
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
            return self._finish(exc_type)
        finally:
            self._restore_sigterm()

    def _finish(self, exc_type) -> bool:
        tmp = self.tmp
        self.tmp = None
        if tmp is None:
            return False
        if exc_type is not None:
            self._abandon(tmp)
            return False
        try:
            self._write_marker(tmp)
            self._check_target()
            self._swap_in(tmp)
        except OSError as err:
            self._abandon(tmp)
            raise UsageError(f"{self.option}: cannot put the output in place at {str(self.path)!r}: "
                             f"{err.strerror or err}") from None
        except BaseException:
            self._abandon(tmp)
            raise
        return False

    def _abandon(self, tmp: Path) -> None:
        with _sigint_deferred():  # a second Ctrl-C / SIGTERM must not leave half a temp folder
            _rm(tmp)
            _rmdirs(self._created_parents)

    def _write_marker(self, tmp: Path) -> None:
        from auvcli import __version__

        meta = {
            "tool": "auvcli",
            "version": __version__,
            "command": self.command,
            "created": _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat(),
        }
        if self._run is not None:
            meta["run"] = self._run
        write_text_atomic(tmp / MARKER, dumps_json(json_safe(meta)))

    def _swap_in(self, tmp: Path) -> None:
        target = self.path
        old: Path | None = None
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
                    raise
        finally:
            if old is not None:
                _rm(old)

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
