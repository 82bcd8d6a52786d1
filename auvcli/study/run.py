"""The design study: design and fly every point, in chunks of points, in-process or on Dask.

1. :func:`make_plan` (on the caller's machine, once): the points table
   (:meth:`auvcli.study.spec.StudySection.points_table`), one batched trim and yaw-plane model
   at the distinct speeds (the trim is one least-squares problem whose last bits depend on its
   batch, so it is solved once for the whole study, never per chunk), and the Monte Carlo
   samples' factors.
2. :func:`study_chunk` (pure; runs on a worker): for points ``lo .. hi - 1``, the design
   (:func:`auvcli.control.design_stage.design_on`, i.e. :func:`auvcli.control.smc.design`)
   with the point's poles, eta (constant) and phi on the model of its speed; then ONE engine
   batch of every designed point x (the nominal vehicle + the Monte Carlo samples), flying
   the ``[simulation]`` manoeuvre, each sample from the Monte Carlo's per-sample trim
   (:func:`auvcli.montecarlo.run.trim_samples`) at the point's speed. The nominal run gives settling time, rudder total
   variation, overshoot ...; the samples give the success rate
   (:func:`auvcli.montecarlo.run.success_of`).
3. :func:`reduce_chunks`: concatenate the rows in point order and mark the Pareto front of
   (settling time min, rudder total variation min, Monte Carlo success max).

Infeasible points (no trim within the actuator limits, unreachable placement or S^T b = 0,
divergence of the nominal run, a nominal run that does not settle within the settling band by
its end) are rows with ``feasible = False`` and a ``reason``; they are never on the front.

Same answer however it is split: sample ``j`` is drawn from its own stream keyed by
(``mc_seed``, ``j``) (:func:`auvcli.montecarlo.sampling.draw`), the same samples for every
point (common random numbers, a fair comparison of designs); random points come from their
own streams; the engine's runs do not interact. So the table is byte-identical for any chunk
size and any number of workers.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pandas as pd

from auvcli.control.laws import DEFAULT_TUNING, LawDesign, LawTuning, check, design_law
from auvcli.control.smc import SlidingModeLaw, stack_laws
from auvcli.control.spec import DesignSpec, EtaRule
from auvcli.distributed import Executor
from auvcli.errors import InfeasibleError, UsageError
from auvcli.linearize import LinearModel, analytic_yaw, numeric
from auvcli.montecarlo.sampling import draw, from_factors
from auvcli.montecarlo.spec import MonteCarloSection
from auvcli.simulate.law_channels import wrap_loop
from auvcli.study.points import pareto_front
from auvcli.study.result import StudyResult
from auvcli.study.spec import POINT_COLUMNS, StudySection
from auvcli.trim import TrimPoint, trim
from auvcli.vehicle.params import VehicleParams

#: The Pareto objectives: column -> direction (the success only when there is a Monte Carlo).
OBJECTIVES = {"settling_time_s": "min", "rudder_total_variation_rad": "min", "mc_success_rate": "max"}
#: Nominal-run metrics kept in the table.
NOMINAL_KEYS = ("settling_time_s", "rudder_total_variation_rad", "overshoot_deg", "heading_error_final_deg",
                "saturation_fraction", "control_energy", "rudder_reversals", "diverged_time_s")
#: Default points per chunk.
DEFAULT_CHUNK_SIZE = 16
#: Runs per engine call inside a chunk (memory bound; the result does not depend on it).
RUNS_PER_CALL = 4096


@dataclasses.dataclass(frozen=True)
class StudyPlan:
    """What every chunk needs (computed once, sent to each worker once).

    Attributes
    ----------
    params : VehicleParams
        Nominal vehicle (single set).
    study : StudySection
    design : DesignSpec
        The ``[design]`` spec: model source and ``delta_f_bound`` of every point.
    manoeuvre : SimulationSection
    mc : MonteCarloSection
        Uncertainty and success criteria (samples = ``study.mc_samples``, seed = ``study.mc_seed``).
    switching : str
        Switching function flown (the ``[simulation]`` one).
    points : pandas.DataFrame
        The design inputs, one row per point.
    speed_index : ndarray of int (P,)
        Row of each point in ``speeds``.
    speeds : ndarray (S,)
        Distinct speeds, ascending.
    trim : TrimPoint
        Trim at ``speeds``.
    linear : LinearModel
        Yaw-plane design model at ``speeds``.
    factors : pandas.DataFrame
        Row 0 the nominal vehicle (factors 1, no current, no heading error), rows 1.. the samples.
    backend : str
        Concrete plant backend (the same for every chunk).
    """

    params: VehicleParams
    study: StudySection
    design: DesignSpec
    manoeuvre: Any
    mc: MonteCarloSection
    switching: str
    points: pd.DataFrame
    speed_index: np.ndarray
    speeds: np.ndarray
    trim: TrimPoint
    linear: LinearModel
    factors: pd.DataFrame
    backend: str
    law: str = "smc"
    tuning: LawTuning = DEFAULT_TUNING


def _nominal_factors(samples_factors: pd.DataFrame) -> pd.DataFrame:
    """The factor table of the nominal vehicle (one row, the columns of ``samples_factors``)."""
    row = {c: 1.0 for c in samples_factors.columns}
    for c in ("current_speed_mps", "current_direction_rad", "heading_error0_rad"):
        row[c] = 0.0
    return pd.DataFrame([row], columns=samples_factors.columns)


def make_plan(params: VehicleParams, study: StudySection, design: DesignSpec, manoeuvre,
              mc: MonteCarloSection, *, backend: str = "auto", law: str = "smc",
              tuning: LawTuning = DEFAULT_TUNING) -> StudyPlan:
    """Points, the trim and design models at the distinct speeds, and the Monte Carlo samples.

    Parameters
    ----------
    params : VehicleParams
        Nominal vehicle (single set).
    study : StudySection
        The points and Monte Carlo size.
    design : DesignSpec
        ``[design]``: model source (numeric or analytic) and ``delta_f_bound``.
    manoeuvre : SimulationSection
        The manoeuvre every point flies.
    mc : MonteCarloSection
        Uncertainty and success criteria (its ``samples``, ``seed``, ``speed`` are replaced).
    backend : {"auto", "numpy", "numba"}
        Plant derivative; resolved here once.
    law : str
        The yaw law of every point (:data:`auvcli.control.laws.SLIDING`; ``smc``: the paper's).
    tuning : LawTuning
        Its parameters (``ismc`` / ``sta``).

    Returns
    -------
    StudyPlan
    """
    from auvcli.vehicle.models import compile_model
    from auvcli.vehicle.plant import resolve_backend

    if design.model.not_sweepable:
        raise UsageError(f"design model {design.model.name!r} cannot be studied over speeds: "
                         f"{design.model.not_sweepable}")
    points = study.points_table()
    speeds, speed_index = np.unique(points["speed_mps"].to_numpy(float), return_inverse=True)
    model = compile_model(params)
    tp = trim(params, speeds, model=model, require_feasible=False)
    lm = analytic_yaw(params, speeds) if design.model.name == "analytic" else numeric(params, tp, model=model).yaw()
    mc = dataclasses.replace(mc, samples=max(int(study.mc_samples), 1), seed=int(study.mc_seed))
    sf = draw(params, mc, n=study.mc_samples).factors
    factors = pd.concat([_nominal_factors(sf), sf], ignore_index=True)
    name = resolve_backend(backend, min(len(points) * (1 + study.mc_samples), RUNS_PER_CALL))
    return StudyPlan(params, study, design, manoeuvre, mc, manoeuvre.switching, points,
                     np.asarray(speed_index, int).reshape(-1), speeds, tp, lm, factors, name, check(law), tuning)


def _rows(lm: LinearModel, k: int) -> LinearModel:
    return dataclasses.replace(lm, A=lm.A[k:k + 1], B=lm.B[k:k + 1], speed=lm.speed[k:k + 1])


def _design_point(plan: StudyPlan, i: int) -> tuple[SlidingModeLaw | None, str, LawDesign | None]:
    """The design of point ``i`` (or None and why not), and the law's (``plan.law`` other than smc)."""
    r = plan.points.iloc[i]
    k = int(plan.speed_index[i])
    if not plan.trim.feasible[k]:
        return None, f"no trim: {plan.trim.reason[k]}", None
    try:
        spec = DesignSpec(tuple(float(r[f"pole{j}"]) for j in (1, 2, 3)), EtaRule("constant", float(r["eta"])),
                          float(r["phi"]), plan.design.delta_f_bound, plan.design.model, "yaw", "[study] point")
        ld = design_law(plan.law, _rows(plan.linear, k), plan.trim.select([k]), spec, plan.tuning)
    except (InfeasibleError, UsageError) as exc:
        return None, f"design failed: {exc}", None
    law = ld.plane_law()
    if not (np.all(np.isfinite(law.K)) and np.all(np.isfinite(law.S)) and np.isfinite(law.switching_gain).all()):
        return None, "design failed: non-finite gains (S^T b ~ 0)", None
    return law, "", ld


def _fly(plan: StudyPlan, laws: list[SlidingModeLaw], speed_rows: np.ndarray, lds: list) -> dict:
    """Metrics of every (point, sample) run: ``metrics[key]`` -> (P, 1 + M)."""
    from auvcli.montecarlo.run import trim_samples
    from auvcli.simulate.scenario import course_batch
    from auvcli.simulate.yaw import law_rows, trim_rows, yaw_loop, yaw_result, yaw_setup
    from auvcli.vehicle.models import compile_model
    from auvcli.vehicle.plant import numba_threads

    man = plan.manoeuvre
    samples = from_factors(plan.params, plan.factors, plan.mc.seed)
    S = len(samples)
    P = len(laws)
    law = stack_laws(laws)
    tp = plan.trim.select(speed_rows)
    point = np.repeat(np.arange(P), S)
    sample = np.tile(np.arange(S), P)
    psi_ref0 = float(man.initial_heading)
    psi0 = psi_ref0 + samples.heading_error0
    model = compile_model(samples.params)
    x_trim, u_trim = np.empty((P, S, 12)), np.empty((P, S, 3))
    for j in range(P):  # the one per-sample trim of the Monte Carlo, at each point's speed
        x_trim[j], u_trim[j], _, _ = trim_samples(samples, tp.select([j]), float(tp.speed[j]), model)
    x_trim, u_trim = x_trim.reshape(P * S, 12), u_trim.reshape(P * S, 3)
    out: dict[str, list] = {}
    total = P * S
    with numba_threads(1):
        for lo in range(0, total, RUNS_PER_CALL):
            sl = slice(lo, min(lo + RUNS_PER_CALL, total))
            pi, si = point[sl], sample[sl]
            m = len(pi)
            # trim per sample; the command starts from the nominal heading (the error is the vehicle's)
            setup = yaw_setup(man, m, switching=plan.switching if plan.law == "smc" else "tanh",
                              current_ned=samples.current_ned[si],
                              initial_heading=psi0[si], backend=plan.backend)
            loop, x0 = yaw_loop(samples.params.select(si), trim_rows(tp.speed[pi], x_trim[sl], u_trim[sl]),
                                law_rows(law, pi), course=course_batch([man.course] * m, np.full(m, psi_ref0)),
                                setup=setup, settling_band=man.settling_band, reaching_band=man.reaching_band,
                                labels=[f"point {a} sample {b}" for a, b in zip(pi, si, strict=True)])
            if plan.law != "smc":  # ismc / sta: the law's channel around the yaw channel (auvcli.simulate.law_channels)
                ex = {k: np.array([lds[a].extras(0)[k] for a in pi]) for k in lds[0].extras(0)}
                loop = wrap_loop(loop, {"yaw": (None, (plan.law,) * m, ex)}, samples.params.select(si).fin_limit)
            res = yaw_result(loop, x0, dt=man.dt, duration=man.duration, speed=tp.speed[pi], on_divergence="flag")
            for k, v in res.metrics.items():
                out.setdefault(k, []).append(v)
    return {k: np.concatenate(v).reshape(P, S) for k, v in out.items()}


def study_chunk(bounds: tuple[int, int], plan: StudyPlan) -> pd.DataFrame:
    """Design and fly points ``bounds[0] .. bounds[1] - 1`` (pure: same bounds and plan, same rows).

    Parameters
    ----------
    bounds : (int, int)
        ``(start, stop)`` point indices.
    plan : StudyPlan
        The shared points, models and samples.

    Returns
    -------
    pandas.DataFrame
        One row per point (without ``on_front``).
    """
    from auvcli.montecarlo.run import success_of

    lo, hi = int(bounds[0]), int(bounds[1])
    n = hi - lo
    rows = plan.points.iloc[lo:hi].reset_index(drop=True)
    df = pd.DataFrame({"point": np.arange(lo, hi)})
    for c in POINT_COLUMNS:
        df[c] = rows[c].to_numpy(float)
    designed = [_design_point(plan, i) for i in range(lo, hi)]
    ok = np.array([d[0] is not None for d in designed], bool)
    reason = [d[1] for d in designed]
    nan = np.full(n, np.nan)
    K, Sv, gain = np.full((n, 3), np.nan), np.full((n, 3), np.nan), nan.copy()
    for j, (law, *_) in enumerate(designed):
        if law is not None:
            K[j], Sv[j], gain[j] = law.K[0], law.S[0], law.switching_gain[0]
    nominal = {k: nan.copy() for k in NOMINAL_KEYS}
    rate, n_succ = nan.copy(), np.zeros(n, int)
    if ok.any():
        idx = np.flatnonzero(ok)
        met = _fly(plan, [designed[j][0] for j in idx], plan.speed_index[lo + idx], [designed[j][2] for j in idx])
        for k in NOMINAL_KEYS:
            nominal[k][idx] = met[k][:, 0]
        if plan.study.mc_samples > 0:
            succ = success_of({k: v[:, 1:] for k, v in met.items()}, plan.mc)
            n_succ[idx] = succ.sum(axis=1)
            rate[idx] = succ.mean(axis=1)
        for pos, j in enumerate(idx):
            t_div = float(met["diverged_time_s"][pos, 0])
            if math.isfinite(t_div):
                ok[j] = False
                reason[j] = f"nominal run diverged (non-finite state at {t_div:.4g} s)"
            elif not math.isfinite(float(met["settling_time_s"][pos, 0])):
                ok[j] = False
                band = math.degrees(plan.manoeuvre.settling_band)
                reason[j] = f"nominal run not settled (|heading error| outside the {band:g} deg band at the end)"
    for j, s in enumerate(("v", "r", "psi")):
        df[f"K_{s}"] = K[:, j]
    for j, s in enumerate(("v", "r", "psi")):
        df[f"S_{s}"] = Sv[:, j]
    df["switching_gain"] = gain
    for k in NOMINAL_KEYS:
        df[k] = nominal[k]
    df["mc_samples"] = plan.study.mc_samples
    df["mc_success"] = n_succ
    df["mc_success_rate"] = rate
    df["feasible"] = ok
    df["reason"] = reason
    return df


def reduce_chunks(plan: StudyPlan, parts: list[pd.DataFrame]) -> StudyResult:
    """Concatenate the chunks' rows (in point order) and mark the Pareto front.

    Parameters
    ----------
    plan : StudyPlan
        The plan the chunks were computed with.
    parts : list of pandas.DataFrame
        Consecutive chunks covering points ``0 .. P - 1``, in order.

    Returns
    -------
    StudyResult
    """
    table = pd.concat(parts, ignore_index=True)
    if not np.array_equal(table["point"].to_numpy(), np.arange(len(plan.points))):
        raise ValueError("reduce_chunks: the chunks do not cover the points in order")
    objectives = {k: v for k, v in OBJECTIVES.items() if k != "mc_success_rate" or plan.study.mc_samples > 0}
    obj = table[list(objectives)].copy()
    obj.loc[~table["feasible"].to_numpy(bool)] = np.nan
    table["on_front"] = pareto_front(obj, objectives)
    return StudyResult(plan, table, objectives)


def run_study(
    params: VehicleParams, study: StudySection, design: DesignSpec, manoeuvre, mc: MonteCarloSection, *,
    executor: Executor | None = None, on_progress: Callable[[int, int], None] | None = None, backend: str = "auto",
    law: str = "smc", tuning: LawTuning = DEFAULT_TUNING,
) -> StudyResult:
    """Run the design study in chunks of points, in-process or on a Dask cluster.

    Parameters
    ----------
    params : VehicleParams
        Nominal vehicle (single set).
    study : StudySection
        Points and Monte Carlo size.
    design : DesignSpec
        ``[design]`` model source and ``delta_f_bound``.
    manoeuvre : SimulationSection
        The manoeuvre every point flies.
    mc : MonteCarloSection
        Uncertainty and success criteria.
    executor : auvcli.distributed.Executor, optional
        Where the chunks run and their size (default: in-process, :data:`DEFAULT_CHUNK_SIZE`
        points per chunk); the result does not depend on it.
    on_progress : callable, optional
        ``on_progress(done, total)``: points finished so far.
    backend : {"auto", "numpy", "numba"}
        Plant derivative.
    law : str
        The yaw law of every point (``[design] law``; ``smc``: the paper's).
    tuning : LawTuning
        Its parameters (``[design]`` keys of ismc / sta).

    Returns
    -------
    StudyResult
    """
    plan = make_plan(params, study, design, manoeuvre, mc, backend=backend, law=law, tuning=tuning)
    n = len(plan.points)
    ex = executor or Executor()
    ranges = ex.ranges(n, DEFAULT_CHUNK_SIZE)
    report = on_progress or (lambda d, t: None)
    parts = list(ex.map(study_chunk, ranges, shared=plan, progress=lambda d, t: report(int(d), n),
                        weights=[b - a for a, b in ranges]))
    return reduce_chunks(plan, parts)
