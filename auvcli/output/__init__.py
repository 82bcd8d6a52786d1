"""Atomic, deterministic outputs: single files and whole report folders.

Nothing a command writes is ever half-written. A single file is written to a temporary
sibling and renamed into place (:func:`~auvcli.output.atomic.atomic_file`); a report folder is built in a
temporary sibling folder and swapped into place when the command succeeds
(:class:`~auvcli.output.folder.OutputDir`). A failure, an exception or Ctrl-C leaves the old output untouched and
no temporary files behind.

Typical use in a command::

    from auvcli.output.folder import OutputDir

    with OutputDir(out, force=force, command="reproduce-paper") as od:
        od.write_csv("eq10.csv", table)            # pandas DataFrame, fixed float format
        od.write_json("checks.json", checks)       # indent 2, allow_nan=False
        prov = od.write_provenance(cfg, seed=seed)  # provenance.json (deterministic part)
        od.save_figure("fig4.png", fig)            # matplotlib, no volatile metadata
        od.write_text("index.html", html)          # may show prov["git"]["revision"]
    # here the folder ``out`` holds the complete report (and a marker file)

Determinism: the same inputs give byte-identical CSV, JSON and text files, including
``provenance.json`` (config, versions, git revision, seed: see :mod:`auvcli.provenance`).
The only volatile file is the marker :data:`~auvcli.output.ownership.MARKER` (``.auvcli-output.json``) that
identifies the folder as an auvcli output; it holds the command, the creation time and the
run's volatile provenance (date, hostname, platform, command line). Compare folders
without it.

Ownership rules (one place, enforced here; README "Where auvcli writes"):

* auvcli writes only regular files and folders. It never replaces or deletes a device,
  FIFO or socket (not even with ``--force``), and never what a symbolic link points to
  (with ``--force`` the link itself is replaced).
* An existing regular file is replaced only with ``--force`` where the caller asks for it
  (``simulate --out run.mcap``; :func:`~auvcli.output.paths.check_file_target`).
* A folder that holds the working directory or any input in use (the config file, the
  vehicle file: :func:`~auvcli.output.paths.note_input`) is never replaced, even with ``--force``.
* A folder is an earlier auvcli output when it holds the marker :data:`~auvcli.output.ownership.MARKER`, which lists
  every file auvcli wrote there with its SHA-256 and the command that wrote it. An output of
  another command is replaced only with ``--force``. Replacing it keeps the files and empty
  folders the user added (they are moved into the new output, and a notice names them); a file auvcli wrote
  that the user changed since, or a name clash between a user's file and a new output file,
  makes the run refuse (exit 2, naming the files) unless ``--force``.
* Temporary siblings carry an ownership record (:data:`~auvcli.output.temporaries.TMP_RECORD`, with the process id and
  the random token of their name); stale temporaries of dead processes are removed only when
  that record proves auvcli made them, never because of a name alone.
* Faults of the environment while writing (full disk, read-only place, ...) raise
  :class:`~auvcli.errors.OutputError` (exit 1) naming the output; nothing is left half-written
  and an earlier output stays as it was. A bad path (missing folder, a name longer than the
  file system allows, a refused target) is a :class:`~auvcli.errors.UsageError` (exit 2).

The package, one job a module: :mod:`~auvcli.output.folder` (:class:`~auvcli.output.folder.OutputDir`),
:mod:`~auvcli.output.ownership` (the marker and the ownership checks of a folder target),
:mod:`~auvcli.output.atomic` (single files), :mod:`~auvcli.output.fileset` (several files, all or nothing),
:mod:`~auvcli.output.paths` (which paths may be written; inputs in use),
:mod:`~auvcli.output.temporaries` (temporary siblings and their ownership records),
:mod:`~auvcli.output.signals` (Ctrl-C and SIGTERM around the renames) and
:mod:`~auvcli.output.serialize` (deterministic JSON and CSV).
"""
