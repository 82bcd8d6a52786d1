"""Scale-out: map a pure chunk function over chunk descriptors, in-process or on a Dask cluster.

:func:`run_chunks` is the one executor of auvcli's batch studies. A *chunk function*
``fn(chunk, shared)`` is pure: its result depends only on the chunk descriptor (e.g. a range of
sample indices) and on the ``shared`` object (specs, design; sent to every worker once). The
results are yielded **in chunk order** whatever order they arrive in, so a reduction that
concatenates them gives the same bytes for any number of workers and any chunk size.

Executors
---------
- in-process (default): a plain loop over the chunks; Dask is not imported.
- ``workers=N``: a ``distributed.LocalCluster`` of N worker processes with one thread each,
  started for the call and closed afterwards.
- ``scheduler="tcp://host:port"``: an existing cluster (``distributed.Client(address)``).
- ``client=``: an already connected ``distributed.Client`` (kept open; tests reuse one).

On a cluster the chunks are submitted as futures, at most :data:`IN_FLIGHT_PER_WORKER` per worker
ahead of the next chunk to yield (so the memory held does not grow with the number of chunks), and
collected with ``distributed.as_completed``; results that arrive early wait in a buffer until their
predecessors are in.

Faults
------
- A worker that dies mid-run: the scheduler reschedules its chunks on the other workers (a
  chunk function is pure, so the result is the same). A chunk that kills workers repeatedly
  (Dask's ``allowed-failures``) ends the run with :class:`DistributedError` (exit 1), and so do
  chunks the cluster cancels (every worker gone: the shared inputs were lost with them).
- A scheduler that does not answer within ``timeout_s``, or a cluster without workers:
  :class:`auvcli.errors.UsageError` (exit 2), one line.
- Workers without auvcli, or with a different auvcli (version or source fingerprint): one-line
  :class:`auvcli.errors.UsageError` before any work is submitted.
- Ctrl-C (KeyboardInterrupt, also SIGTERM inside :class:`auvcli.output.folder.OutputDir`) or leaving
  the generator early: the outstanding futures are cancelled and a cluster started here is
  closed; nothing is written by this module.
"""

from __future__ import annotations

import dataclasses
import hashlib
import logging
import math
import time
import uuid
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import CancelledError
from pathlib import Path
from typing import Any

from auvcli.errors import AuvcliError, UsageError

#: Seconds to wait for a scheduler to answer / workers to appear (default of ``timeout_s``).
DEFAULT_TIMEOUT_S = 10.0
#: Chunks submitted ahead per worker on a cluster (the rest wait on the client): results not yet
#: yielded, on the workers or in the client's buffer, are at most this many per worker.
IN_FLIGHT_PER_WORKER = 3
#: The optional dependency and how to get it.
INSTALL_HINT = "install auvcli[dask] (pip install 'auvcli[dask]')"


class DistributedError(AuvcliError):
    """The cluster could not finish the work (e.g. a chunk kept losing its worker); exit 1."""

    exit_code = 1


@dataclasses.dataclass(frozen=True)
class _Failure:
    """An auvcli error raised inside a chunk function, carried back as plain data."""

    exit_code: int
    message: str


def _call(fn: Callable[[Any, Any], Any], chunk: Any, shared: Any, delay_s: float) -> Any:
    """Worker-side wrapper: run one chunk (after an optional test delay)."""
    if delay_s > 0:
        time.sleep(delay_s)
    try:
        return fn(chunk, shared)
    except AuvcliError as exc:
        return _Failure(int(exc.exit_code), str(exc))


def _raise_if_failed(result: Any, index: int) -> Any:
    if isinstance(result, _Failure):
        err = AuvcliError(f"chunk {index}: {result.message}")
        err.exit_code = result.exit_code
        raise err
    return result


def code_fingerprint() -> str:
    """A short hash of this auvcli's source files (names and contents), to compare installs.

    Returns
    -------
    str
        12 hex digits.
    """
    root = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(b"\0")
        h.update(path.read_bytes())
        h.update(b"\0")
    return h.hexdigest()[:12]


def _make_probe() -> Callable[[], str]:
    """A probe (pickled by value: it needs nothing from auvcli to be loaded) that names a worker's auvcli."""

    def probe() -> str:
        try:
            import auvcli
            from auvcli.distributed import code_fingerprint as fp
        except Exception as exc:  # noqa: BLE001 - any import failure is the answer
            return f"missing ({type(exc).__name__}: {exc})"
        return f"{auvcli.__version__} (code {fp()})"

    return probe


def local_identity() -> str:
    """This process's auvcli as the probe reports it: ``"<version> (code <fingerprint>)"``.

    Returns
    -------
    str
    """
    import auvcli

    return f"{auvcli.__version__} (code {code_fingerprint()})"


def check_workers(client: Any, timeout_s: float = DEFAULT_TIMEOUT_S) -> int:
    """Wait for at least one worker and check that every worker runs this auvcli.

    Parameters
    ----------
    client : distributed.Client
        A connected client.
    timeout_s : float
        Seconds to wait for a first worker.

    Returns
    -------
    int
        Number of workers.

    Raises
    ------
    UsageError
        No worker within ``timeout_s``, or a worker without auvcli or with another one.
    """
    try:
        client.wait_for_workers(1, timeout=timeout_s)
    except (TimeoutError, OSError) as exc:
        where = getattr(getattr(client, "scheduler", None), "address", None) or "the scheduler"
        raise UsageError(f"cluster at {where}: no worker joined within {timeout_s:g} s "
                         f"({type(exc).__name__})") from None
    found = client.run(_make_probe(), on_error="return")
    mine = local_identity()
    for addr, ident in sorted(found.items()):
        if isinstance(ident, BaseException):
            raise UsageError(f"worker {addr}: version probe failed ({type(ident).__name__}: {ident}); "
                             f"the workers need auvcli {mine}")
        if ident != mine:
            raise UsageError(f"worker {addr}: auvcli {ident}, but this is auvcli {mine}; "
                             "install the same auvcli on every worker")
    return len(found)


def _import_distributed(option: str) -> Any:
    try:
        import distributed
    except ImportError:
        raise UsageError(f"{option} needs Dask: {INSTALL_HINT}") from None
    return distributed


def check_executor(workers: int | None, scheduler: str | None, timeout_s: float) -> None:
    """Validate the executor options (before any work): one-line :class:`UsageError` if bad.

    Parameters
    ----------
    workers : int or None
        ``--workers``: 1 .. 1024.
    scheduler : str or None
        ``--scheduler``: an address such as ``tcp://host:8786`` (not together with workers).
    timeout_s : float
        Finite and > 0.
    """
    if workers is not None and scheduler is not None:
        raise UsageError("--workers and --scheduler: give one of them, not both")
    if workers is not None and not 1 <= workers <= 1024:
        raise UsageError(f"--workers: value {workers} not allowed: must be 1 .. 1024")
    if scheduler is not None and (not scheduler.strip() or any(c.isspace() for c in scheduler)):
        raise UsageError(f"--scheduler: value {scheduler!r} not allowed: give an address such as tcp://host:8786")
    if not (math.isfinite(timeout_s) and timeout_s > 0):
        raise UsageError(f"--timeout-s: value {timeout_s!r} not allowed: must be a finite number > 0 (s)")
    if workers is not None:
        _import_distributed("--workers")
    if scheduler is not None:
        _import_distributed("--scheduler")
        check_address(scheduler)


def check_address(scheduler: str) -> None:
    """Refuse (one-line :class:`UsageError`) a ``--scheduler`` value that is not a Dask scheduler address.

    Read as Dask reads it (``scheme://host:port``, ``host:port`` meaning ``tcp://``), so a typo or
    the dashboard's ``http://`` address is refused at once instead of after a connection attempt.

    Parameters
    ----------
    scheduler : str
        The ``--scheduler`` value.

    Raises
    ------
    UsageError
        Unknown scheme, no host, or no port / a port outside 1 .. 65535.
    """
    from distributed.comm import get_address_host_port
    from distributed.comm.addressing import parse_address
    from distributed.comm.registry import backends

    def bad(why: str) -> UsageError:
        return UsageError(f"--scheduler: value {scheduler!r} not allowed: {why}; give the scheduler's address, "
                          "e.g. tcp://127.0.0.1:8786")

    scheme, sep, _ = scheduler.rpartition("://")
    if sep and scheme not in backends:
        extra = " (http:// is the dashboard's address, not the scheduler's)" if scheme in ("http", "https") else ""
        raise bad(f"unknown scheme {scheme + '://'!r}{extra}; known: " + ", ".join(f"{k}://" for k in sorted(backends)))
    scheme = parse_address(scheduler, strict=False)[0]
    if scheme not in ("tcp", "tls", "ws", "wss"):
        return
    try:
        host, port = get_address_host_port(scheduler)
    except ValueError as exc:
        raise bad("the port is not a number" if "int()" in str(exc) else " ".join(str(exc).split())) from None
    if not host:
        raise bad("no host")
    if not 1 <= int(port) <= 65535:
        raise bad(f"port {port} outside 1 .. 65535")


def _connect(workers: int | None, scheduler: str | None, timeout_s: float) -> tuple[Any, Any]:
    """A client (and the LocalCluster it owns, or None)."""
    distributed = _import_distributed("--workers" if workers is not None else "--scheduler")
    # Dask's own log lines (a worker lost, keys rescheduled) must not precede or follow the one line
    # of an error: every fault that matters ends the run as an exception here
    for name in ["distributed", *(n for n in list(logging.root.manager.loggerDict) if n.startswith("distributed."))]:
        logging.getLogger(name).setLevel(logging.CRITICAL)
    if scheduler is not None:
        try:
            client = distributed.Client(scheduler, timeout=timeout_s, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            msg = " ".join(str(exc).split())[:200]
            raise UsageError(f"--scheduler {scheduler}: no answer within {timeout_s:g} s ({msg})") from None
        return client, None
    cluster = distributed.LocalCluster(n_workers=int(workers), threads_per_worker=1, processes=True,
                                       dashboard_address="127.0.0.1:0", silence_logs=logging.CRITICAL)
    try:
        client = distributed.Client(cluster, timeout=timeout_s, set_as_default=False)
    except BaseException:
        cluster.close()
        raise
    return client, cluster


def chunk_ranges(n: int, chunk_size: int) -> list[tuple[int, int]]:
    """``(start, stop)`` of consecutive chunks of at most ``chunk_size`` (>= 1) of ``n`` items (samples,
    speeds, points) covering ``0 .. n - 1``."""
    if chunk_size < 1:
        raise ValueError(f"chunk_size must be >= 1, got {chunk_size}")
    return [(lo, min(lo + chunk_size, n)) for lo in range(0, n, chunk_size)]


@dataclasses.dataclass(frozen=True)
class Executor:
    """Where a study's chunks run and how big they are: the scale-out options every study shares.

    In-process by default; ``workers``, ``scheduler`` or ``client`` put the chunks on a Dask
    cluster: the arguments of :func:`run_chunks` (``timeout_s`` None: :data:`DEFAULT_TIMEOUT_S`).
    ``chunk_size``: work items (samples, speeds, points) per chunk, None: the study's own
    default. The result of a study does not depend on any of them.
    """

    chunk_size: int | None = None
    workers: int | None = None
    scheduler: str | None = None
    client: Any = None
    timeout_s: float | None = None
    chunk_delay_s: float = 0.0

    @property
    def local(self) -> bool:
        """The chunks run in this process (no cluster asked for)."""
        return self.client is None and self.workers is None and self.scheduler is None

    def ranges(self, n: int, default: int) -> list[tuple[int, int]]:
        """``(start, stop)`` chunks of ``n`` items, :attr:`chunk_size` each (``default`` when unset)."""
        return chunk_ranges(n, default if self.chunk_size is None else int(self.chunk_size))

    def map(self, fn: Callable[[Any, Any], Any], chunks: Sequence[Any], *, shared: Any = None,
            progress: Callable[[float, float], None] | None = None,
            weights: Sequence[float] | None = None) -> Iterator[Any]:
        """:func:`run_chunks` of ``fn`` over ``chunks`` on this executor (results in chunk order)."""
        return run_chunks(fn, chunks, shared=shared, workers=self.workers, scheduler=self.scheduler,
                          client=self.client, timeout_s=DEFAULT_TIMEOUT_S if self.timeout_s is None else self.timeout_s,
                          progress=progress, weights=weights, chunk_delay_s=self.chunk_delay_s)


def run_chunks(
    fn: Callable[[Any, Any], Any], chunks: Sequence[Any], *, shared: Any = None, workers: int | None = None,
    scheduler: str | None = None, client: Any = None, timeout_s: float = DEFAULT_TIMEOUT_S,
    progress: Callable[[float, float], None] | None = None, weights: Sequence[float] | None = None,
    chunk_delay_s: float = 0.0,
) -> Iterator[Any]:
    """Yield ``fn(chunk, shared)`` for every chunk, in chunk order, computed where asked.

    Parameters
    ----------
    fn : callable
        Pure chunk function ``fn(chunk, shared) -> result`` (importable on the workers: a
        module-level function of auvcli).
    chunks : sequence
        Chunk descriptors (small, picklable: e.g. ``(start, stop)`` index ranges).
    shared : object, optional
        Passed to every call; sent to each worker once (``Client.scatter``).
    workers : int, optional
        Start a ``LocalCluster`` of this many single-threaded worker processes.
    scheduler : str, optional
        Address of an existing Dask scheduler.
    client : distributed.Client, optional
        Use this connected client (not closed here).
    timeout_s : float
        Seconds to wait for the scheduler to answer and for a first worker.
    progress : callable, optional
        ``progress(done, total)`` after each chunk, in units of ``weights``.
    weights : sequence of float, optional
        Work per chunk for ``progress`` (default 1 each).
    chunk_delay_s : float
        Testing aid: each chunk sleeps this long first (so a fault can land mid-run).

    Yields
    ------
    object
        The results, in the order of ``chunks``.

    Raises
    ------
    UsageError
        Dask missing, scheduler silent, no workers, or workers with another auvcli (exit 2).
    DistributedError
        A chunk could not be computed (its workers kept dying) (exit 1).
    """
    chunks = list(chunks)
    w = [1.0] * len(chunks) if weights is None else [float(x) for x in weights]
    if len(w) != len(chunks):
        raise ValueError(f"run_chunks: {len(w)} weights for {len(chunks)} chunks")
    total = float(sum(w))
    report = progress or (lambda done, tot: None)
    if client is None and workers is None and scheduler is None:
        done = 0.0
        for i, c in enumerate(chunks):
            yield _raise_if_failed(_call(fn, c, shared, chunk_delay_s), i)
            done += w[i]
            report(done, total)
        return
    yield from _run_on_cluster(fn, chunks, shared, w, total, report, workers, scheduler, client, timeout_s,
                               chunk_delay_s)


def _run_on_cluster(fn, chunks, shared, w, total, report, workers, scheduler, client, timeout_s,
                    chunk_delay_s) -> Iterator[Any]:
    """The Dask path of :func:`run_chunks`."""
    import distributed

    own_client, cluster = None, None
    if client is None:
        client, cluster = _connect(workers, scheduler, timeout_s)
        own_client = client
    futures: list = []
    try:
        window = IN_FLIGHT_PER_WORKER * check_workers(client, timeout_s)
        shared_f = client.scatter([shared], broadcast=True, hash=False)[0]
        tag = uuid.uuid4().hex[:8]
        index: dict = {}
        flying = distributed.as_completed([], loop=client.loop)

        def submit_upto(stop: int) -> None:  # chunks nxt .. nxt + window - 1 at most: flat memory for any count
            for i in range(len(futures), min(stop, len(chunks))):
                f = client.submit(_call, fn, chunks[i], shared_f, chunk_delay_s, key=f"auvcli-chunk-{tag}-{i}",
                                  pure=False)
                futures.append(f)
                index[f.key] = i
                flying.add(f)

        ready: dict[int, Any] = {}
        nxt, done = 0, 0.0
        submit_upto(window)
        for fut in flying:
            i = index[fut.key]
            try:
                ready[i] = fut.result()
            except distributed.KilledWorker as exc:
                raise DistributedError(f"chunk {i}: its workers kept dying ({exc}); the run was stopped") from None
            except CancelledError as exc:  # e.g. every worker gone: the scattered inputs were lost with them
                why = " ".join(str(getattr(exc, "reason", "") or "unknown").split())
                raise DistributedError(f"chunk {i}: cancelled by the cluster (reason: {why}); its workers "
                                       "were lost, with the inputs they held; the run was stopped") from None
            fut.release()
            done += w[i]
            report(done, total)
            while nxt in ready:
                yield _raise_if_failed(ready.pop(nxt), nxt)
                nxt += 1
            submit_upto(nxt + window)  # chunk nxt is in flight until it is yielded: the loop goes on
    finally:
        pending = [f for f in futures if not f.done()]
        if pending:
            try:
                client.cancel(pending, force=True)
            except Exception:  # noqa: BLE001 - best effort while shutting down
                pass
        if own_client is not None:
            own_client.close()
        if cluster is not None:
            cluster.close()
