"""The sweep stage: trim -> numeric and analytic yaw models -> sliding-mode design ->
closed-loop simulation, for a whole grid of speeds at once.

Every stage runs vectorised over the speed axis: one batched trim (``require_feasible=False``
so that speeds beyond the actuator limits stay, flagged), one batched finite-difference
linearisation, the analytic eq. 9 model, the design (eta per speed by the configured rule)
and ONE batch call of the closed-loop simulation for all speeds.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
import pandas as pd

from auvcli.config.scenario import Config
from auvcli.control.smc import SlidingModeLaw, design
from auvcli.errors import InfeasibleError
from auvcli.linearize import LinearModel, analytic_yaw, numeric
from auvcli.simulate import SimResult
from auvcli.sweep.adapters import DesignInputs
from auvcli.sweep.engine import ENGINE, simulate_sweep
from auvcli.sweep.feasibility import assess
from auvcli.sweep.validate import check_grid
from auvcli.trim import RPM_PER_RAD_S, TrimPoint, trim
from auvcli.vehicle.dynamics import Model, compile_model
from auvcli.vehicle.params import VehicleParams

#: Yaw-plane entries reported per model: (column stem, row, col) of A and b.
A_ENTRIES = (("A_vv", 0, 0), ("A_vr", 0, 1), ("A_rv", 1, 0), ("A_rr", 1, 1))
B_ENTRIES = (("b_v", 0), ("b_r", 1))
STAGES = ("trim", "linearise", "design", "simulate")


@dataclasses.dataclass(frozen=True)
class SweepResult:
    """Everything the sweep computed, one entry per speed (leading axis N).

    Attributes
    ----------
    speed : ndarray (N,)
        Speeds, m/s.
    trim : TrimPoint
    numeric, analytic : LinearModel
        Yaw-plane models (v, r, psi; rudder).
    law : SlidingModeLaw
        The design of every speed (NaN rows where the design failed).
    design_reason : tuple of str
        Why a design failed ("" when it did not).
    sim : SimResult
        Closed-loop metrics of every speed (one batch of the project's engine).
    feasible : ndarray of bool (N,)
    reason : tuple of str
    inputs : DesignInputs
    manoeuvre : SimulationSection
        The ``[simulation]`` manoeuvre every speed flew.
    max_saturation_fraction, course_tolerance : float
        Feasibility thresholds used (fraction; rad).
    """

    speed: np.ndarray
    trim: TrimPoint
    numeric: LinearModel
    analytic: LinearModel
    law: SlidingModeLaw
    design_reason: tuple[str, ...]
    sim: SimResult
    feasible: np.ndarray
    reason: tuple[str, ...]
    inputs: DesignInputs
    manoeuvre: object
    max_saturation_fraction: float
    course_tolerance: float

    def __len__(self) -> int:
        return len(self.speed)

    def open_loop_poles(self, which: str = "numeric") -> np.ndarray:
        """Eigenvalues of the yaw-plane A, sorted by real part (descending), (N, 3) complex."""
        A = (self.numeric if which == "numeric" else self.analytic).A
        ev = np.linalg.eigvals(A)
        key = np.lexsort((ev.imag, -ev.real), axis=-1)
        return np.take_along_axis(ev, key, axis=-1)

    def to_pandas(self) -> pd.DataFrame:
        """One row per speed: trim, A and b, gains, poles, metrics, flags.

        ``A_vv, A_vr, A_rv, A_rr, b_v, b_r`` are the yaw-plane entries of the model the design
        used (``inputs.model``); ``<entry>_numeric`` and ``<entry>_analytic`` are both models.
        """
        tp, law = self.trim, self.law
        cols: dict[str, object] = {
            "speed_mps": self.speed,
            "propeller_rpm": tp.propeller_rpm,
            "feasible": self.feasible,
            "reason": list(self.reason),
            "trim_feasible": tp.feasible,
            "rudder_trim_rad": tp.inputs[:, 0],
            "stern_plane_trim_rad": tp.inputs[:, 1],
            "theta_trim_rad": tp.state[:, 10],
            "trim_residual_norm": tp.residual_norm,
        }
        dm = self.numeric if self.inputs.model == "numeric" else self.analytic
        for name, i, j in A_ENTRIES:  # the design model's entries, unsuffixed (issue 5's column names)
            cols[name] = dm.A[:, i, j]
        for name, i in B_ENTRIES:
            cols[name] = dm.B[:, i, 0]
        for lm in (self.numeric, self.analytic):
            for name, i, j in A_ENTRIES:
                cols[f"{name}_{lm.method}"] = lm.A[:, i, j]
            for name, i in B_ENTRIES:
                cols[f"{name}_{lm.method}"] = lm.B[:, i, 0]
        for k, s in enumerate(("v", "r", "psi")):
            cols[f"K_{s}"] = law.K[:, k]
        for k, s in enumerate(("v", "r", "psi")):
            cols[f"S_{s}"] = law.S[:, k]
        cols["S_dot_b"] = law.S_dot_b
        cols["switching_gain"] = law.switching_gain
        cols["eta"] = law.eta
        cols["phi"] = law.phi
        for which in ("numeric", "analytic"):
            ev = self.open_loop_poles(which)
            for k in range(3):
                cols[f"ol_pole{k + 1}_re_{which}"] = ev[:, k].real
                cols[f"ol_pole{k + 1}_im_{which}"] = ev[:, k].imag
        for key, val in self.sim.metrics.items():
            cols[key] = val
        return pd.DataFrame(cols)

    def summary(self) -> dict:
        """JSON-ready summary (settings and counts; rows come from :meth:`to_pandas`)."""
        return {
            "speeds": self.speed.tolist(),
            "n_speeds": len(self),
            "n_feasible": int(self.feasible.sum()),
            "infeasible_speeds_mps": self.speed[~self.feasible].tolist(),
            "design": {"poles": list(self.inputs.poles), "eta_rule": self.inputs.rule_text,
                       "phi": self.inputs.phi, "source": self.inputs.source, "model": self.inputs.model},
            "manoeuvre": manoeuvre_record(self.manoeuvre),
            "feasibility": {"max_saturation_fraction": self.max_saturation_fraction,
                            "course_tolerance_deg": _deg(self.course_tolerance)},
            "engine": ENGINE,
        }


def _design_all(lm: LinearModel, inputs: DesignInputs) -> tuple[SlidingModeLaw, tuple[str, ...]]:
    """Design every speed; a speed whose design fails gets NaN gains and a reason."""
    A, b, sp = lm.A, lm.B[..., 0], lm.speed
    eta = inputs.eta(sp)
    kw = dict(poles=inputs.poles, phi=inputs.phi)
    try:
        return design(A, b, eta=eta, speed=sp, **kw), ("",) * len(sp)
    except InfeasibleError:
        pass
    ok, reasons = [], []
    for i in range(len(sp)):  # only on failure: find which speeds cannot be designed
        try:
            design(A[i], b[i], eta=eta[i], speed=sp[i], **kw)
            ok.append(i)
            reasons.append("")
        except InfeasibleError as exc:
            reasons.append(f"design failed: {exc}")
    law = design(A[ok], b[ok], eta=eta[ok], speed=sp[ok], **kw) if ok else None
    N = len(sp)

    def fill(shape, src=None):
        a = np.full((N,) + shape, np.nan)
        if src is not None:
            a[ok] = src
        return a

    if law is None:
        return SlidingModeLaw(sp, np.asarray(inputs.poles, float), A, b, fill((3,)), fill((3, 3)),
                              fill((3,)), fill(()), eta, np.full(N, inputs.phi), fill(())), tuple(reasons)
    return SlidingModeLaw(sp, law.poles, A, b, fill((3,), law.K), fill((3, 3), law.Ac), fill((3,), law.S),
                          fill((), law.S_dot_b), eta, np.full(N, inputs.phi),
                          fill((), law.switching_gain)), tuple(reasons)


def run_sweep(
    config: Config,
    speeds: np.ndarray,
    *,
    params: VehicleParams | None = None,
    model: Model | None = None,
    on_stage: Callable[[str], None] | None = None,
) -> SweepResult:
    """Run the sweep over ``speeds``.

    Parameters
    ----------
    config : Config
        Scenario (vehicle, design inputs, manoeuvre, ``[sweep]`` thresholds).
    speeds : ndarray (N,)
        Speeds, m/s (> 0).
    params, model : optional
        Pre-loaded vehicle parameters and compiled model.
    on_stage : callable, optional
        Called with each stage name of :data:`STAGES` when that stage is done (progress).

    Returns
    -------
    SweepResult

    Raises
    ------
    ConfigError or UsageError
        Before any work, for inputs that cannot be swept (:func:`auvcli.sweep.validate.check_grid`).
    """
    done = on_stage or (lambda s: None)
    sec = config.section("sweep")
    sp = np.asarray(speeds, float)
    inputs = check_grid(config, sp)
    params = params or config.vehicle.load()
    model = model or compile_model(params)
    tp = trim(params, sp, model=model, require_feasible=False)
    done("trim")
    num = numeric(params, tp, model=model).yaw()
    ana = analytic_yaw(params, sp)
    done("linearise")
    law, dreason = _design_all(num if inputs.model == "numeric" else ana, inputs)
    done("design")
    man = config.section("simulation")
    good = np.array([not r for r in dreason])
    safe = law if good.all() else dataclasses.replace(
        law, K=np.where(good[:, None], law.K, 0.0), S=np.where(good[:, None], law.S, 1.0 / np.sqrt(3)),
        switching_gain=np.where(good, law.switching_gain, 0.0))
    sim = simulate_sweep(params, model, safe, tp, man)
    if not good.all():  # a speed without a design has no closed loop: no metrics
        sim = dataclasses.replace(sim, metrics={k: np.where(good, v, np.nan) for k, v in sim.metrics.items()})
    done("simulate")
    feasible, reason = assess(
        tp.reason, dreason, sim.metrics["saturation_fraction"],
        np.radians(sim.metrics["heading_error_final_deg"]), np.isfinite(sim.metrics["diverged_time_s"]),
        max_saturation_fraction=sec.max_saturation_fraction, course_tolerance=sec.course_tolerance)
    return SweepResult(sp, tp, num, ana, law, dreason, sim, feasible, reason, inputs, man,
                       sec.max_saturation_fraction, sec.course_tolerance)


def _deg(x) -> float:
    """Radians to degrees, rounded to 9 decimals (30 deg, not 29.999999999999996)."""
    return round(float(np.degrees(x)), 9)


def manoeuvre_record(man) -> dict:
    """JSON-ready description of a ``[simulation]`` manoeuvre (degrees rounded to 1e-9)."""
    c = man.course
    return {"duration_s": man.duration, "dt_s": man.dt, "switching": man.switching,
            "initial_heading_deg": _deg(man.initial_heading),
            "course_times_s": list(c.times_s), "course_deg": [_deg(h) for h in c.headings_rad],
            "disturbance": dataclasses.asdict(man.disturbance), "current_ned_mps": list(man.current_ned),
            "actuator_lag": man.actuator_lag, "rudder_saturation": man.rudder_saturation,
            "settling_band_deg": _deg(man.settling_band)}


def propeller_limit_rpm(params: VehicleParams) -> float:
    """The vehicle's propeller limit, rpm (for display)."""
    return float(params.propeller_limit) * RPM_PER_RAD_S
