"""Figures rendered to bytes in a worker process; the parent writes the files.

``reproduce-paper`` and ``sweep`` spend most of their time in matplotlib. Their figures are
drawn by *render* functions (``render(inputs, names, formats, dpi)`` -> the files' bytes:
:func:`figure_files` for the paper's figures, :func:`auvcli.report.sweep_figures.figure_files`
for the sweep's), run as jobs of the command's :class:`auvcli.worker.Worker` (a forked
process, or this one serially); the bytes come back through a pipe and the parent writes them
into the output folder, so every write (and every write fault) stays in the parent and the
worker never touches the folder. The bytes are those :func:`auvcli.report.save.save_figure`
writes, so a figure has the same bytes whichever process draws it; a figure job that fails in
the worker is drawn again in the parent (the same bytes, or the same error raised there).

:class:`FigureJob` is one set of figures drawn by a worker of its own (data shared through the
fork); :class:`PaperFigures` holds the figure jobs of one ``reproduce-paper`` run on the
command's worker (one job per figure, Figs. 4-5 from the runs the worker flew itself; the parent
takes back the jobs not started when it is done with its own work).

This module imports nothing heavy itself.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

#: Rendered figures: stem -> [(relative file name, bytes), ...] in the order of the formats.
Rendered = dict[str, list[tuple[str, bytes]]]
#: A render function: ``render(inputs, names, formats, dpi)`` draws the figures ``names`` of
#: ``inputs`` and returns their files' bytes (nothing written).
Render = Callable[[Any, tuple, tuple, Any], Rendered]


def can_fork() -> bool:
    """Whether a figure job can run in a forked process here (POSIX ``fork`` start method)."""
    import multiprocessing as mp

    return "fork" in mp.get_all_start_methods()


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


def draw_paper_figures(sim: Any, runs: tuple, chattering: Any, fin_limit: float, names: tuple[str, ...],
                       formats: tuple[str, ...] = ("png",), dpi: float | None = None) -> Rendered:
    """:func:`figure_files` from the parts of :class:`FigureInputs` (a worker job: ``sim`` may be kept there).

    Parameters
    ----------
    sim : SimResult or None
    runs : tuple of (figure, speed, switching)
    chattering : DataFrame or None
    fin_limit : float
    names : tuple of str
    formats : tuple of str
    dpi : float, optional
    """
    return figure_files(FigureInputs(sim, tuple(runs), chattering, fin_limit), names, formats, dpi)


class FigureJob:
    """Figures drawn by a worker process of their own; :meth:`result` returns their bytes.

    Parameters
    ----------
    names : tuple of str
        Figures to draw (one job each).
    inputs : object
        Their data for ``render`` (reaches the worker through the fork, not pickled; e.g.
        :class:`FigureInputs`, ``None`` for ``fig3`` alone).
    formats : tuple of str
    dpi : float, optional
    render : callable
        ``render(inputs, names, formats, dpi)`` -> :data:`Rendered` (a module-level function;
        default: the paper's :func:`figure_files`).
    fork : bool
        Fork the worker (default); ``False``, or where ``fork`` is unavailable, everything is
        drawn in :meth:`result`, serially (the same bytes).
    worker : auvcli.worker.Worker, optional
        Draw on this (running) worker instead of one of its own: ``inputs`` and ``render`` are
        then pickled to it (``render`` by reference), and :meth:`result` leaves it running.
    steal : bool
        :meth:`result` first takes back the figures the worker has not started and draws them
        here (work stealing; for a caller that has its own figures drawn by then). Default: wait
        for the worker.

    :meth:`result` raises what drawing raised (a job that failed in the worker is drawn again
    here); :meth:`cancel` stops the worker.
    """

    def __init__(self, names: tuple[str, ...], inputs: Any = None, formats: tuple[str, ...] = ("png",),
                 dpi: float | None = None, *, render: Render | None = None, fork: bool = True,
                 worker=None, steal: bool = False) -> None:
        from auvcli.worker import Kept, Worker, call

        self.names, self.inputs, self.formats, self.dpi = tuple(names), inputs, tuple(formats), dpi
        self.render = figure_files if render is None else render
        self.own = worker is None
        self.steal = bool(steal)
        # one job per figure, so that result() can take back (and draw here) those not started
        if worker is None:
            # the render function and the data reach the worker through the fork (neither is pickled)
            self.worker = Worker(fork=fork and can_fork(), initial={"inputs": inputs, "render": self.render},
                                 name="auvcli-figures")
            self._jobs = [(self.worker.submit(call, Kept("render"), Kept("inputs"), (n,), self.formats, dpi), (n,),
                           inputs) for n in self.names]
        else:
            self.worker = worker
            self._jobs = [(worker.submit(self.render, inputs, (n,), self.formats, dpi), (n,), inputs)
                          for n in self.names]

    @property
    def proc(self):
        """The worker process (``None`` when drawing serially or after :meth:`result`/:meth:`cancel`)."""
        return self.worker.proc

    def request(self, names: tuple[str, ...], inputs: Any) -> None:
        """Also draw ``names`` from ``inputs`` (pickled to the worker).

        Parameters
        ----------
        names : tuple of str
        inputs : object
            Data for the job's ``render``.
        """
        from auvcli.worker import Kept, call

        job = (call, Kept("render")) if self.own else (self.render,)
        for n in names:
            self._jobs.append((self.worker.submit(*job, inputs, (n,), self.formats, self.dpi), (n,), inputs))

    def result(self) -> Rendered:
        """stem -> [(file name, bytes), ...] of every figure of the job (with ``steal``, those the
        worker has not started are drawn here, from the last on; the others are waited for)."""
        try:
            return _collect(self.worker, self._jobs, self.render, self.formats, self.dpi, steal=self.steal)
        finally:
            if self.own:
                self.worker.close()

    def cancel(self) -> None:
        """Stop the worker (if still running) and release the pipe."""
        self.worker.cancel()


def _collect(worker, jobs, render: Render, formats, dpi, steal: bool = False) -> Rendered:
    """The bytes of every job (ticket, names, inputs); a job that failed in the worker is drawn here.

    ``steal``: first take back, from the last job on, every job the (forked) worker has not
    started (:meth:`auvcli.worker.Worker.steal`) and draw it here, one at a time, while the
    worker draws the earlier ones; then wait for the rest. The same bytes either way.
    """
    from auvcli.worker import WorkerError

    drawn: dict[int, Rendered] = {}
    remaining = list(jobs)
    if steal and worker.forked:
        while remaining and worker.steal(remaining[-1][0]):
            ticket, names, inputs = remaining.pop()
            drawn[ticket] = render(inputs, names, formats, dpi)
    for ticket, names, inputs in remaining:
        try:
            drawn[ticket] = worker.result(ticket)
        except WorkerError:
            drawn[ticket] = render(inputs, names, formats, dpi)
    out: Rendered = {}
    for ticket, _, _ in jobs:  # in the order queued, whoever drew them
        out.update(drawn[ticket])
    return out


#: Figures the ``reproduce-paper`` worker draws once the runs exist (Figs. 4-5 from the runs it
#: flew itself, :func:`auvcli.paper.study.flown_in`), one format, in this order. The parent draws
#: the rest (the chattering comparison) after its checks and the four MCAP logs, then takes back
#: those the worker has not started, from the last on (:meth:`PaperFigures.collect`): Fig. 3
#: (no data, the cheapest, ~0.35 s here) comes last so that it is the one usually taken back.
#: The split balances two cores whatever the load on each (the worker's figures, about 2.3 s of
#: CPU after its matplotlib import, vs checks, findings, logs, tables and the chattering figure;
#: benchmarks/bench_e2e.py).
WORKER_FIGURES: tuple[str, ...] = ("fig4", "fig5", "fig3")
#: The same with two or more formats (each figure costs that many times more, the parent's
#: checks and logs do not): the worker draws Fig. 4, the chattering figure and Fig. 3, the
#: parent Fig. 5.
WORKER_FIGURES_MULTI: tuple[str, ...] = ("fig4", "chattering", "fig3")
#: Modules the paper's figures need (the worker imports them while the parent checks). Not pandas:
#: only the chattering figure's table is a DataFrame, and it is sent (and pandas loaded with it)
#: only to a job that draws that figure.
FIGURE_MODULES: tuple[str, ...] = ("auvcli.report.figures", "auvcli.report.save", "auvcli.simulate.result")


class PaperFigures:
    """The figure jobs of one ``reproduce-paper`` run on the command's worker (a context manager).

    Parameters
    ----------
    formats : tuple of str
    dpi : float, optional
    worker : auvcli.worker.Worker, optional
        The command's worker (default: one of its own, forked now); leaving the context stops it
        only when it is its own.
    start : bool
        Queue the figure modules' import now (default); ``False``: at :meth:`start` (e.g. once the
        runs are queued ahead of it, ``flown_in(worker, then=figures.start)``).

    Usage: create it before the study, pass :meth:`simulated` as the study's ``on_simulated``
    hook (it queues one job per figure), then hand it to
    :func:`auvcli.report.paper_report.write`, which writes the bytes of :meth:`collect` and draws
    the figures not in :attr:`names`. Without runs (no ``simulated`` call) the parent draws them all.
    """

    def __init__(self, formats: tuple[str, ...] = ("png",), dpi: float | None = None, worker=None,
                 start: bool = True) -> None:
        from auvcli.worker import Worker

        self.formats, self.dpi = tuple(formats), dpi
        self.own = worker is None
        self.worker = Worker(fork=can_fork(), name="auvcli-figures") if worker is None else worker
        self.jobs: list[tuple[int, tuple[str, ...], FigureInputs]] = []
        self.names: set[str] = set()
        self._started = False
        if start:
            self.start()

    def start(self) -> None:
        """Queue the figure modules' import on the worker (once; done at creation unless
        ``start=False``; :meth:`simulated` does it too if still not done)."""
        from auvcli.worker import import_modules

        if self._started:
            return
        self._started = True
        self.worker.submit(import_modules, FIGURE_MODULES)

    def _submit(self, names: tuple[str, ...], sim_arg: Any, inputs: FigureInputs) -> None:
        chattering = inputs.chattering if "chattering" in names else None
        t = self.worker.submit(draw_paper_figures, sim_arg, inputs.runs, chattering, inputs.fin_limit, names,
                               self.formats, self.dpi)
        self.jobs.append((t, names, inputs))

    def simulated(self, report: Any) -> None:
        """The runs exist: the worker draws :data:`WORKER_FIGURES` (:data:`WORKER_FIGURES_MULTI`
        with several formats) of ``report``, from the runs it kept when it flew them.

        Parameters
        ----------
        report : PaperReport
            A report with ``sim``, ``runs`` and ``chattering`` (the figures read nothing else).
        """
        from auvcli.paper.study import KEPT_RUNS
        from auvcli.worker import Kept

        self.start()
        data = FigureInputs.of(report)
        share = WORKER_FIGURES if len(self.formats) == 1 else WORKER_FIGURES_MULTI
        names = tuple(n for n in share if n in data.names() and n not in self.names)
        # one job per figure, so that collect() can take back those the worker has not started;
        # a job's runs: the worker's own copy (kept when it flew them); if it holds none, the job
        # fails there and collect() draws that figure here
        for name in names:
            self._submit((name,), Kept(KEPT_RUNS), data)
        self.names.update(names)

    def collect(self) -> Rendered:
        """Every job's figures: those the worker has not started are drawn here (work stealing,
        from the last one on), the others waited for."""
        return _collect(self.worker, self.jobs, figure_files, self.formats, self.dpi, steal=True)

    def cancel(self) -> None:
        """Stop the worker (if still running)."""
        self.worker.cancel()

    def __enter__(self) -> PaperFigures:
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        if self.own or exc_type is not None:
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
