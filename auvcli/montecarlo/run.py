"""The Monte Carlo stage: one nominal design, n random vehicles, three laws, one vectorised batch.

1. Design the yaw law on the NOMINAL model at the Monte Carlo speed (trim -> numeric
   linearisation -> sliding-mode design with the given design spec).
2. Draw n random vehicles and environments (:func:`auvcli.montecarlo.sampling.draw`).
3. Trim of each sample (:func:`trim_samples`, the one per-sample trim of every Monte Carlo):
   the nominal trim state and inputs are checked against every sample's 6-DOF derivative
   (vectorised). The perturbed groups leave the straight-flight equilibrium unchanged (the
   forces at trim do not involve them and weight and buoyancy are scaled together), so the residual
   is ~1e-20 and the nominal trim is used; a sample above :data:`TRIM_RESIDUAL_TOL` is trimmed alone.
4. Fly the ``[simulation]`` manoeuvre (course command, disturbance, saturation, lag) with each
   sample's current and initial heading error (added to the vehicle heading, not to the
   command), under ``sign``, ``tanh`` and the linear baseline on the same samples (then the users' yaw
   laws, ``--laws``: :mod:`auvcli.montecarlo.users`), in chunks of runs that do not interact, streaming
   metrics (no trace).
5. The baseline is linear state feedback with a heading integrator,
   ``delta = delta_trim - K_lin x_err - k_i int e_psi dt``, placed on the same nominal yaw model
   augmented with z = int e_psi: poles = the design's two nonzero poles plus
   ``baseline_heading_poles``. (The sliding-mode K has K_psi = 0, its zero pole IS the heading
   mode; an integrator on top of it is only poorly damped (k_i = -0.88: poles -0.589, -0.210,
   -0.0155 +- 0.153j, best zeta ~ 0.1), so the baseline places its own gains.)
6. Success of a run: the heading rule of :mod:`auvcli.montecarlo.success` (|final heading
   error| <= the tolerance and rudder saturated for less than ``max_saturation_fraction`` of
   the run).

Same config and seed -> the same numbers (each sample's draws come from its own counter-based
stream keyed by seed and sample index; the engine is deterministic, a run does not depend on the
other runs of its batch, and the compiled kernel's result does not depend on its thread count).
:mod:`auvcli.montecarlo.chunks` splits the same computation into chunks of samples (in-process
or on a Dask cluster) with byte-identical results.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from auvcli.control.design_stage import DesignResult
from auvcli.control.spec import DesignSpec
from auvcli.montecarlo.baseline import baseline_gains  # noqa: F401 - its home was here
from auvcli.montecarlo.sampling import Samples, spread_quantities_of
from auvcli.montecarlo.spec import MonteCarloSection
from auvcli.montecarlo.success import success_of
from auvcli.montecarlo.users import BASE, fly_users, user_loop
from auvcli.simulate.metrics import METRIC_KEYS, finite_or_none
from auvcli.simulate.scenario import course_batch
from auvcli.simulate.yaw import law_rows, trim_rows, yaw_loop, yaw_result, yaw_setup
from auvcli.trim import TrimPoint, trim

if TYPE_CHECKING:  # stream imports this module
    from auvcli.montecarlo.stream import YawDigest

#: The laws compared on the same samples, in report order.
LAWS = ("sign", "tanh", "linear")
#: Largest |x_dot| (SI) of the nominal trim under a sample's parameters that counts as trimmed.
TRIM_RESIDUAL_TOL = 1e-9
#: Metrics summarised (and plotted) per law.
SUMMARY_KEYS = ("settling_time_s", "overshoot_deg", "rudder_total_variation_rad", "control_energy",
                "heading_error_final_deg", "saturation_fraction", "rudder_reversals")
#: Metrics of :meth:`MonteCarloResult.worst` (after sample and success; then the factors).
WORST_KEYS = ("heading_error_final_deg", "settling_time_s", "overshoot_deg", "saturation_fraction",
              "rudder_total_variation_rad")
#: Runs per engine call (the result does not depend on it). 384 runs' loop state stays in a core's L2 cache
#: (1 MiB here): ~18 % less CPU per sample than 1536 on the paper manoeuvre (benchmarks/bench_montecarlo_million.py).
CHUNK = 384


@dataclasses.dataclass(frozen=True)
class MonteCarloResult:
    """Everything the Monte Carlo stage computed.

    Attributes
    ----------
    spec : MonteCarloSection
        The settings (with the command-line overrides applied).
    samples : Samples or auvcli.montecarlo.stream.SampleIndex
        The samples (streamed: a :class:`SampleIndex`, no factor table; rows drawn again on demand).
    design : DesignResult
        The nominal design (one speed).
    trim_source : str
        ``nominal`` or ``per-sample``.
    trim_residual_max : float
        Largest |x_dot| of the nominal trim over the samples.
    metrics : dict
        ``metrics[law][key]`` -> ndarray (n,), keys of :data:`METRIC_KEYS` (streamed: :data:`SUMMARY_KEYS`).
    success : dict
        ``success[law]`` -> bool ndarray (n,).
    manoeuvre : SimulationSection
    backend : str
        Plant derivative used (numpy or numba).
    baseline : (ndarray (3,), float)
        Gains K_lin and k_i of the linear baseline.
    users : dict
        Name -> the users' yaw laws (:class:`~auvcli.control.user_laws.UserLaw`) flown after :data:`LAWS`.
    """

    spec: MonteCarloSection
    samples: Samples
    design: DesignResult
    trim_source: str
    trim_residual_max: float
    metrics: dict
    success: dict
    manoeuvre: object
    backend: str
    baseline: tuple
    users: dict = dataclasses.field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.samples)

    @property
    def laws(self) -> tuple[str, ...]:
        """The laws flown on the same samples, in report order: :data:`LAWS`, then the users'."""
        return LAWS + tuple(self.users)

    def success_rate(self, law: str) -> float:
        """Fraction of samples that succeed under ``law``."""
        return float(np.mean(self.success[law]))

    def to_pandas(self) -> pd.DataFrame:
        """Per-sample results, one row per (sample, law): factors, current, metrics, success (:func:`table_rows`).

        Only for a result that holds its samples' factor table (:func:`run_montecarlo`); a streamed
        result (:func:`auvcli.montecarlo.stream.reduce_streamed`) wrote these rows as they came.
        """
        factors = getattr(self.samples, "factors", None)
        if factors is None:
            raise ValueError("MonteCarloResult.to_pandas: a streamed result keeps no per-sample table "
                             "(it was written chunk by chunk: results.csv)")
        return pd.concat([table_rows(law, 0, factors, self.metrics[law], self.success[law]) for law in self.laws],
                         ignore_index=True)

    def worst(self, law: str | None = None, count: int = 10) -> pd.DataFrame:
        """The ``count`` worst samples of ``law`` (default: the law under test), with their factors.

        Order: failures first, then by |final heading error|, then by settling time (not settled
        counts as infinitely long).
        """
        law = law or self.spec.switching
        m = self.metrics[law]
        err = np.abs(m["heading_error_final_deg"])
        st = np.where(np.isfinite(m["settling_time_s"]), m["settling_time_s"], np.inf)
        order = np.lexsort((-st, -err, self.success[law]))[:count]
        df = pd.DataFrame({"sample": order, "success": self.success[law][order]})
        for k in WORST_KEYS:
            df[k] = m[k][order]
        return pd.concat([df, self.samples.factor_rows(order)], axis=1)

    def summary(self) -> dict:
        """JSON-ready results (no timings, dates or paths: identical for the same inputs)."""
        s = self.spec
        laws = {}
        for law in self.laws:
            m = self.metrics[law]
            ok = self.success[law]
            fails_err = np.abs(np.radians(m["heading_error_final_deg"])) > s.heading_tolerance
            fails_sat = m["saturation_fraction"] >= s.max_saturation_fraction
            stats = {}
            for k in SUMMARY_KEYS:
                v = np.asarray(m[k], float)
                fin = v[np.isfinite(v)]
                stats[k] = {"median": _q(fin, 50), "p5": _q(fin, 5), "p95": _q(fin, 95),
                            "mean": finite_or_none(fin.mean()) if fin.size else None,
                            "max": finite_or_none(fin.max()) if fin.size else None,
                            "n_finite": int(fin.size)}
            laws[law] = {"success_rate": float(ok.mean()), "n_success": int(ok.sum()),
                         "n_course_not_reached": int(fails_err.sum()), "n_saturated": int(fails_sat.sum()),
                         "metrics": stats}
        d = self.design.record(0, s.switching if s.switching != "linear" else "tanh")
        man = self.manoeuvre
        return {
            "samples": len(self),
            "seed": int(self.samples.seed),
            "speed_mps": float(s.speed),
            "switching": s.switching,
            "success_rate": self.success_rate(s.switching),
            "laws": laws,
            "criteria": {"heading_tolerance_deg": math.degrees(s.heading_tolerance),
                         "max_saturation_fraction": s.max_saturation_fraction},
            "uncertainty": {"distribution": s.distribution, "spread": dict(s.spread),
                            **s.not_applied(spread_quantities_of(self.samples)),
                            "current_speed_max_mps": s.current_speed_max,
                            "initial_heading_error_deg": math.degrees(s.initial_heading_error)},
            "baseline": {"law": "linear", "description": "delta_trim - K_lin x_err - k_i * integral(heading error) dt, "
                         "poles placed on the nominal yaw model: the design's nonzero poles + baseline_heading_poles",
                         "heading_poles": list(s.baseline_heading_poles), "K": self.baseline[0].tolist(),
                         "integrator_gain": self.baseline[1]},
            "design": {k: d[k] for k in ("speed_mps", "model", "K", "S", "switching_gain", "eta", "phi",
                                         "poles", "eq22_status")},
            "trim": {"source": self.trim_source, "nominal_residual_max": self.trim_residual_max},
            **({"loop": user_loop(self.users)} if self.users else {}),
            "manoeuvre": {"duration_s": man.duration, "dt_s": man.dt,
                          "course_times_s": list(man.course.times_s),
                          "course_deg": [round(math.degrees(h), 9) for h in man.course.headings_rad],
                          "initial_heading_deg": round(math.degrees(man.initial_heading), 9),
                          "disturbance": dataclasses.asdict(man.disturbance),
                          "rudder_saturation": man.rudder_saturation, "actuator_lag": man.actuator_lag,
                          "settling_band_deg": math.degrees(man.settling_band)},
            "by_current_speed": self.by_current_speed(),
            "worst": [_json_row(r) for r in self.worst(count=5).to_dict(orient="records")],
        }

    def by_current_speed(self, bins: int = 4) -> dict:
        """Success rate per law in equal-width bins of the ocean current's speed."""
        cs = np.asarray(self.samples.current_speed_mps, float)
        hi = max(float(self.spec.current_speed_max), float(cs.max()) if cs.size else 0.0)
        edges = np.linspace(0.0, hi, bins + 1) if hi > 0 else np.array([0.0, 0.0])
        which = np.clip(np.searchsorted(edges, cs, side="right") - 1, 0, len(edges) - 2)
        out: dict = {"edges_mps": edges.tolist(), "count": [int(np.sum(which == i)) for i in range(len(edges) - 1)]}
        for law in self.laws:
            ok = self.success[law]
            out[law] = [finite_or_none(ok[which == i].mean()) if np.any(which == i) else None
                        for i in range(len(edges) - 1)]
        return out


def table_rows(law: str, start: int, factors: pd.DataFrame, metrics: dict, success: np.ndarray) -> pd.DataFrame:
    """The rows of results.csv of ``law`` for samples ``start .. start + m - 1`` (row order: law, then sample).

    Parameters
    ----------
    law : str
    start : int
        Index of the first sample.
    factors : pandas.DataFrame
        The samples' draws (m rows).
    metrics : dict
        ``metrics[key]`` -> ndarray (m,) of ``law``, keys of :data:`METRIC_KEYS`.
    success : ndarray of bool, (m,)
    """
    m = len(factors)
    df = pd.DataFrame({"sample": start + np.arange(m), "law": law, "success": success})
    for k in METRIC_KEYS:
        df[k] = metrics[k]
    return pd.concat([df, factors.reset_index(drop=True)], axis=1)


def _q(v: np.ndarray, p: float) -> float | None:
    return finite_or_none(np.percentile(v, p)) if v.size else None


def _json_row(r: dict) -> dict:
    out = {}
    for k, v in r.items():
        if isinstance(v, (bool, np.bool_)):
            out[k] = bool(v)
        elif isinstance(v, (int, np.integer)):
            out[k] = int(v)
        else:
            out[k] = finite_or_none(v)
    return out




def trim_samples(samples: Samples, nominal: TrimPoint, speed: float,
                 model) -> tuple[np.ndarray, np.ndarray, int, float]:
    """The one per-sample trim of the Monte Carlo: trim state (n, 12) and inputs (n, 3) of every sample.

    The nominal trim is kept for every sample it is an equilibrium of (max |x_dot| of the
    sample's 6-DOF model <= :data:`TRIM_RESIDUAL_TOL`); a sample where it is not is trimmed on
    its own, so a sample's trim does not depend on the other samples of its chunk.

    Parameters
    ----------
    samples : Samples
        The random vehicles (n).
    nominal : TrimPoint
        The nominal design's trim (row 0 is used).
    speed : float
        The Monte Carlo speed, m/s.
    model : Model
        Compiled model of ``samples.params``.

    Returns
    -------
    (ndarray (n, 12), ndarray (n, 3), int, float)
        States, inputs, the number of samples trimmed on their own, and the largest nominal residual.
    """
    n = len(samples)
    x = np.broadcast_to(nominal.state[0], (n, 12)).copy()
    u = np.broadcast_to(nominal.inputs[0], (n, 3)).copy()
    res = np.abs(model.derivative(x, u)[:, :6]).max(axis=1) if n else np.zeros(0)
    bad = np.flatnonzero(res > TRIM_RESIDUAL_TOL)
    for i in bad:
        tp = trim(samples.params.select([i]), np.array([speed]))
        x[i], u[i] = tp.state[0], tp.inputs[0]
    return x, u, int(bad.size), float(res.max()) if n else 0.0


@dataclasses.dataclass(frozen=True)
class YawFlight:
    """The yaw autopilot's loops of the Monte Carlo (a :class:`auvcli.montecarlo.chunks.Flight`).

    Each sample flies the ``[simulation]`` manoeuvre under ``sign``, ``tanh`` and the linear
    baseline (:func:`fly_samples`); success is the heading rule
    (:func:`auvcli.montecarlo.success.heading_success`).

    Attributes
    ----------
    design : DesignResult
        The nominal design (one speed).
    manoeuvre : SimulationSection
        The manoeuvre flown.
    baseline : (ndarray (3,), float)
        Gains K_lin and k_i of the linear baseline.
    """

    design: DesignResult
    manoeuvre: object
    baseline: tuple
    users: dict = dataclasses.field(default_factory=dict)  # name -> a user's yaw law, flown after LAWS
    batch = CHUNK
    laws = MonteCarloResult.laws  # LAWS, then the users'

    @property
    def trim(self) -> TrimPoint:
        """The nominal design's trim."""
        return self.design.trim

    def fly(self, samples: Samples, x_trim: np.ndarray, u_trim: np.ndarray, *, backend: str, index0: int) -> dict:
        """``metrics[law][key]`` of every sample (:func:`fly_samples`)."""
        return fly_samples(samples, self.design, self.manoeuvre, x_trim, u_trim, self.baseline, backend=backend,
                           index0=index0, users=self.users)

    def digest(self, plan) -> YawDigest:
        """What a streamed Monte Carlo keeps (:class:`auvcli.montecarlo.stream.YawDigest`)."""
        from auvcli.montecarlo.stream import YawDigest

        return YawDigest(plan)

    def result(self, plan, samples: Samples, metrics: dict, trim_source: str, residual: float) -> MonteCarloResult:
        """The :class:`MonteCarloResult` (success per law by the heading rule)."""
        success = {law: success_of(metrics[law], plan.spec) for law in self.laws}
        return MonteCarloResult(plan.spec, samples, self.design, trim_source, residual, metrics, success,
                                self.manoeuvre, plan.backend, self.baseline, self.users)


def run_montecarlo(
    params, design: DesignSpec, spec: MonteCarloSection, manoeuvre, *,
    on_progress: Callable[[str, int, int], None] | None = None, backend: str = "auto", threads: int | None = 1,
) -> MonteCarloResult:
    """Run the Monte Carlo study (in this process; what ``auvcli montecarlo`` computes).

    :func:`auvcli.montecarlo.chunks.run_montecarlo_chunked` in this process, in chunks of its
    default size (the result does not depend on the chunking); the parameters are its own,
    without ``executor``.

    Returns
    -------
    MonteCarloResult
    """
    from auvcli.distributed import Executor
    from auvcli.montecarlo.chunks import run_montecarlo_chunked

    # one path for the API and the CLI: the chunked study in-process (a chunk's models are released after it)
    return run_montecarlo_chunked(params, design, spec, manoeuvre, executor=Executor(),
                                  on_progress=on_progress, backend=backend, threads=threads)


def fly_samples(samples: Samples, des: DesignResult, man, x_trim: np.ndarray, u_trim: np.ndarray,
                baseline: tuple, *, backend: str = "auto", index0: int = 0,
                on_runs: Callable[[int], None] | None = None, users: dict | None = None) -> dict:
    """Fly every sample under every law of :data:`LAWS`, then ``users`` (engine calls of :data:`CHUNK` runs).

    Runs do not interact, so the metrics of a sample do not depend on which other samples
    share its batch (this is what lets :mod:`auvcli.montecarlo.chunks` split the work).

    Parameters
    ----------
    samples : Samples
        The vehicles and environments (n samples).
    des : DesignResult
        The nominal design (its trim, law and yaw model).
    man : SimulationSection
        The manoeuvre.
    x_trim, u_trim : ndarray, (n, 12) and (n, 3)
        Trim state and inputs of each sample.
    baseline : (ndarray (3,), float)
        Gains K_lin and k_i of the linear baseline.
    backend : {"auto", "numpy", "numba"}
        Plant derivative.
    index0 : int
        Index of the first sample (run labels only).
    on_runs : callable, optional
        ``on_runs(done)``: runs flown so far.
    users : dict, optional
        Name -> a user's yaw law, flown after :data:`LAWS` (:mod:`auvcli.montecarlo.users`).

    Returns
    -------
    dict
        ``metrics[law][key]`` -> ndarray (n,).
    """
    n, users = len(samples), users or {}
    names = LAWS + tuple(users)
    total = len(names) * n
    K_lin, ki_lin = baseline
    laws = np.repeat(np.arange(len(names)), n)
    sample = np.tile(np.arange(n), len(names))
    psi_ref0 = float(man.initial_heading)
    psi0 = psi_ref0 + samples.heading_error0
    is_lin = laws == LAWS.index("linear")
    ki = np.where(is_lin, ki_lin, 0.0)
    switch = [names[j] if j < len(LAWS) else BASE for j in laws]
    metrics: dict[str, list] = {}
    done = 0
    for lo in range(0, total, CHUNK):
        sl = slice(lo, min(lo + CHUNK, total))
        idx = sample[sl]
        m = len(idx)
        # trim per sample; the command starts from the nominal heading (the error is the vehicle's)
        law = law_rows(des.law, np.zeros(m, int))
        law = dataclasses.replace(law, K=np.where(is_lin[sl, None], K_lin, law.K))
        speed = np.full(m, float(des.trim.speed[0]))
        setup = yaw_setup(man, m, switching=switch[sl], current_ned=samples.current_ned[idx],
                          initial_heading=psi0[idx], yaw_ki=ki[sl], backend=backend)
        loop, x0 = yaw_loop(samples.params.select(idx), trim_rows(speed, x_trim[idx], u_trim[idx]), law,
                            course=course_batch([man.course] * m, np.full(m, psi_ref0)), setup=setup,
                            settling_band=man.settling_band, reaching_band=man.reaching_band,
                            labels=[f"sample {index0 + i} {names[j]}" for i, j in zip(idx, laws[sl], strict=True)])
        loop = fly_users(loop, users, laws[sl], len(LAWS))  # their runs: the users' laws (tanh beneath)
        res = yaw_result(loop, x0, dt=man.dt, duration=man.duration, speed=speed, on_divergence="flag")
        for k, v in res.metrics.items():
            metrics.setdefault(k, []).append(v)
        done += m
        if on_runs is not None:
            on_runs(done)
    flat = {k: np.concatenate(v) for k, v in metrics.items()}
    return {law: {k: v[laws == j] for k, v in flat.items()} for j, law in enumerate(names)}

