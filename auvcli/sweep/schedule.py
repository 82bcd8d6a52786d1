"""The gain-scheduled sliding-mode controller built from a sweep, and its demonstration.

The scheduled law interpolates K, S, the switching gain g, phi and the trim rudder / sway
linearly in the *measured* surge speed u across the sweep's designed speeds (those with a
trim within the actuator limits and a successful design); outside that range the end values
hold. It is flown on the ``[sweep.schedule]`` manoeuvre — the propeller ramps from the trim
rpm of ``start_speed_mps`` to that of ``end_speed_mps`` while the course steps — against
the fixed design of ``fixed_design_speed_mps`` (default: the paper speed nearest the start
speed). Both runs advance in one batch on the project's closed-loop engine
(:func:`auvcli.simulate.loop.run`): a sliding-mode yaw channel with
:class:`~auvcli.simulate.blocks.ScheduledGains` (the fixed run is a one-point table), the
propeller ramp as a reference fed forward to the propeller slot, the rudder saturation and lag,
the disturbance and the current of the sweep's ``[simulation]`` manoeuvre, and the same streaming
metrics as ``auvcli simulate`` plus the RMS heading error of the whole run.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from auvcli.errors import UsageError
from auvcli.linearize import analytic_yaw, numeric
from auvcli.simulate.blocks import (
    Actuator,
    CourseReference,
    FeedForward,
    RampReference,
    Recorder,
    RmsError,
    ScheduledGains,
    SixDofPlant,
    SlidingModeChannel,
    TrackingMetrics,
)
from auvcli.simulate.loop import ClosedLoop, run
from auvcli.simulate.metrics import METRIC_KEYS
from auvcli.simulate.scenario import CourseProfile, course_batch, disturbance_batch, yaw_block_inverse
from auvcli.sweep.run import SweepResult, _design_all
from auvcli.trim import RPM_PER_RAD_S, TrimPoint, trim
from auvcli.vehicle.dynamics import STATE_NAMES, Model
from auvcli.vehicle.params import VehicleParams

SUMMARY_KEYS = (*METRIC_KEYS, "rms_heading_error_deg")


@dataclasses.dataclass(frozen=True)
class ScheduleRun:
    """Traces and metrics of the R runs of the schedule demonstration.

    Attributes
    ----------
    t : ndarray (n,)
        Sample times, s.
    state : ndarray (n, R, 12)
    course : ndarray (n, R)
        Commanded course, rad.
    rudder : ndarray (n, R)
        Rudder applied (after saturation and lag), rad.
    gain : ndarray (n, R)
        Switching gain in use, rad.
    propeller : ndarray (n, R)
        Propeller speed applied, rad/s.
    metrics : dict of ndarray (R,)
        :data:`auvcli.simulate.metrics.METRIC_KEYS` plus ``rms_heading_error_deg`` (whole run).
    """

    t: np.ndarray
    state: np.ndarray
    course: np.ndarray
    rudder: np.ndarray
    gain: np.ndarray
    propeller: np.ndarray
    metrics: dict


@dataclasses.dataclass(frozen=True)
class ScheduleResult:
    """The scheduled and the fixed run.

    Attributes
    ----------
    labels : tuple of str
        ("gain-scheduled", "fixed <u> m/s").
    run : ScheduleRun
        Traces and metrics (run axis second).
    grid : ndarray
        Speeds the schedule interpolates over, m/s.
    manoeuvre : ScheduleManoeuvre
    start_rpm, end_rpm : float
        Propeller ramp end points, rpm.
    conditions : str
        The ``[simulation]`` conditions flown (disturbance, current, rudder lag), in words.
    """

    labels: tuple[str, ...]
    run: ScheduleRun
    grid: np.ndarray
    manoeuvre: object
    start_rpm: float
    end_rpm: float
    conditions: str = ""

    @property
    def description(self) -> str:
        """The manoeuvre in words."""
        m = self.manoeuvre
        steps = ", ".join(f"{np.degrees(c):+g} deg at {t:g} s" for t, c in zip(m.course_times, m.course, strict=True))
        return (f"Propeller ramp {self.start_rpm:.0f} -> {self.end_rpm:.0f} rpm (trims of {m.start_speed:g} and "
                f"{m.end_speed:g} m/s) from {m.ramp_start:g} s over {m.ramp_duration:g} s; course {steps}; "
                f"{m.duration:g} s, dt {m.dt:g} s, tanh law. The scheduled law interpolates K, S, g, phi linearly "
                f"in the measured u over {len(self.grid)} designed speeds {self.grid.min():g}..{self.grid.max():g} "
                f"m/s; the fixed law is the design at {m.fixed_design_speed:g} m/s."
                + (f" {self.conditions}" if self.conditions else ""))

    def summary(self) -> dict:
        """JSON-ready metrics of both runs."""
        runs = []
        for i, lab in enumerate(self.labels):
            r = {"label": lab}
            for k in SUMMARY_KEYS:
                v = float(self.run.metrics[k][i])
                r[k] = int(v) if k == "rudder_reversals" else (v if np.isfinite(v) else None)
            r["final_speed_mps"] = float(self.run.state[-1, i, 0])
            runs.append(r)
        return {"description": self.description, "last_step_s": float(self.manoeuvre.course_times[-1]),
                "grid_mps": self.grid.tolist(), "runs": runs}

    def text(self) -> str:
        """A short text block for the terminal."""
        m = self.manoeuvre
        lines = [f"gain scheduling (speed change {m.start_speed:g} -> {m.end_speed:g} m/s):"]
        for r in self.summary()["runs"]:
            st = "not settled" if r["settling_time_s"] is None else f"settling {r['settling_time_s']:.1f} s"
            lines.append(f"  {r['label']:<18} rms heading error {r['rms_heading_error_deg']:.3f} deg, "
                         f"overshoot {r['overshoot_deg']:.3f} deg, {st}, rudder TV "
                         f"{r['rudder_total_variation_rad']:.3f} rad, saturation {r['saturation_fraction']:.3f}"
                         + (" (it turned more than half a circle past the command: it does not hold the course)"
                            if (r["overshoot_deg"] or 0.0) > 180.0 else ""))
        return "\n".join(lines)

    def figure_data(self) -> tuple[np.ndarray, np.ndarray, dict]:
        """(t, course_deg, runs) for :func:`auvcli.report.sweep_figures.schedule_figure`."""
        r = self.run
        runs = {lab: {"psi_deg": np.degrees(r.state[:, i, 11]), "rudder_deg": np.degrees(r.rudder[:, i]),
                      "u_mps": r.state[:, i, 0], "gain": r.gain[:, i]} for i, lab in enumerate(self.labels)}
        return r.t, np.degrees(r.course[:, 0]), runs


def schedulable(sweep: SweepResult) -> np.ndarray:
    """Speeds the schedule can interpolate over, (N,) bool: a trim within the limits, a design, and a
    closed loop that did not diverge in the sweep's simulation."""
    diverged = np.isfinite(np.asarray(sweep.sim.metrics.get("diverged_time_s", np.full(len(sweep), np.nan))))
    return sweep.trim.feasible & np.isfinite(sweep.law.K).all(axis=1) & ~diverged


def schedule_skip_reason(sweep: SweepResult) -> str:
    """Why the gain-scheduling demonstration cannot run on this sweep ("" when it can).

    It needs at least two schedulable speeds (:func:`schedulable`); a sweep of one speed, or
    one whose speeds are all beyond the propeller limit, skips it with this note instead of
    failing after the whole sweep was computed.
    """
    n = int(schedulable(sweep).sum())
    if n >= 2:
        return ""
    return (f"gain scheduling skipped: it needs at least two sweep speeds with a trim within the actuator limits, "
            f"a design and a closed loop that did not diverge; this sweep has {n}; widen --speeds")


def run_schedule(sweep: SweepResult, params: VehicleParams, model: Model, *,
                 schedule_trim: TrimPoint | None = None) -> ScheduleResult:
    """Fly the scheduled law and the fixed design on the sweep's schedule manoeuvre
    (``sweep.spec.schedule``), with the rudder saturation, lag, disturbance, current and settling
    band of the manoeuvre the sweep flew (``sweep.manoeuvre``).

    Check :func:`schedule_skip_reason` first (the sweep command does, and skips it).

    Parameters
    ----------
    sweep : SweepResult
        The sweep (its laws, and the specs it was run with)
    params : VehicleParams
    model : Model
        Compiled model of ``params``.
    schedule_trim : TrimPoint, optional
        The trim of the start, end and fixed-design speeds as
        :func:`auvcli.sweep.validate.check_schedule` returned it (solved here when not given).

    Raises
    ------
    UsageError
        If fewer than two sweep speeds can be scheduled over.
    InfeasibleError
        If the start or end speed has no trim within the actuator limits (the
        ``[sweep.schedule]`` reader rejects such speeds at load time).
    """
    return fly_schedule(sweep.spec.schedule, sweep.manoeuvre, sweep, params, model, schedule_trim=schedule_trim)


def fly_schedule(man, sim, sweep: SweepResult, params: VehicleParams, model: Model,
                 backend: str = "auto", *, schedule_trim: TrimPoint | None = None) -> ScheduleResult:
    """Fly the scheduled law and the fixed design (specs in, result out; see :func:`run_schedule`).

    Parameters
    ----------
    man : ScheduleManoeuvre
        The speed-change manoeuvre.
    sim : SimulationSection
        Rudder saturation, actuator lag, disturbance, current, sway reference, settling band.
    sweep : SweepResult
    params : VehicleParams
    model : Model
    backend : {"auto", "numba", "numpy"}
        Plant derivative. ``auto`` (default): the numba kernel when installed, and then
        :func:`auvcli.simulate.loop.run` flies the compiled loop (every block of
        :func:`schedule_loop` has a compiled form); it equals the NumPy loop to 1e-12
        (tests/unit/test_compiled_loop.py, tests/unit/test_sweep_schedule.py).
    schedule_trim : TrimPoint, optional
        The trim of ``[start, end, fixed_design]`` speeds of ``man`` in one batch (the result of
        :func:`auvcli.sweep.validate.check_schedule`); used when its speeds are those and all are
        feasible, else the trim is solved here (the same batch gives the same bits).
    """
    ok = schedulable(sweep)
    if ok.sum() < 2:
        raise UsageError(schedule_skip_reason(sweep))
    idx = np.flatnonzero(ok)
    law = dataclasses.replace(sweep.law, speed=sweep.law.speed[idx], A=sweep.law.A[idx], b=sweep.law.b[idx],
                              K=sweep.law.K[idx], Ac=sweep.law.Ac[idx], S=sweep.law.S[idx],
                              S_dot_b=sweep.law.S_dot_b[idx], eta=sweep.law.eta[idx], phi=sweep.law.phi[idx],
                              switching_gain=sweep.law.switching_gain[idx])
    sched = ScheduledGains.scheduled(law, sweep.trim.inputs[idx, 0], _yaw_trim(sweep.trim.state[idx]))
    # trims of the start, end and fixed-design speeds (one batch), and the fixed law
    speeds = np.array([man.start_speed, man.end_speed, man.fixed_design_speed], float)
    tp = schedule_trim
    if tp is None or not (np.array_equal(tp.speed, speeds) and bool(np.all(tp.feasible))):
        tp = trim(params, speeds, model=model)
    numeric_model = sweep.inputs.model.name == "numeric"
    lm = numeric(params, tp, model=model).yaw() if numeric_model else analytic_yaw(params, tp.speed)
    fixed_law, _ = _design_all(lm, sweep.inputs)
    fixed_law = fixed_law.index(2)
    fixed = ScheduledGains.fixed(fixed_law, tp.inputs[2:3, 0], _yaw_trim(tp.state[2:3]))
    eta = np.array([float(np.interp(man.start_speed, law.speed, law.eta)), fixed_law.eta[0]])
    n1, n2 = tp.inputs[0, 2], tp.inputs[1, 2]
    x0 = np.repeat(tp.state[:1], 2, axis=0)
    loop = schedule_loop(man, sim, ScheduledGains.concat([sched, fixed]), eta, x0, np.repeat(tp.inputs[:1], 2, 0),
                         n1, n2, params, model, backend)
    res = run(loop, x0, dt=man.dt, n_steps=max(1, int(round(man.duration / man.dt))))
    tr = res.outputs["trace"]
    metrics = res.outputs["metrics"]
    metrics["diverged_time_s"] = res.diverged_time  # this run raises on divergence instead
    out = ScheduleRun(tr["t"], tr["x"], tr["psi_d"], np.ascontiguousarray(tr["act"][:, :, 0]), tr["yaw.gain"],
                      np.ascontiguousarray(tr["act"][:, :, 2]), metrics)
    labels = ("gain-scheduled", f"fixed {man.fixed_design_speed:g} m/s")
    return ScheduleResult(labels, out, law.speed.copy(), man, n1 * RPM_PER_RAD_S, n2 * RPM_PER_RAD_S,
                          _conditions(sim))


def _conditions(sim) -> str:
    """The [simulation] conditions of the run in words ("" when there are none)."""
    d = sim.disturbance
    parts = []
    if d.kind != "none" and (d.sway_force_N or d.yaw_moment_Nm):
        extra = {"step": f" from {d.start_s:g} s", "sinusoid": f", period {d.period_s:g} s"}.get(d.kind, "")
        parts.append(f"{d.kind} disturbance Y = {d.sway_force_N:g} N, N = {d.yaw_moment_Nm:g} N m{extra}")
    if any(sim.current_ned):
        parts.append("current " + ", ".join(f"{c:g}" for c in sim.current_ned) + " m/s NED")
    if sim.actuator_lag:
        parts.append("first-order rudder lag")
    if not sim.rudder_saturation:
        parts.append("no rudder saturation")
    return ("Both runs fly the [simulation] section's " + "; ".join(parts) + ".") if parts else ""


def _yaw_trim(state: np.ndarray) -> np.ndarray:
    """Trim values of the yaw channel's states (v, r, psi): (v_trim, 0, 0)."""
    out = np.zeros((len(state), 3))
    out[:, 0] = state[:, 1]
    return out


def schedule_loop(man, sim, gains: ScheduledGains, eta: np.ndarray, x0: np.ndarray, u_trim: np.ndarray,
                  n_start: float, n_end: float, params: VehicleParams, model: Model,
                  backend: str = "auto") -> ClosedLoop:
    """The blocks of the schedule demonstration (R runs, one row of ``gains`` each).

    Course steps of ``man`` -> scheduled sliding-mode yaw channel (tanh) on the rudder, the
    propeller ramp fed forward -> actuator (rudder saturation and lag as ``sim`` says,
    propeller clipped to [0, limit]) -> 6-DOF plant with ``sim``'s disturbance and current ->
    heading metrics, RMS heading error, trace.

    Parameters
    ----------
    man : ScheduleManoeuvre
    sim : SimulationSection
    gains : ScheduledGains
        R runs.
    eta : ndarray, (R,)
        Reaching gain of each run (for the metrics' bounds).
    x0 : ndarray, (R, 12)
        Initial states.
    u_trim : ndarray, (R, 3)
        Initial inputs (the stern plane is held there).
    n_start, n_end : float
        Propeller speeds the ramp runs between, rad/s.
    params : VehicleParams
    model : Model
    backend : {"auto", "numba", "numpy"}
        Plant derivative (``auto``: numba when installed, which lets the compiled loop fly it).
    """
    R = len(gains)
    prof = CourseProfile(tuple(man.course_times), tuple(man.course))
    cb = course_batch([prof] * R, np.zeros(R))
    dist = disturbance_batch([sim.disturbance] * R)
    cur = np.broadcast_to(np.asarray(sim.current_ned, float), (R, 3)).copy()
    cur = cur if np.any(cur) else None
    yaw = SlidingModeChannel(("v", "r", "psi"), gains, np.zeros(R, np.int64), np.zeros(R), eta, 0,
                             water_relative=sim.sway_reference == "water" and cur is not None)
    ramp = RampReference("propeller", np.full(R, n_start), np.full(R, n_end), man.ramp_start, man.ramp_duration)
    act = Actuator.ideal(R).with_slot(2, lower=0.0, upper=float(params.propeller_limit))
    if sim.rudder_saturation:
        act = act.with_slot(0, lower=-float(params.fin_limit), upper=float(params.fin_limit))
    if sim.actuator_lag:
        act = act.with_slot(0, tau=float(params.fin_time_constant))
    phi0 = gains.at(x0[:, STATE_NAMES.index(gains.on)]).phi
    metrics = TrackingMetrics(cb.last_change, cb.last_step, np.full(R, sim.settling_band), phi0, eta,
                              force_map=None if dist.is_zero else yaw_block_inverse(model.M))
    return ClosedLoop(SixDofPlant(model, cur, dist, backend), (CourseReference(cb), ramp),
                      (yaw, FeedForward(2, "propeller")), act, (metrics, RmsError(), Recorder()),
                      np.array(u_trim, float), ("gain-scheduled", "fixed"))

