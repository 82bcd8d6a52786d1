"""The one Monte Carlo: random vehicles flown in chunks of samples on any loop builder.

Every Monte Carlo of auvcli (the yaw autopilot of ``auvcli montecarlo``, the coupled yaw +
depth autopilot of ``--autopilot coupled``) is this pipeline over a *flight*, the object that
builds and flies the closed loops of a chunk of samples (:class:`auvcli.montecarlo.run.YawFlight`,
:class:`auvcli.autopilot.montecarlo.CoupledFlight`):

1. ``plan``: on the caller's machine, the nominal design of the flight (once) and the concrete
   plant backend (:func:`make_plan` for the yaw flight, :func:`plan_flight` for any).
2. :func:`run_chunk` (pure; runs on a worker): draw samples ``start .. stop - 1`` (each from its
   own random stream, :func:`auvcli.montecarlo.sampling.draw`), the one per-sample trim
   (:func:`auvcli.montecarlo.run.trim_samples`), fly them under every law of the flight
   (``flight.fly``), return the factor table and per-sample metric arrays.
3. :func:`reduce_chunks`: concatenate in sample order and rebuild the samples from the factors
   (the same arithmetic as the draw); ``flight.result`` applies the success rule of its
   manoeuvre kind (:mod:`auvcli.montecarlo.success`) and builds the result. Or, for any number
   of samples in flat memory, :func:`auvcli.montecarlo.stream.reduce_streamed` (what the CLI
   uses): each chunk's per-sample rows written as it comes, only what the summary reads kept
   (``flight.digest``). A chunk's models are released when it ends; the chunks are consumed
   one at a time as they come (on a cluster, a few per worker in flight).

The chunks are mapped by :func:`auvcli.distributed.run_chunks` (an
:class:`auvcli.distributed.Executor`: in-process or on a Dask cluster). Because a sample's draws
depend only on (seed, sample index), a run does not depend on the other runs of its batch, the
trim of a sample does not depend on its chunk, and every chunk uses the same concrete plant
backend, the result is byte-identical for any chunk size and any number of workers.
"""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Callable, Iterable, Iterator
from typing import Any, Protocol

import numpy as np
import pandas as pd

from auvcli.control.design_stage import design_at_speeds
from auvcli.control.spec import DesignSpec
from auvcli.distributed import Executor
from auvcli.montecarlo.run import CHUNK, LAWS, MonteCarloResult, YawFlight, baseline_gains, trim_samples
from auvcli.montecarlo.sampling import Samples, draw, from_factors
from auvcli.montecarlo.spec import MonteCarloSection
from auvcli.trim import TrimPoint
from auvcli.vehicle.params import VehicleParams

#: Default samples per chunk (3 runs each: eight engine calls of ``CHUNK`` runs).
DEFAULT_CHUNK_SIZE = 1024
#: Largest accepted chunk size.
MAX_CHUNK_SIZE = 1_000_000


class Flight(Protocol):
    """What the Monte Carlo needs of a loop builder (the yaw autopilot, the coupled autopilot, ...).

    Attributes
    ----------
    laws : tuple of str
        The laws flown on the same samples, in report order.
    trim : TrimPoint
        The nominal design's trim at the Monte Carlo speed (one row).
    batch : int or None
        Runs per engine call (None: all runs of a chunk in one call); the plant backend is
        resolved for ``min(runs, batch)`` runs.
    """

    laws: tuple[str, ...]
    trim: TrimPoint
    batch: int | None

    def fly(self, samples: Samples, x_trim: np.ndarray, u_trim: np.ndarray, *, backend: str,
            index0: int) -> dict:
        """``metrics[law][key]`` -> ndarray (n,) of the samples flown from their trims."""

    def result(self, plan: Plan, samples: Samples, metrics: dict, trim_source: str, residual: float) -> Any:
        """The study's result from every sample's metrics (with the success of each run)."""

    def digest(self, plan: Plan) -> Any:
        """What a streamed reduction keeps (an :class:`auvcli.montecarlo.stream.Digest`)."""


@dataclasses.dataclass(frozen=True)
class Plan:
    """What every chunk needs (computed once, sent to each worker once).

    Attributes
    ----------
    nominal : VehicleParams
        Single-vehicle nominal parameters.
    spec : MonteCarloSection
        The Monte Carlo settings.
    flight : Flight
        Builds and flies the loops of a chunk (its nominal design included).
    backend : str
        Concrete plant backend (numpy or numba), the same for every chunk.
    threads : int or None
        numba threads per worker.
    """

    nominal: VehicleParams
    spec: MonteCarloSection
    flight: Any
    backend: str
    threads: int | None


@dataclasses.dataclass(frozen=True)
class ChunkResult:
    """The per-sample results of samples ``start .. start + len(factors) - 1``.

    Attributes
    ----------
    start : int
        Index of the first sample.
    factors : pandas.DataFrame
        The draw of each sample (see :func:`auvcli.montecarlo.sampling.draw`).
    metrics : dict
        ``metrics[law][key]`` -> ndarray (m,).
    trimmed : int
        Samples trimmed on their own (nominal trim not an equilibrium).
    residual : float
        Largest |x_dot| of the nominal trim over the chunk's samples.
    """

    start: int
    factors: pd.DataFrame
    metrics: dict
    trimmed: int
    residual: float


def plan_flight(params: VehicleParams, spec: MonteCarloSection, flight: Flight, *, backend: str = "auto",
                threads: int | None = 1) -> Plan:
    """The plan of a Monte Carlo of ``flight``: the plant backend resolved once for all chunks.

    Parameters
    ----------
    params : VehicleParams
        The nominal vehicle (single set).
    spec : MonteCarloSection
        The Monte Carlo settings.
    flight : Flight
        The loop builder with its nominal design.
    backend : {"auto", "numpy", "numba"}
        Plant derivative; resolved here for the runs of one engine call.
    threads : int or None
        numba threads per worker.
    """
    from auvcli.vehicle.plant import resolve_backend

    runs = len(flight.laws) * spec.samples
    return Plan(params, spec, flight, resolve_backend(backend, runs if flight.batch is None else
                                                      min(runs, flight.batch)), threads)


def make_plan(params, design: DesignSpec, spec: MonteCarloSection, manoeuvre, *, backend: str = "auto",
              threads: int | None = 1, users: dict | None = None) -> Plan:
    """The plan of the yaw autopilot's Monte Carlo: the design on the nominal model and the baseline.

    Parameters
    ----------
    params : VehicleParams
        The nominal vehicle (single set).
    design : DesignSpec
        The design of the controller under test.
    spec : MonteCarloSection
        The Monte Carlo settings.
    manoeuvre : SimulationSection
        The manoeuvre every sample flies.
    backend : {"auto", "numpy", "numba"}
        Plant derivative; resolved here once.
    threads : int or None
        numba threads per worker.
    users : dict, optional
        Name -> a user's yaw law, flown after the three laws on the same samples (:mod:`auvcli.montecarlo.users`).

    Returns
    -------
    Plan
    """
    des = design_at_speeds(params, [spec.speed], design)
    p_design = [p for p in des.law.poles.tolist() if abs(p) > 1e-12]
    baseline = baseline_gains(des.law.A[0], des.law.b[0], (*p_design, *spec.baseline_heading_poles))
    return plan_flight(params, spec, YawFlight(des, manoeuvre, baseline, users or {}), backend=backend,
                       threads=threads)


def run_chunk(bounds: tuple[int, int], plan: Plan) -> ChunkResult:
    """Draw and fly samples ``bounds[0] .. bounds[1] - 1`` (pure: the same bounds and plan, the same result).

    Parameters
    ----------
    bounds : (int, int)
        ``(start, stop)`` sample indices.
    plan : Plan
        The shared flight and settings.

    Returns
    -------
    ChunkResult
    """
    from auvcli.simulate.blocks.plant import release_packed
    from auvcli.vehicle.models import compile_model
    from auvcli.vehicle.plant import numba_threads

    start, stop = int(bounds[0]), int(bounds[1])
    samples = draw(plan.nominal, plan.spec, n=stop - start, start=start)
    model = compile_model(samples.params)
    x_trim, u_trim, trimmed, residual = trim_samples(samples, plan.flight.trim, plan.spec.speed, model)
    try:
        with numba_threads(plan.threads):
            metrics = plan.flight.fly(samples, x_trim, u_trim, backend=plan.backend, index0=start)
    finally:
        release_packed()  # the chunk's models (and their packed parameter rows) go with the chunk
    return ChunkResult(start, samples.factors, metrics, trimmed, residual)


def in_order(parts: Iterable[ChunkResult], who: str) -> Iterator[ChunkResult]:
    """``parts`` checked to be consecutive chunks from sample 0 (``ValueError`` naming ``who`` if not)."""
    expect = 0
    for p in parts:
        if p.start != expect:
            raise ValueError(f"{who}: chunk starting at {p.start} where {expect} was expected")
        expect += len(p.factors)
        yield p


def reduce_chunks(plan: Plan, parts: Iterable[ChunkResult]) -> Any:
    """Concatenate chunk results (in sample order) into the flight's result (every sample's factors kept).

    Parameters
    ----------
    plan : Plan
        The plan the chunks were computed with.
    parts : iterable of ChunkResult
        Consecutive chunks covering samples ``0 .. n - 1``, in order.

    Returns
    -------
    MonteCarloResult or the flight's result type
    """
    parts = list(in_order(parts, "reduce_chunks"))
    factors = pd.concat([p.factors for p in parts], ignore_index=True)
    samples = from_factors(plan.nominal, factors, plan.spec.seed)
    metrics = {law: {k: np.concatenate([p.metrics[law][k] for p in parts]) for k in parts[0].metrics[law]}
               for law in plan.flight.laws}
    trimmed = sum(p.trimmed for p in parts)
    residual = max(p.residual for p in parts)
    return plan.flight.result(plan, samples, metrics, "per-sample" if trimmed else "nominal", residual)


def run_plan(plan: Plan, *, executor: Executor | None = None,
             on_progress: Callable[[str, int, int], None] | None = None,
             reduce: Callable[[Plan, Iterable[ChunkResult]], Any] = reduce_chunks) -> Any:
    """Fly a planned Monte Carlo in chunks of samples (in-process or on a Dask cluster) and reduce it.

    Parameters
    ----------
    plan : Plan
        From :func:`plan_flight` or :func:`make_plan`.
    executor : auvcli.distributed.Executor, optional
        Where the chunks run and their size (default: in-process, :data:`DEFAULT_CHUNK_SIZE`
        samples per chunk); the result does not depend on it.
    on_progress : callable, optional
        ``on_progress("simulate", done, total)``: simulated runs so far.
    reduce : callable
        ``reduce(plan, parts)`` of the chunk results as they come, in sample order:
        :func:`reduce_chunks` (keeps every sample) or
        :func:`auvcli.montecarlo.stream.reduce_streamed` (writes the per-sample table as it comes).

    Returns
    -------
    The flight's result (:class:`MonteCarloResult` for the yaw flight)
    """
    ex = executor or Executor()
    report = on_progress or (lambda stage, done, total: None)
    laws = len(plan.flight.laws)
    total = laws * plan.spec.samples
    ranges = ex.ranges(plan.spec.samples, DEFAULT_CHUNK_SIZE)
    report("simulate", 0, total)
    parts = ex.map(run_chunk, ranges, shared=plan, progress=lambda done, tot: report("simulate", int(done), total),
                   weights=[laws * (b - a) for a, b in ranges])
    with contextlib.closing(parts):  # stopped early (an error, Ctrl-C): outstanding chunks are cancelled
        return reduce(plan, parts)


def run_montecarlo_chunked(
    params, design: DesignSpec, spec: MonteCarloSection, manoeuvre, *, executor: Executor | None = None,
    on_progress: Callable[[str, int, int], None] | None = None, backend: str = "auto", threads: int | None = 1,
    reduce: Callable[[Plan, Iterable[ChunkResult]], Any] = reduce_chunks, users: dict | None = None,
) -> MonteCarloResult:
    """Run the yaw autopilot's Monte Carlo in chunks of samples, in-process or on a Dask cluster.

    Parameters
    ----------
    params : VehicleParams
        The nominal vehicle (single set).
    design : DesignSpec
        The design of the controller under test (on the nominal model at ``spec.speed``).
    spec : MonteCarloSection
        Samples, seed, speed, law under test, uncertainty, success criteria.
    manoeuvre : SimulationSection
        The manoeuvre every sample flies.
    executor : auvcli.distributed.Executor, optional
        Where the chunks run and their size (default: in-process, :data:`DEFAULT_CHUNK_SIZE`
        samples per chunk); the result does not depend on it.
    on_progress : callable, optional
        ``on_progress(stage, done, total)``: stage name and simulated runs so far.
    backend : {"auto", "numpy", "numba"}
        Plant derivative (see :mod:`auvcli.vehicle.plant`).
    threads : int or None
        numba threads per chunk (None: numba's default).
    reduce : callable
        How the chunk results are reduced (see :func:`run_plan`).
    users : dict, optional
        Name -> a user's yaw law (:class:`~auvcli.control.user_laws.UserLaw`), flown after sign, tanh and linear.

    Returns
    -------
    MonteCarloResult
    """
    report = on_progress or (lambda stage, done, total: None)
    report("design", 0, len(LAWS) * spec.samples)
    plan = make_plan(params, design, spec, manoeuvre, backend=backend, threads=threads, users=users)
    return run_plan(plan, executor=executor, on_progress=report, reduce=reduce)


__all__ = ["CHUNK", "DEFAULT_CHUNK_SIZE", "MAX_CHUNK_SIZE", "ChunkResult", "Flight", "Plan", "in_order",
           "make_plan", "plan_flight", "reduce_chunks", "run_chunk", "run_montecarlo_chunked", "run_plan"]
