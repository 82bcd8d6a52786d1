"""The sweep stage: trim -> numeric and analytic yaw models -> sliding-mode design ->
closed-loop simulation, for a whole grid of speeds at once.

Every stage runs vectorised over the speed axis: one batched trim (``require_feasible=False``
so that speeds beyond the actuator limits stay, flagged), one batched finite-difference
linearisation, the analytic eq. 9 model, the design (eta per speed by the configured rule)
and ONE batch call of the closed-loop simulation for all speeds.

Scale-out (issue 17): :func:`plan_sweep` runs the stages up to the design over the whole
grid; :func:`sweep_chunk` flies one chunk of speeds (pure: one engine batch); :func:`reduce_sweep`
concatenates the chunks in speed order and assesses feasibility (the
:class:`~auvcli.sweep.result.SweepResult`). :func:`run_sweep` maps the
chunks through :func:`auvcli.distributed.run_chunks` (in-process by default, or on a Dask
cluster); runs do not interact in the engine, so the result is byte-identical for any chunk
size and any number of workers.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from auvcli.control.smc import SlidingModeLaw, design
from auvcli.control.spec import DesignSpec
from auvcli.distributed import Executor
from auvcli.errors import InfeasibleError
from auvcli.linearize import LinearModel, analytic_yaw, numeric
from auvcli.simulate import SimResult
from auvcli.sweep.engine import simulate_sweep
from auvcli.sweep.feasibility import assess
from auvcli.sweep.result import SweepResult
from auvcli.sweep.spec import SweepSection
from auvcli.sweep.validate import check_grid
from auvcli.trim import TrimPoint, trim
from auvcli.vehicle.dynamics import Model
from auvcli.vehicle.models import compile_model, for_params
from auvcli.vehicle.params import VehicleParams

STAGES = ("trim", "linearise", "design", "simulate")


def _design_all(lm: LinearModel, spec: DesignSpec) -> tuple[SlidingModeLaw, tuple[str, ...]]:
    """The one design (:func:`auvcli.control.smc.design`) at every speed; a speed whose design
    fails gets NaN gains and a reason."""
    try:
        return design(lm, spec), ("",) * len(lm)
    except InfeasibleError:
        pass
    ok, reasons = [], []
    for i in range(len(lm)):  # only on failure: find which speeds cannot be designed
        try:
            design(_rows(lm, [i]), spec)
            ok.append(i)
            reasons.append("")
        except InfeasibleError as exc:
            reasons.append(f"design failed: {exc}")
    return _with_nan_rows(lm, spec, design(_rows(lm, ok), spec) if ok else None, ok), tuple(reasons)


def _rows(lm: LinearModel, idx: list[int]) -> LinearModel:
    return dataclasses.replace(lm, A=lm.A[idx], B=lm.B[idx], speed=lm.speed[idx])


def _with_nan_rows(lm: LinearModel, spec: DesignSpec, law: SlidingModeLaw | None, ok: list[int]) -> SlidingModeLaw:
    """The laws of the rows ``ok`` spread over all N speeds, NaN elsewhere (eta, phi everywhere)."""
    N, n = lm.A.shape[0], lm.A.shape[-1]
    sp, A, b = lm.speed, lm.A, lm.B[..., 0]

    def fill(shape, src=None):
        a = np.full((N,) + shape, np.nan)
        if src is not None:
            a[ok] = src
        return a

    eta = np.broadcast_to(np.asarray(spec.eta(sp), float), sp.shape).copy()
    phi = np.full(N, float(spec.phi))
    names = dict(states=tuple(lm.states), plane=spec.plane, input_name=str(lm.inputs[0]))
    if law is None:
        return SlidingModeLaw(sp, np.asarray(spec.poles, float), A, b, fill((n,)), fill((n, n)), fill((n,)),
                              fill(()), eta, phi, fill(()), **names)
    return SlidingModeLaw(sp, law.poles, A, b, fill((n,), law.K), fill((n, n), law.Ac), fill((n,), law.S),
                          fill((), law.S_dot_b), eta, phi, fill((), law.switching_gain), **names,
                          passengers=law.passengers)


@dataclasses.dataclass(frozen=True)
class SweepPlan:
    """What the simulation chunks of a sweep share: the stages up to the design, for every speed.

    The trim (one least-squares problem over all speeds), the linearisation and the design
    run once, on the caller's machine, over the whole grid, exactly as in one batch; only the
    closed-loop simulation (the expensive stage) is split into chunks of speeds. The trim is
    not split because its solution depends on the batch in the last bits (a joint trust
    region), so a split trim would not give byte-identical outputs.

    Attributes
    ----------
    params : VehicleParams
        The vehicle (single set).
    speed : ndarray (N,)
        Speeds, m/s.
    trim : TrimPoint
    numeric, analytic : LinearModel
        Yaw-plane models.
    law : SlidingModeLaw
        The design of every speed (NaN rows where it failed).
    design_reason : tuple of str
        Why a design failed ("" when it did not).
    manoeuvre : SimulationSection
        The manoeuvre every speed flies.
    """

    params: VehicleParams
    speed: np.ndarray
    trim: TrimPoint
    numeric: LinearModel
    analytic: LinearModel
    law: SlidingModeLaw
    design_reason: tuple[str, ...]
    manoeuvre: object


def plan_sweep(params: VehicleParams, speeds: np.ndarray, design: DesignSpec, manoeuvre, *,
               model: Model | None = None, on_stage: Callable[[str], None] | None = None) -> SweepPlan:
    """Trim, linearise and design at every speed (batched over the whole grid).

    Parameters
    ----------
    params : VehicleParams
        The vehicle (single set).
    speeds : ndarray (N,)
        Speeds, m/s.
    design : DesignSpec
        The design every speed gets.
    manoeuvre : SimulationSection
        The manoeuvre every speed will fly.
    model : Model, optional
        Compiled model of ``params``.
    on_stage : callable, optional
        Called with ``"trim"``, ``"linearise"``, ``"design"`` as each stage ends.

    Returns
    -------
    SweepPlan
    """
    done = on_stage or (lambda s: None)
    sp = np.asarray(speeds, float)
    check_grid(design, sp)
    if design.model.name == "analytic":
        for_params(params).check_analytic("yaw", "[design] model analytic")
    model = model or compile_model(params)
    tp = trim(params, sp, model=model, require_feasible=False)
    done("trim")
    num = numeric(params, tp, model=model).yaw()
    ana = analytic_yaw(params, sp) if "yaw" in for_params(params).analytic_planes else _not_available(num)
    done("linearise")
    law, dreason = _design_all(ana if design.model.name == "analytic" else num, design)
    done("design")
    return SweepPlan(params, sp, tp, num, ana, law, dreason, manoeuvre)


def _not_available(num: LinearModel) -> LinearModel:
    """The analytic columns of a vehicle model without a closed-form yaw model: NaN, shaped as ``num``."""
    return dataclasses.replace(num, A=np.full_like(num.A, np.nan), B=np.full_like(num.B, np.nan), method="analytic")


def sweep_chunk(bounds: tuple[int, int], plan: SweepPlan, model: Model | None = None) -> SimResult:
    """Fly speeds ``bounds[0] .. bounds[1] - 1`` of the plan (one engine batch; pure).

    Parameters
    ----------
    bounds : (int, int)
        ``(start, stop)`` indices into the plan's speeds.
    plan : SweepPlan
        The shared trim, models and laws.
    model : Model, optional
        Compiled model of ``plan.params`` (compiled here when not given, e.g. on a worker).

    Returns
    -------
    SimResult
        Metrics of those speeds (runs do not interact: the same numbers as in one batch).
    """
    lo, hi = int(bounds[0]), int(bounds[1])
    model = model or compile_model(plan.params)
    return _simulate_designed(plan.params, model, plan.law.rows(slice(lo, hi)), plan.design_reason[lo:hi],
                              plan.trim.select(np.arange(lo, hi)), plan.manoeuvre)


def _concat_sims(parts: list[SimResult]) -> SimResult:
    if len(parts) == 1:
        return parts[0]
    first = parts[0]
    return dataclasses.replace(
        first, labels=tuple(x for p in parts for x in p.labels), speed=np.concatenate([p.speed for p in parts]),
        switching=tuple(x for p in parts for x in p.switching), eta=np.concatenate([p.eta for p in parts]),
        metrics={k: np.concatenate([p.metrics[k] for p in parts]) for k in first.metrics}, trace=None)


def reduce_sweep(plan: SweepPlan, parts: list[SimResult], design: DesignSpec, sweep: SweepSection) -> SweepResult:
    """The :class:`SweepResult` from the plan and its chunks' simulations (in speed order).

    Parameters
    ----------
    plan : SweepPlan
        The plan the chunks flew.
    parts : list of SimResult
        Consecutive chunks covering every speed, in order.
    design : DesignSpec
        The design spec of the plan.
    sweep : SweepSection
        The sweep's spec (feasibility thresholds).

    Returns
    -------
    SweepResult
    """
    sim = _concat_sims(parts)
    if len(sim) != len(plan.speed):
        raise ValueError(f"reduce_sweep: {len(sim)} simulated speeds for {len(plan.speed)} planned")
    feasible, reason = assess(
        plan.trim.reason, plan.design_reason, sim.metrics["saturation_fraction"],
        np.radians(sim.metrics["heading_error_final_deg"]), np.isfinite(sim.metrics["diverged_time_s"]),
        max_saturation_fraction=sweep.max_saturation_fraction, course_tolerance=sweep.course_tolerance)
    return SweepResult(plan.speed, plan.trim, plan.numeric, plan.analytic, plan.law, plan.design_reason, sim,
                       feasible, reason, design, plan.manoeuvre, sweep)


def run_sweep(
    params: VehicleParams,
    speeds: np.ndarray,
    design: DesignSpec,
    manoeuvre,
    sweep: SweepSection,
    *,
    model: Model | None = None,
    on_stage: Callable[[str], None] | None = None,
    on_progress: Callable[[int, int], None] | None = None,
    dive: Callable[[float], DesignSpec] | None = None,
    executor: Executor | None = None,
) -> SweepResult:
    """Run the sweep over ``speeds`` (the simulation in chunks of speeds, in-process or on Dask).

    Parameters
    ----------
    params : VehicleParams
        The vehicle (single set).
    speeds : ndarray (N,)
        Speeds, m/s (> 0).
    design : DesignSpec
        The design every speed gets (model source ``numeric`` or ``analytic``).
    manoeuvre : SimulationSection
        The ``[simulation]`` manoeuvre every speed flies.
    sweep : SweepSection
        The sweep's spec (feasibility thresholds; the result carries it).
    model : Model, optional
        Compiled model of ``params``.
    on_stage : callable, optional
        Called with each stage name of :data:`STAGES` when that stage is done (progress).
    on_progress : callable, optional
        ``on_progress(done, total)``: speeds flown so far.
    dive : callable, optional
        ``speed -> DesignSpec`` of the depth (diving-plane) design; given, the result carries
        the diving-plane columns (:func:`auvcli.autopilot.design.dive_columns`).
    executor : auvcli.distributed.Executor, optional
        Where the simulation chunks run and their size (default: in-process, all speeds in one
        chunk; on a cluster 8 chunks); the result does not depend on it.

    Returns
    -------
    SweepResult

    Raises
    ------
    ConfigError or UsageError
        Before any work, for inputs that cannot be swept (:func:`auvcli.sweep.validate.check_grid`).
    """
    ex = executor or Executor()
    done = on_stage or (lambda s: None)
    check_grid(design, np.asarray(speeds, float))  # before any work
    model = model or compile_model(params)
    plan = plan_sweep(params, speeds, design, manoeuvre, model=model, on_stage=done)
    n = len(plan.speed)
    # in-process: one batch; on a cluster: 8 chunks (the result does not depend on it)
    ranges = ex.ranges(n, n if ex.local else max(1, -(-n // 8)))
    report = on_progress or (lambda d, t: None)
    if ex.local:
        parts = []
        for i, r in enumerate(ranges):  # in-process: reuse the compiled model
            parts.append(sweep_chunk(r, plan, model))
            report(ranges[i][1], n)
    else:
        parts = list(ex.map(sweep_chunk, ranges, shared=plan, progress=lambda d, t: report(int(d), n),
                            weights=[b - a for a, b in ranges]))
    done("simulate")
    result = reduce_sweep(plan, parts, design, sweep)
    if dive is None:
        return result
    from auvcli.autopilot.design import dive_columns

    full = numeric(params, plan.trim, model=model or compile_model(params))
    plane = dive(float(plan.speed[0])).plane
    dive_df = dive_columns(params, plan.trim, full.dive() if plane == "dive" else full.dive_reduced(), dive)
    return dataclasses.replace(result, dive=dive_df)


def _simulate_designed(params, model, law, dreason, tp, man) -> SimResult:
    """One batch for every speed; a speed without a design flies a zero law and gets NaN metrics."""
    good = np.array([not r for r in dreason])
    n = law.K.shape[-1]
    safe = law if good.all() else dataclasses.replace(
        law, K=np.where(good[:, None], law.K, 0.0), S=np.where(good[:, None], law.S, 1.0 / np.sqrt(n)),
        switching_gain=np.where(good, law.switching_gain, 0.0))
    sim = simulate_sweep(params, model, safe, tp, man)
    if not good.all():  # a speed without a design has no closed loop: no metrics
        sim = dataclasses.replace(sim, metrics={k: np.where(good, v, np.nan) for k, v in sim.metrics.items()})
    return sim
