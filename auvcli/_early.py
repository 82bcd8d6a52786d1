"""The first thing the ``auvcli`` program does: Ctrl-C or SIGTERM while it loads exits 130, one line.

Imported (and :func:`early_signals` called) at the top of :mod:`auvcli`, so the window in which
a signal still gives Python's traceback is only the interpreter's own start-up and the import
machinery finding this package. :mod:`auvcli.cli` then hands the signals back to the commands
(:func:`end_early_signals`). Library users are never affected: nothing is installed unless the
process is the program (console script or ``python -m auvcli``) and this is its main thread.
"""

from __future__ import annotations

import os
import sys

# Nothing else is imported before the handler is in place: the C module ``_signal`` loads in
# ~0.3 ms, the ``signal`` module around it ~18 ms (enum), typing ~10 ms, a window in which a
# Ctrl-C would still print Python's traceback.
try:
    import _signal as signal
except ImportError:  # pragma: no cover - other Python implementations
    import signal


def _as_program() -> bool:
    """True when this process is the ``auvcli`` program (console script or ``python -m auvcli``)."""
    if not _program_argv() or _worker_process():
        return False
    import threading

    return threading.current_thread() is threading.main_thread()


def _program_argv() -> bool:
    """True when ``sys.argv`` is the ``auvcli`` program's (also in the processes it starts)."""
    prog = sys.argv[0] if sys.argv and sys.argv[0] else ""
    if prog == "-m":
        # ``python -m auvcli`` while runpy imports the package (argv[0] becomes the path of
        # __main__.py only afterwards): the module's name is in the interpreter's own arguments
        if _module_run() not in ("auvcli", "auvcli.__main__"):
            return False
    else:
        base = os.path.basename(prog)
        if not (base == "auvcli" or base.startswith("auvcli.")
                or os.path.normpath(prog).endswith(os.path.join("auvcli", "__main__.py"))):
            return False
    return True


def _worker_process() -> bool:
    """True in a process that ``multiprocessing`` started (spawn / forkserver: e.g. a Dask worker of
    ``--workers``), which re-imports the program's main module with the program's ``sys.argv``."""
    mp = sys.modules.get("multiprocessing.process")
    if mp is None:
        return False
    cur = mp.current_process()
    return bool(getattr(cur, "_inheriting", False)) or cur.name != "MainProcess" or mp.parent_process() is not None


def _module_run() -> str | None:
    """The module of ``python -m MODULE`` (from ``sys.orig_argv``), or None."""
    orig = list(getattr(sys, "orig_argv", ()) or ())
    i = 1
    while i < len(orig):
        a = orig[i]
        if a == "-m":
            return orig[i + 1] if i + 1 < len(orig) else None
        if a.startswith("-m"):
            return a[2:]
        if a in ("-X", "-W"):  # options that take the next argument
            i += 2
            continue
        if not a.startswith("-") or a.startswith("-c"):
            return None  # a script or -c: not a module run
        i += 1
    return None


#: The process is the auvcli program (not a library user or a test calling ``auvcli.cli.main``).
PROGRAM = _as_program()
#: The process is a worker the program started (a Dask worker of ``--workers``): Ctrl-C reaches the
#: whole process group, and the program alone answers it (it stops the workers; they print nothing).
PROGRAM_WORKER = not PROGRAM and _program_argv() and _worker_process()


def early_bye(signum: int, frame: object) -> None:
    """Ctrl-C or SIGTERM while the modules load: one line, exit 130 (nothing has been written yet).

    Parameters
    ----------
    signum : int
    frame : frame or None
    """
    try:
        os.write(2, b"auvcli: error: interrupted\n")
    except OSError:
        pass
    os._exit(130)


def early_signals() -> None:
    """Running as the ``auvcli`` program: Ctrl-C or SIGTERM while the modules load exits 130, one line.

    The imports take seconds on a busy machine, and a KeyboardInterrupt raised inside a library's
    import prints a traceback (or leaves a half-imported module that fails later). Nothing has
    been written yet, so the process can simply end. An ignored Ctrl-C (a background job) stays
    ignored.
    """
    if PROGRAM_WORKER:
        try:
            if signal.getsignal(signal.SIGINT) == signal.default_int_handler:
                signal.signal(signal.SIGINT, signal.SIG_IGN)
        except (ValueError, OSError, AttributeError):
            pass
    if not PROGRAM:
        return
    for name, default in (("SIGTERM", signal.SIG_DFL), ("SIGINT", signal.default_int_handler)):
        sig = getattr(signal, name, None)
        if sig is None:
            continue
        try:
            if signal.getsignal(sig) == default:
                signal.signal(sig, early_bye)
        except (ValueError, OSError):
            pass


#: Garbage-collector thresholds of the program: the oldest generation is collected after 100
#: collections of the middle one instead of Python's 10 (the young generations as Python's).
#: Measured on ``reproduce-paper`` (Python 3.11): the default ran 4 full collections of the
#: ~230 000 objects the imports leave (numba, SciPy, matplotlib, pandas), 0.2-0.5 s of its
#: 2.4-3 s of CPU; with these none, at the same peak memory (the young generations still
#: collect the short-lived cycles). A long command (Monte Carlo) still collects everything,
#: ten times less often.
PROGRAM_GC_THRESHOLDS = (700, 10, 100)


def early_gc() -> None:
    """Running as the ``auvcli`` program: :data:`PROGRAM_GC_THRESHOLDS` (a library user's process is left as it is)."""
    if not PROGRAM:
        return
    import gc

    gc.set_threshold(*PROGRAM_GC_THRESHOLDS)


def end_early_signals() -> None:
    """Ctrl-C raises KeyboardInterrupt again once the command runs (the commands unwind cleanly)."""
    try:
        if signal.getsignal(signal.SIGINT) is early_bye:
            signal.signal(signal.SIGINT, signal.default_int_handler)
    except (ValueError, OSError, AttributeError):
        pass
