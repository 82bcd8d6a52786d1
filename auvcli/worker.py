"""One helper process forked early in a command: it runs calls while the parent carries on.

``reproduce-paper`` and ``sweep`` import for seconds, compute for a moment, then draw figures
for seconds. A :class:`Worker` is forked right after the config is read (while the parent is
still small): it imports what its jobs will need (matplotlib, numba, warming numba's compiled
kernels) while the parent imports SciPy and python-control and computes, then flies the
closed-loop runs the parent hands it and draws figures from them, so both cores are busy
from the start. The outputs are the same bytes whichever process computed what: every job
is a pure function of its arguments (floats cross the pipe bit for bit).

Protocol: :meth:`Worker.submit` sends ``fn`` (by reference: a module-level function) and its
arguments (pickled); the worker runs the jobs one after the other, in order, and keeps each
result until :meth:`Worker.result` asks for it (only then is it sent back, while the parent
waits for it, so the two processes never block on each other's sends). A job may keep its
result in the worker (``keep="name"``) and a later job may take it as an argument
(``Kept("name")``) without a copy crossing the pipe; ``initial`` values (e.g. the vehicle
parameters, which do not pickle) reach the worker through the fork.

Work stealing: :meth:`Worker.steal` takes a queued job back before the worker starts it (the
parent then computes it itself: the same bytes), so two processes balance a queue of similar
jobs (figures) whatever the load on each; a shared byte per ticket, changed under a lock,
decides who runs it.

Faults: a job that raises comes back from :meth:`Worker.result` as :class:`WorkerError` (the
caller may then compute the same thing itself); the warnings a job raises in the worker come
back with its result and are raised again in the parent (so they are shown, or dropped on an
error, as the parent's own); the worker ignores Ctrl-C (it goes to the
whole process group: the parent reports the interrupt once), ends on SIGTERM
(:meth:`Worker.cancel`, also when the ``with`` block is left by an exception) and when the
parent goes away. ``fork=False`` (or no ``fork`` on the platform) runs every job in this
process when its result is asked for (the same results, serially): commands pass
``fork=spare_core()``.

>>> with Worker(fork=True) as w:  # doctest: +SKIP
...     t = w.submit(math.factorial, 20)
...     w.result(t)
2432902008176640000
"""

from __future__ import annotations

import dataclasses
import os
import signal
import traceback
import warnings
from collections.abc import Callable, Sequence
from typing import Any

__all__ = ["Kept", "Worker", "WorkerError", "call", "import_modules", "spare_core", "warm_numba"]


class WorkerError(RuntimeError):
    """A job failed in the worker, or the worker process ended (the message says which)."""


@dataclasses.dataclass(frozen=True)
class Kept:
    """A job argument standing for the value kept in the worker under ``name``.

    Attributes
    ----------
    name : str
        The ``keep=`` name of an earlier job, or a key of ``initial``.
    """

    name: str


def spare_core() -> bool:
    """Whether a second process is likely to get a core of its own: at least 2 cores and a
    1-minute load average below the number of cores.

    On a busy machine (on Linux the scheduler shares the CPU between sessions, so a command gets
    about one core while another session computes) a second process only splits this session's
    share and costs the fork and some imports twice (measured on 2 cores pinned to one: 3-6 %
    slower), so the work is then done serially; with a core free it is 10-20 % faster
    (benchmarks/bench_e2e.py --parallel). The outputs are the same either way
    (tests/unit/test_worker.py, tests/integration/test_reproduce_paper.py, test_sweep_cli.py).
    The load average counts this session's own recent work too (about 1 while it runs
    commands back to back), hence the threshold at the number of cores.
    """
    n = os.cpu_count() or 1
    try:
        load = os.getloadavg()[0]
    except (AttributeError, OSError):  # pragma: no cover - no load average (Windows)
        return False
    return n >= 2 and load < n


def import_modules(names: Sequence[str]) -> None:
    """Import ``names`` (a worker's first job: what its later jobs need, while the parent computes).

    Parameters
    ----------
    names : sequence of str
        Module names, imported in order.
    """
    import importlib

    for name in names:
        importlib.import_module(name)


def call(fn: Callable, *args: Any) -> Any:
    """``fn(*args)``: a job whose function is itself kept in the worker (``submit(call, Kept("fn"), ...)``).

    Parameters
    ----------
    fn : callable
    *args
        Its arguments.
    """
    return fn(*args)


def warm_numba() -> None:
    """Set up numba's compiler tables now (about half of the first compiled call's cost, even when
    the kernel comes from numba's cache); nothing when numba is not installed.

    A speed hint only: any failure is ignored (the first compiled call then does it).
    """
    try:
        from numba.core.registry import cpu_target

        cpu_target.target_context.refresh()
        cpu_target.typing_context.refresh()
    except Exception:  # noqa: BLE001 - a hint: numba missing, or its internals changed
        pass


_HELD = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM") if hasattr(signal, n))

#: Tickets :meth:`Worker.steal` can take back (a byte each, shared with the fork); later ones run
#: in the worker as sent.
STEALABLE = 1024
_QUEUED, _STARTED, _TAKEN = 0, 1, 2


def _describe(exc: BaseException) -> str:
    return "".join(traceback.format_exception_only(type(exc), exc)).strip() + "\n" + "".join(
        traceback.format_tb(exc.__traceback__))


class Worker:
    """A forked helper process running :meth:`submit`-ted calls in order (see the module docs).

    Parameters
    ----------
    fork : bool
        Fork the process (default); ``False``, or where ``fork`` is unavailable, every job runs
        in this process when its result is asked for.
    initial : dict, optional
        Values the jobs can take as ``Kept(key)`` (inherited by the fork, not pickled).
    name : str
        Process name.
    """

    def __init__(self, fork: bool = True, initial: dict | None = None, name: str = "auvcli-worker") -> None:
        import multiprocessing as mp

        self._store: dict[str, Any] = dict(initial or {})
        self._pending: list[tuple[int, Callable, tuple, dict, str | None]] = []  # serial mode: not run yet
        self._results: dict[int, tuple[bool, Any, list]] = {}
        self._next = 0
        self._in_worker = False
        self._keeps: set[int] = set()  # tickets whose result a later job may take (never stolen)
        self._taken: set[int] = set()  # tickets taken back (steal): their result is never asked for
        self.proc, self.conn = None, None
        self._state, self._lock = None, None
        if fork and "fork" in mp.get_all_start_methods():
            ctx = mp.get_context("fork")
            try:  # before the fork: shared (POSIX shared memory and a named semaphore)
                self._state, self._lock = ctx.RawArray("b", STEALABLE), ctx.Lock()
            except OSError:  # e.g. no /dev/shm or semaphores here: no job is ever taken back
                self._state, self._lock = None, None
            self.conn, child_end = ctx.Pipe()
            self.proc = ctx.Process(target=self._serve, args=(child_end,), name=name, daemon=True)
            held = _block()  # a Ctrl-C / SIGTERM is held across the fork, then reaches the parent
            try:
                self.proc.start()
            finally:
                _restore(held)
            child_end.close()

    @property
    def forked(self) -> bool:
        """Whether the jobs run in a forked process."""
        return self.proc is not None

    # ------------------------------------------------------------------ parent side

    def submit(self, fn: Callable, *args: Any, keep: str | None = None, **kwargs: Any) -> int:
        """Queue ``fn(*args, **kwargs)``; return its ticket for :meth:`result`.

        Parameters
        ----------
        fn : callable
            A module-level function (sent by reference).
        *args, **kwargs
            Its arguments (pickled); a :class:`Kept` argument (positional or keyword) is replaced by
            the value kept in the worker.
        keep : str, optional
            Also keep the result in the worker under this name (for later jobs' ``Kept``).

        Returns
        -------
        int
        """
        ticket = self._next
        self._next += 1
        if keep is not None:
            self._keeps.add(ticket)
        if self.proc is None:
            self._pending.append((ticket, fn, args, kwargs, keep))
            return ticket
        try:
            self.conn.send(("run", ticket, (fn, args, kwargs, keep)))
        except (BrokenPipeError, ConnectionResetError, EOFError):
            self._results[ticket] = (False, self._ended(), [])
        except Exception as exc:  # noqa: BLE001 - e.g. an argument that does not pickle (nothing was sent)
            self._results[ticket] = (False, f"job {ticket} could not be sent to the worker: {_describe(exc)}", [])
        return ticket

    def result(self, ticket: int) -> Any:
        """The result of job ``ticket`` (waits for it).

        Parameters
        ----------
        ticket : int
            From :meth:`submit`.

        Raises
        ------
        WorkerError
            The job raised (the message holds the worker's traceback), or the worker ended.
        KeyboardInterrupt
            The worker was ended by an interrupt.
        """
        if ticket in self._taken:
            raise WorkerError(f"job {ticket} was taken back (steal): the caller computes it")
        if ticket in self._results:
            ok, value, caught = self._results.pop(ticket)
        elif self.proc is None:
            while self._pending and self._pending[0][0] <= ticket:
                t, fn, args, kwargs, keep = self._pending.pop(0)
                self._results[t] = self._run(fn, args, kwargs, keep)
            ok, value, caught = self._results.pop(ticket)
        else:
            try:
                self.conn.send(("get", ticket, None))
                ok, value, caught = self.conn.recv()
            except (BrokenPipeError, ConnectionResetError, EOFError):
                ok, value, caught = False, self._ended(), []
        for message, category, filename, lineno in caught:
            warnings.warn_explicit(message, category, filename, lineno)
        if not ok:
            raise WorkerError(value)
        return value

    def steal(self, ticket: int) -> bool:
        """Take job ``ticket`` back if the worker has not started it; the caller then computes it.

        Parameters
        ----------
        ticket : int
            From :meth:`submit`, not asked for with :meth:`result` yet.

        Returns
        -------
        bool
            ``True``: the job will never run in the worker (do not ask for its result); ``False``:
            it runs or ran there (ask :meth:`result` as usual). A job whose result is kept for
            later jobs (``keep=``) is never taken back.
        """
        if ticket in self._keeps or ticket in self._results:
            return False
        if self.proc is None:
            for k, job in enumerate(self._pending):
                if job[0] == ticket:
                    del self._pending[k]
                    self._taken.add(ticket)
                    return True
            return False
        if self._lock is None or not 0 <= ticket < STEALABLE:
            return False
        with self._lock:
            if self._state[ticket] != _QUEUED:
                return False
            self._state[ticket] = _TAKEN
        self._taken.add(ticket)
        return True

    def _starts(self, ticket: int) -> bool:
        """Worker side, before running job ``ticket``: False if the parent took it back."""
        if self._lock is None or not 0 <= ticket < STEALABLE:
            return True
        with self._lock:
            if self._state[ticket] == _TAKEN:
                return False
            self._state[ticket] = _STARTED
        return True

    def close(self) -> None:
        """Let the worker finish and end (jobs whose results were not asked for are dropped)."""
        if self.proc is not None:
            try:
                self.conn.send(None)
            except (BrokenPipeError, ConnectionResetError, EOFError):
                pass
            self.proc.join()
            self.conn.close()
            self.proc = None
        self._pending.clear()

    def cancel(self) -> None:
        """Stop the worker now (if it still runs) and release the pipe."""
        if self.proc is not None:
            if self.proc.is_alive():
                self.proc.terminate()
            self.proc.join()
            self.conn.close()
            self.proc = None
        self._pending.clear()

    def __enter__(self) -> Worker:
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        if exc_type is None:
            self.close()
        else:
            self.cancel()
        return False

    def _ended(self) -> str:
        self.proc.join()
        code = self.proc.exitcode
        if code in (-signal.SIGINT, 130):
            raise KeyboardInterrupt
        return f"the worker process ended (exit status {code})"

    # ------------------------------------------------------------------ worker side

    def _run(self, fn: Callable, args: tuple, kwargs: dict, keep: str | None) -> tuple[bool, Any, list]:
        """Run one job: (ok, result or error text, warnings it raised in the worker)."""
        caught: list = []
        try:
            args = tuple(self._store[a.name] if isinstance(a, Kept) else a for a in args)
            kwargs = {k: self._store[v.name] if isinstance(v, Kept) else v for k, v in kwargs.items()}
            if not self._in_worker:  # serially: the warnings reach this process's own handling
                value = fn(*args, **kwargs)
            else:  # in the worker: they go back with the result (the parent shows them as its own)
                with warnings.catch_warnings(record=True) as rec:
                    value = fn(*args, **kwargs)
                caught = [(str(w.message), w.category, w.filename, w.lineno) for w in rec]
        except Exception as exc:  # noqa: BLE001 - reported to the parent, which decides
            return False, _describe(exc), caught
        if keep is not None:
            self._store[keep] = value
        return True, value, caught

    def _serve(self, conn) -> None:
        """Body of the forked process: run jobs in order, send a result when asked for it.

        Every message already in the pipe is read before the next job starts, so a result that is
        ready goes back at once even when more jobs were queued behind it (the parent waits for
        it meanwhile); the jobs themselves still run one after the other in the order sent.
        """
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C goes to the whole group: the parent handles it
        signal.signal(signal.SIGTERM, signal.SIG_DFL)  # cancel() ends the worker without a traceback
        _restore(None)
        self.conn, self._in_worker = None, True
        queue: list[tuple[int, tuple]] = []  # jobs received, not run yet (in order)
        asked: list[int] = []  # tickets the parent waits for (at most one: it waits for each answer)
        closing = False
        try:
            while True:
                while not closing and (not queue or conn.poll()):  # block only when nothing is left to run
                    msg = conn.recv()
                    if msg is None:
                        closing = True  # close(): the jobs already sent still run, then the worker ends
                        break
                    kind, ticket, payload = msg
                    if kind == "run":
                        queue.append((ticket, payload))
                    else:
                        asked.append(ticket)
                    self._answer(conn, asked, queue)
                if not queue:
                    break
                ticket, payload = queue.pop(0)
                if not self._starts(ticket):  # taken back by the parent (steal): it computes it
                    self._results[ticket] = (False, f"job {ticket} was taken back (steal)", [])
                    self._answer(conn, asked, queue)
                    continue
                self._results[ticket] = self._run(*payload)
                self._answer(conn, asked, queue)
        except (EOFError, BrokenPipeError, ConnectionResetError, KeyboardInterrupt):
            pass  # the parent is gone or gave up: end quietly
        os._exit(0)

    def _answer(self, conn, asked: list[int], queue: list) -> None:
        """Send the result of every asked-for ticket that is done (or that no queued job will make)."""
        while asked:
            ticket = asked[0]
            if ticket not in self._results and any(t == ticket for t, _ in queue):
                return  # not run yet: answered when it is
            asked.pop(0)
            ok, value, caught = self._results.pop(ticket, (False, f"no job {ticket} in the worker", []))
            try:
                conn.send((ok, value, caught))
            except (BrokenPipeError, ConnectionResetError):
                raise
            except Exception as exc:  # noqa: BLE001 - e.g. a result that does not pickle
                conn.send((False, f"the result of job {ticket} could not be sent back: {_describe(exc)}", caught))


def _block() -> set | None:
    try:
        return signal.pthread_sigmask(signal.SIG_BLOCK, _HELD)
    except (AttributeError, ValueError, OSError):  # pragma: no cover - non-POSIX
        return None


def _restore(previous) -> None:
    try:
        if previous is None:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, _HELD)
        else:
            signal.pthread_sigmask(signal.SIG_SETMASK, previous)
    except (AttributeError, ValueError, OSError):  # pragma: no cover
        pass
