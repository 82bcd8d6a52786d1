"""Draw some figures in a forked child process while the parent carries on.

A figure child that writes its own files, with the drawing passed in as a callable (the sweep's;
``reproduce-paper`` uses :mod:`auvcli.report.figure_jobs`, whose children send the figure bytes
back to the parent, and shares the signal helpers of this module): POSIX ``fork`` (the child
shares the parent's imports and data, nothing is pickled), Ctrl-C / SIGTERM held across the fork so the child cannot get
one before it ignores them, the child quiet on Ctrl-C / SIGTERM / write faults and the parent
reporting once (:meth:`FigureJob.wait`: ``OSError`` with the child's errno after a write fault,
``KeyboardInterrupt`` after an interrupt, ``RuntimeError`` for any other failure; unlike the
paper's child, an interrupt exits with its own status :data:`CHILD_INTERRUPTED`, since 130 is
also the status of a read-only-file-system fault, ``CHILD_OSERROR + EROFS``), and
:meth:`FigureJob.cancel` to stop it when the parent fails. Where ``fork`` is unavailable the
drawing runs serially in :meth:`FigureJob.wait`.

The child writes its files straight into the output folder being built; the parent must call
:meth:`~FigureJob.wait` before it lists the folder or closes it, and :meth:`~FigureJob.cancel`
before an exception leaves the :class:`~auvcli.output.OutputDir` (which then removes the folder).
"""

from __future__ import annotations

import os
import signal
from collections.abc import Callable

#: The child exits with this + errno after a write fault (full disk ...), quietly.
CHILD_OSERROR = 100
#: The child exits with this after a KeyboardInterrupt, quietly (below :data:`CHILD_OSERROR`, so
#: that no errno reads as an interrupt: 130 would be CHILD_OSERROR + EROFS).
CHILD_INTERRUPTED = 99

_HELD = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM") if hasattr(signal, n))


def block_signals() -> set | None:
    """Block SIGINT and SIGTERM (POSIX); return the previous mask, or None where not possible."""
    try:
        return signal.pthread_sigmask(signal.SIG_BLOCK, _HELD)
    except (AttributeError, ValueError, OSError):  # pragma: no cover - non-POSIX
        return None


def unblock_signals(previous) -> None:
    """Restore the mask ``previous`` (from :func:`block_signals`); ``None``: unblock SIGINT and SIGTERM.

    Parameters
    ----------
    previous : set of signals or None
        The mask :func:`block_signals` returned.
    """
    try:
        if previous is None:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, _HELD)
        else:
            signal.pthread_sigmask(signal.SIG_SETMASK, previous)
    except (AttributeError, ValueError, OSError):  # pragma: no cover
        pass


def _child(draw: Callable[[], None]) -> None:
    """Body of the forked process: quiet on Ctrl-C / SIGTERM / write faults; the parent reports once."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C goes to the whole process group: the parent handles it
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # cancel() terminates the child without a traceback
    unblock_signals(None)
    try:
        draw()
    except KeyboardInterrupt:
        os._exit(CHILD_INTERRUPTED)
    except OSError as exc:
        os._exit(CHILD_OSERROR + (exc.errno if exc.errno and 0 < exc.errno < 150 else 5))


class FigureJob:
    """``draw()`` run in a forked child (started here), or serially in :meth:`wait` without ``fork``.

    Parameters
    ----------
    draw : callable
        Draws and saves the figures (no arguments, no return value).
    fork : bool
        Fork a child; ``False`` runs ``draw`` serially in :meth:`wait` (same files).
    """

    def __init__(self, draw: Callable[[], None], fork: bool = True) -> None:
        import multiprocessing as mp

        self.draw, self.proc = draw, None
        if fork and "fork" in mp.get_all_start_methods():
            self.proc = mp.get_context("fork").Process(target=_child, args=(draw,), name="auvcli-figures",
                                                       daemon=True)
            held = block_signals()  # a held Ctrl-C reaches the parent right after the fork
            try:
                self.proc.start()
            finally:
                unblock_signals(held)

    def wait(self) -> None:
        """Wait for the child (or draw now, without one); raise what it failed with."""
        if self.proc is None:
            self.draw()
            return
        self.proc.join()
        code = self.proc.exitcode
        if code in (-signal.SIGINT, CHILD_INTERRUPTED):
            raise KeyboardInterrupt
        if code is not None and CHILD_OSERROR < code < 256:  # a write fault in the child: the parent reports it
            err = code - CHILD_OSERROR
            raise OSError(err, os.strerror(err))
        if code != 0:
            raise RuntimeError(f"rendering the figures failed (child exit status {code})")

    def cancel(self) -> None:
        """Stop the child (if it runs) and wait for it."""
        if self.proc is not None and self.proc.is_alive():
            self.proc.terminate()
            self.proc.join()
