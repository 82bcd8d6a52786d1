"""A report folder that appears complete or not at all (:class:`OutputDir`)."""

from __future__ import annotations

import contextlib
import datetime as _dt
import errno
import os
import secrets
import signal
import sys
import threading
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from auvcli.errors import OutputError, UsageError
from auvcli.output.atomic import write_text_atomic
from auvcli.output.ownership import MARKER, _carry_over, _count, _file_hashes, _names, check_folder_target
from auvcli.output.paths import _check_name, _physical, _shown
from auvcli.output.serialize import DEFAULT_FLOAT_FORMAT, csv_text, dumps_json, json_safe
from auvcli.output.signals import _raise_terminated, _sigint_deferred
from auvcli.output.temporaries import (
    TMP_RECORD,
    _mkdirs,
    _remove_stale_siblings,
    _rm,
    _rmdirs,
    _tmp_name,
    _write_tmp_record,
)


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
        """The ownership rules for this target (:func:`~auvcli.output.ownership.check_folder_target`)."""
        return check_folder_target(self.path, force=self.force, command=self.command, option=self.option,
                                   new_files=new_files)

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
