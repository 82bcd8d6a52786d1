"""The Monte Carlo stage split into chunks of samples: per-chunk compute and an ordered reduction.

:func:`run_montecarlo_chunked` computes what :func:`auvcli.montecarlo.run.run_montecarlo`
computes, with the samples split into chunks of ``chunk_size`` (each chunk one batch of
engine calls), mapped by :func:`auvcli.distributed.run_chunks` in-process or on a Dask
cluster:

1. ``plan``: on the caller's machine, the nominal design and the linear baseline gains (once).
2. :func:`run_chunk` (pure; runs on a worker): draw samples ``start .. stop - 1`` (each from its
   own random stream, :func:`auvcli.montecarlo.sampling.draw`), check the nominal trim on each,
   fly them under every law (:func:`auvcli.montecarlo.run.fly_samples`), return the factor
   table and per-sample metric arrays.
3. :func:`reduce_chunks`: concatenate in sample order and rebuild the samples from the
   factors (the same arithmetic as the draw), giving a :class:`MonteCarloResult`.

Because a sample's draws depend only on (seed, sample index), a run does not depend on the
other runs of its batch, and every chunk uses the same concrete plant backend, the result is
byte-identical for any chunk size and any number of workers, and equal to ``run_montecarlo``.

Trim: a sample whose nominal-trim residual exceeds
:data:`auvcli.montecarlo.run.TRIM_RESIDUAL_TOL` is trimmed on its own (so the answer does not
depend on its chunk), where ``run_montecarlo`` trims all samples together; with the shipped
perturbation groups this never happens (the residual is ~1e-20).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np
import pandas as pd

from auvcli.control.design_stage import DesignResult, design_at_speeds
from auvcli.control.spec import DesignSpec
from auvcli.distributed import Executor
from auvcli.montecarlo.run import (
    CHUNK,
    LAWS,
    TRIM_RESIDUAL_TOL,
    MonteCarloResult,
    baseline_gains,
    fly_samples,
    success_of,
)
from auvcli.montecarlo.sampling import draw, from_factors
from auvcli.montecarlo.spec import MonteCarloSection
from auvcli.vehicle.params import VehicleParams

#: Default samples per chunk (3 runs each: about two engine calls of ``CHUNK`` runs).
DEFAULT_CHUNK_SIZE = 1024
#: Largest accepted chunk size.
MAX_CHUNK_SIZE = 1_000_000


@dataclasses.dataclass(frozen=True)
class Plan:
    """What every chunk needs (computed once, sent to each worker once).

    Attributes
    ----------
    nominal : VehicleParams
        Single-vehicle nominal parameters.
    spec : MonteCarloSection
        The Monte Carlo settings.
    design : DesignResult
        The nominal design (one speed).
    manoeuvre : SimulationSection
        The manoeuvre flown.
    baseline : (ndarray (3,), float)
        Gains K_lin and k_i of the linear baseline.
    backend : str
        Concrete plant backend (numpy or numba), the same for every chunk.
    threads : int or None
        numba threads per worker.
    """

    nominal: VehicleParams
    spec: MonteCarloSection
    design: DesignResult
    manoeuvre: Any
    baseline: tuple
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


def make_plan(params, design: DesignSpec, spec: MonteCarloSection, manoeuvre, *, backend: str = "auto",
              threads: int | None = 1) -> Plan:
    """Design on the nominal model and fix everything the chunks share (mirrors ``run_montecarlo``).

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

    Returns
    -------
    Plan
    """
    from auvcli.vehicle.plant import resolve_backend

    des = design_at_speeds(params, [spec.speed], design)
    man = manoeuvre
    p_design = [p for p in des.law.poles.tolist() if abs(p) > 1e-12]
    baseline = baseline_gains(des.law.A[0], des.law.b[0], (*p_design, *spec.baseline_heading_poles))
    name = resolve_backend(backend, min(len(LAWS) * spec.samples, CHUNK))
    return Plan(params, spec, des, man, baseline, name, threads)


def _trim_each(samples, des: DesignResult, speed: float, model) -> tuple[np.ndarray, np.ndarray, int, float]:
    """Nominal trim per sample, and a trim of its own for each sample where it is not an equilibrium."""
    from auvcli.trim import trim

    n = len(samples)
    x = np.broadcast_to(des.trim.state[0], (n, 12)).copy()
    u = np.broadcast_to(des.trim.inputs[0], (n, 3)).copy()
    res = np.abs(model.derivative(x, u)[:, :6]).max(axis=1) if n else np.zeros(0)
    bad = np.flatnonzero(res > TRIM_RESIDUAL_TOL)
    for i in bad:
        tp = trim(samples.params.select([i]), np.array([speed]))
        x[i], u[i] = tp.state[0], tp.inputs[0]
    return x, u, int(bad.size), float(res.max()) if n else 0.0


def run_chunk(bounds: tuple[int, int], plan: Plan) -> ChunkResult:
    """Draw and fly samples ``bounds[0] .. bounds[1] - 1`` (pure: the same bounds and plan, the same result).

    Parameters
    ----------
    bounds : (int, int)
        ``(start, stop)`` sample indices.
    plan : Plan
        The shared design, manoeuvre and settings.

    Returns
    -------
    ChunkResult
    """
    from auvcli.vehicle.dynamics import compile_model
    from auvcli.vehicle.plant import numba_threads

    start, stop = int(bounds[0]), int(bounds[1])
    samples = draw(plan.nominal, plan.spec, n=stop - start, start=start)
    model = compile_model(samples.params)
    x_trim, u_trim, trimmed, residual = _trim_each(samples, plan.design, plan.spec.speed, model)
    with numba_threads(plan.threads):
        metrics = fly_samples(samples, plan.design, plan.manoeuvre, x_trim, u_trim, plan.baseline,
                              backend=plan.backend, index0=start)
    return ChunkResult(start, samples.factors, metrics, trimmed, residual)


def reduce_chunks(plan: Plan, parts: list[ChunkResult]) -> MonteCarloResult:
    """Concatenate chunk results (in sample order) into the :class:`MonteCarloResult`.

    Parameters
    ----------
    plan : Plan
        The plan the chunks were computed with.
    parts : list of ChunkResult
        Consecutive chunks covering samples ``0 .. n - 1``, in order.

    Returns
    -------
    MonteCarloResult
    """
    expect = 0
    for p in parts:
        if p.start != expect:
            raise ValueError(f"reduce_chunks: chunk starting at {p.start} where {expect} was expected")
        expect += len(p.factors)
    spec = plan.spec
    factors = pd.concat([p.factors for p in parts], ignore_index=True)
    samples = from_factors(plan.nominal, factors, spec.seed)
    metrics = {law: {k: np.concatenate([p.metrics[law][k] for p in parts]) for k in parts[0].metrics[law]}
               for law in LAWS}
    success = {law: success_of(metrics[law], spec) for law in LAWS}
    trimmed = sum(p.trimmed for p in parts)
    residual = max(p.residual for p in parts)
    return MonteCarloResult(spec, samples, plan.design, "per-sample" if trimmed else "nominal", residual,
                            metrics, success, plan.manoeuvre, plan.backend, plan.baseline)


def run_montecarlo_chunked(
    params, design: DesignSpec, spec: MonteCarloSection, manoeuvre, *, executor: Executor | None = None,
    on_progress: Callable[[str, int, int], None] | None = None, backend: str = "auto", threads: int | None = 1,
) -> MonteCarloResult:
    """Run the Monte Carlo study in chunks of samples, in-process or on a Dask cluster.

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
        Plant derivative.
    threads : int or None
        numba threads per chunk.

    Returns
    -------
    MonteCarloResult
    """
    ex = executor or Executor()
    report = on_progress or (lambda stage, done, total: None)
    total = len(LAWS) * spec.samples
    report("design", 0, total)
    plan = make_plan(params, design, spec, manoeuvre, backend=backend, threads=threads)
    ranges = ex.ranges(spec.samples, DEFAULT_CHUNK_SIZE)
    report("simulate", 0, total)
    parts = list(ex.map(run_chunk, ranges, shared=plan, progress=lambda done, tot: report("simulate", int(done), total),
                        weights=[len(LAWS) * (b - a) for a, b in ranges]))
    return reduce_chunks(plan, parts)
