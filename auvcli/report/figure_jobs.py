"""Figures rendered in forked processes, to bytes; the parent writes the files.

``reproduce-paper`` and ``sweep`` spend most of their time in matplotlib. A :class:`FigureJob`
forks a process that draws some of the figures with a *render* function (``render(inputs,
names, formats, dpi)`` -> the files' bytes: :func:`figure_files` for the paper's figures,
:func:`auvcli.report.sweep_figures.figure_files` for the sweep's) and returns each file's bytes
through a pipe; the parent writes them into the output folder, so every write (and every write
fault) stays in the parent and the child never touches the folder. The bytes are those
:func:`auvcli.report.save.save_figure` writes, so a figure has the same bytes whichever
process draws it (``fork=False`` draws it serially in :meth:`FigureJob.result`).

A job may start before the data exist (``fig3`` needs none, so it is drawn while the parent is
still importing and computing) and be given more figures once they do (:meth:`FigureJob.request`,
pickled to the child), or start with the data in memory (the fork shares them).
:class:`PaperFigures` holds the jobs of one ``reproduce-paper`` run.

Signals: Ctrl-C / SIGTERM are held (not lost) across the fork, so the child cannot get one before
it ignores them; the child ignores Ctrl-C (it goes to the whole process group: the parent
reports it once) and ends quietly on SIGTERM (:meth:`FigureJob.cancel`) or when the parent goes
away; a failed child is reported by the parent (:meth:`FigureJob.result`: ``RuntimeError``,
``KeyboardInterrupt`` after an interrupt).

This module imports nothing heavy itself; :class:`PaperFigures` imports matplotlib and pandas
(which the parent needs anyway) just before forking its first job, so both processes share them.
"""

from __future__ import annotations

import dataclasses
import os
import signal
from collections.abc import Callable
from typing import Any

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


def can_fork() -> bool:
    """Whether a :class:`FigureJob` can fork a child here (POSIX ``fork`` start method)."""
    import multiprocessing as mp

    return "fork" in mp.get_all_start_methods()


#: Rendered figures: stem -> [(relative file name, bytes), ...] in the order of the formats.
Rendered = dict[str, list[tuple[str, bytes]]]
#: A render function: ``render(inputs, names, formats, dpi)`` draws the figures ``names`` of
#: ``inputs`` and returns their files' bytes (nothing written).
Render = Callable[[Any, tuple, tuple, Any], Rendered]


@dataclasses.dataclass(frozen=True)
class FigureInputs:
    """What the report's figures show (all :func:`auvcli.report.figures.figures_of` reads; picklable).

    Attributes
    ----------
    sim : SimResult or None
        The runs of Figs. 4-5 with a trace (``None``: only ``fig3`` can be drawn).
    runs : tuple of (figure, speed, switching)
    chattering : DataFrame or None
    fin_limit : float
        Rudder limit, rad.
    """

    sim: Any = None
    runs: tuple = ()
    chattering: Any = None
    fin_limit: float = 0.0

    @classmethod
    def of(cls, report: Any) -> FigureInputs:
        """The inputs of a :class:`~auvcli.paper.study.PaperReport` (a preliminary one is enough)."""
        return cls(report.sim, tuple(report.runs), report.chattering, float(report.reproduction.params.fin_limit))

    def names(self) -> list[str]:
        """Stems of the figures these inputs allow, in report order."""
        return ["fig3", *(["fig4", "fig5"] if self.sim is not None else []),
                *(["chattering"] if self.chattering is not None and len(self.chattering) else [])]


def figure_files(inputs: FigureInputs | None, names: tuple[str, ...], formats: tuple[str, ...] = ("png",),
                 dpi: float | None = None) -> Rendered:
    """Draw the figures ``names`` and return their files' bytes (nothing written).

    Parameters
    ----------
    inputs : FigureInputs or None
        The data (``None`` is enough for ``fig3``, which needs none).
    names : tuple of str
        Figure stems (see :func:`auvcli.report.figures.figures_of`).
    formats : tuple of str
        File formats.
    dpi : float, optional
        Raster resolution (default :data:`auvcli.report.figures.DPI`).

    Returns
    -------
    dict
        stem -> [(file name, bytes), ...].
    """
    out: Rendered = {}
    if not names:
        return out
    from auvcli.report import figures as F
    from auvcli.report.save import figure_bytes

    d = inputs or FigureInputs()
    for name, fig in F.figures_of(d.sim, d.runs, d.chattering, d.fin_limit, names).items():
        out[name] = [(f"{name}.{f}", figure_bytes(fig, f, dpi=F.DPI if dpi is None else dpi)) for f in formats]
        F.close(fig)
    return out


def _child(conn, render: Render, inputs: Any, names: tuple[str, ...], formats: tuple[str, ...], dpi: float | None,
           preload: tuple[str, ...]) -> None:
    """Body of the forked process: draw ``names``, wait for one request, draw it, send everything back."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C goes to the whole process group: the parent handles it
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # cancel() terminates the child without a traceback
    unblock_signals(None)
    try:
        out = render(inputs, names, formats, dpi)
        for mod in preload:  # while the parent still computes: what unpickling the request will need
            __import__(mod)
        msg = conn.recv()
        if msg is not None:
            more_names, more_inputs = msg
            out.update(render(more_inputs, more_names, formats, dpi))
        conn.send(out)
    except (EOFError, BrokenPipeError, KeyboardInterrupt):  # the parent is gone or gave up: end quietly
        os._exit(0)


class FigureJob:
    """Figures drawn in a forked process; :meth:`result` returns their bytes.

    Parameters
    ----------
    names : tuple of str
        Figures to draw at once.
    inputs : object
        Their data for ``render`` (shared by the fork; e.g. :class:`FigureInputs`, ``None`` for
        ``fig3`` alone).
    formats : tuple of str
    dpi : float, optional
    preload : tuple of str
        Modules the child imports after drawing ``names`` (for a later :meth:`request`).
    render : callable
        ``render(inputs, names, formats, dpi)`` -> :data:`Rendered` (default: the paper's
        :func:`figure_files`).
    fork : bool
        Fork a child (default); ``False``, or where ``fork`` is unavailable, everything is drawn
        in :meth:`result`, serially (the same bytes).

    :meth:`result` raises ``RuntimeError`` when the child failed; :meth:`cancel` stops it.
    """

    def __init__(self, names: tuple[str, ...], inputs: Any = None, formats: tuple[str, ...] = ("png",),
                 dpi: float | None = None, preload: tuple[str, ...] = (), *, render: Render | None = None,
                 fork: bool = True) -> None:
        import multiprocessing as mp

        self.names, self.inputs, self.formats, self.dpi = tuple(names), inputs, tuple(formats), dpi
        self.render = figure_files if render is None else render
        self.proc, self.conn, self._request, self._sent = None, None, None, False
        if fork and can_fork():
            ctx = mp.get_context("fork")
            self.conn, child_end = ctx.Pipe()
            self.proc = ctx.Process(target=_child, args=(child_end, self.render, inputs, self.names, self.formats, dpi,
                                                         preload),
                                    name="auvcli-figures", daemon=True)
            # Ctrl-C / SIGTERM held (not lost) across the fork, so the child cannot get one before it
            # ignores them; the parent receives a held signal right after
            held = block_signals()
            try:
                self.proc.start()
            finally:
                unblock_signals(held)
            child_end.close()

    def request(self, names: tuple[str, ...], inputs: Any) -> None:
        """Also draw ``names`` from ``inputs`` (once per job; pickled to the child).

        Parameters
        ----------
        names : tuple of str
        inputs : object
            Data for the job's ``render``.
        """
        if self._sent or self._request is not None:
            raise RuntimeError("a figure job takes one request")
        self._request = (tuple(names), inputs)
        if self.proc is not None:
            self._sent = True
            try:
                self.conn.send(self._request)
            except (BrokenPipeError, ConnectionResetError, EOFError):
                pass  # the child is gone: result() reports how it ended

    def result(self) -> Rendered:
        """Wait for the child; stem -> [(file name, bytes), ...] of every figure of the job."""
        if self.proc is None:  # serially (fork=False, or no fork on this platform)
            out = self.render(self.inputs, self.names, self.formats, self.dpi)
            if self._request is not None:
                out.update(self.render(self._request[1], self._request[0], self.formats, self.dpi))
            return out
        try:
            if not self._sent:
                self.conn.send(None)
                self._sent = True
            out = self.conn.recv()
        except (EOFError, BrokenPipeError, ConnectionResetError):
            out = None
        self.proc.join()
        self.conn.close()
        code = self.proc.exitcode
        if code in (-signal.SIGINT, 130):
            raise KeyboardInterrupt
        if out is None or code != 0:
            raise RuntimeError(f"rendering the figures failed (child exit status {code})")
        return out

    def cancel(self) -> None:
        """Stop the child (if still running) and release the pipe."""
        if self.proc is not None:
            if self.proc.is_alive():
                self.proc.terminate()
            self.proc.join()
            self.conn.close()
            self.proc = None


#: Figures of the job forked at the start of ``reproduce-paper`` (no data needed).
EARLY_FIGURES: tuple[str, ...] = ("fig3",)
#: Figures that job draws once the runs exist (its matplotlib is warm by then).
EARLY_JOB_LATER: tuple[str, ...] = ("fig4", "chattering")
#: Figures of the job forked right after the simulation; the parent draws none.
#: The split balances the two cores of the target machine against the parent's own work (checks,
#: findings, MCAP logs, tables, page); see benchmarks/bench_reproduce.py.
LATE_FIGURES: tuple[str, ...] = ("fig5",)


class PaperFigures:
    """The figure jobs of one ``reproduce-paper`` run (a context manager: leaving it stops them).

    Parameters
    ----------
    formats : tuple of str
    dpi : float, optional

    Usage: create it before the study (``fig3`` starts at once), pass :meth:`simulated` as the
    study's ``on_simulated`` hook, then hand it to :func:`auvcli.report.paper_report.write`,
    which writes the bytes of :meth:`collect`.
    """

    def __init__(self, formats: tuple[str, ...] = ("png",), dpi: float | None = None) -> None:
        self.formats, self.dpi = tuple(formats), dpi
        # imported before the fork, so parent and child share them instead of both importing
        # (the parent needs them anyway: pandas for the tables, matplotlib via python-control)
        import pandas  # noqa: F401

        import auvcli.report.figures  # noqa: F401
        import auvcli.report.save  # noqa: F401
        import auvcli.simulate.result  # noqa: F401

        self.jobs: list[FigureJob] = [FigureJob(EARLY_FIGURES, None, formats, dpi)]
        self.names: set[str] = set(EARLY_FIGURES)

    def simulated(self, report: Any) -> None:
        """The runs exist: request the rest of the figures of ``report`` (checks may still be missing).

        Parameters
        ----------
        report : PaperReport
            A report with ``sim``, ``runs`` and ``chattering`` (the figures read nothing else).
        """
        data = FigureInputs.of(report)
        want = [n for n in data.names() if n not in self.names]
        early = tuple(n for n in want if n in EARLY_JOB_LATER)
        late = tuple(n for n in want if n not in early)
        self.jobs[0].request(early, data)
        self.names.update(want)
        if late:
            self.jobs.append(FigureJob(late, data, self.formats, self.dpi))

    def collect(self) -> Rendered:
        """Every job's figures (waits for them)."""
        out: Rendered = {}
        for job in self.jobs:
            out.update(job.result())
        return out

    def cancel(self) -> None:
        """Stop every job still running."""
        for job in self.jobs:
            job.cancel()

    def __enter__(self) -> PaperFigures:
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        self.cancel()
        return False


class OwnFigures:
    """One job drawing ``names`` of a finished report now (what :func:`~auvcli.report.paper_report.write`
    starts when it is given no jobs); same interface as :class:`PaperFigures`.

    Parameters
    ----------
    names : tuple of str
    inputs : FigureInputs
    formats : tuple of str
    dpi : float, optional
    """

    def __init__(self, names: tuple[str, ...], inputs: FigureInputs, formats: tuple[str, ...] = ("png",),
                 dpi: float | None = None) -> None:
        self.names = set(names)
        self.job = FigureJob(tuple(names), inputs, formats, dpi) if names else None

    def collect(self) -> Rendered:
        """The job's figures (waits for them)."""
        return self.job.result() if self.job is not None else {}

    def cancel(self) -> None:
        """Stop the job if still running."""
        if self.job is not None:
            self.job.cancel()
