"""What the paper checks compare: trim, linearisation and design at the paper's operating points
(:func:`reproduce`), and the model evaluation of eq. 22 along the ``[simulation]`` manoeuvre.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from auvcli.control.smc import SlidingModeLaw, design
from auvcli.control.spec import DesignSpec
from auvcli.linearize import LinearModel, analytic_yaw, numeric
from auvcli.paper import published as P
from auvcli.trim import TrimPoint, trim
from auvcli.vehicle.dynamics import Model, compile_model
from auvcli.vehicle.params import VehicleParams


@dataclasses.dataclass(frozen=True)
class Eq22Evaluation:
    """||Delta f|| of eq. 22 evaluated on the model along the ``[simulation]`` manoeuvre.

    Delta f(t) = x_dot(nonlinear 6-DOF model + disturbance) - (A x_err + b delta_err) in the yaw
    rows (v, r, psi), with (A, b) the design's linear model, the controller's law closing the
    loop, f_hat = 0 as in the paper.

    Attributes
    ----------
    speed, eta, norm_S : ndarray, (N,)
        Design speed m/s, reaching gain, ||S||.
    sup_delta_f : ndarray, (N,)
        max_t ||Delta f(t)||.
    sup_nonlinear : ndarray, (N,)
        max_t of the part from the model (nonlinear minus linear, no disturbance).
    sup_disturbance : ndarray, (N,)
        max_t of the disturbance acceleration alone.
    t_at_sup : ndarray, (N,)
        When the maximum occurs, s.
    duration, dt : float
        The manoeuvre, s.
    switching : str
        Switching function flown.
    """

    speed: np.ndarray
    eta: np.ndarray
    norm_S: np.ndarray
    sup_delta_f: np.ndarray
    sup_nonlinear: np.ndarray
    sup_disturbance: np.ndarray
    t_at_sup: np.ndarray
    duration: float
    dt: float
    switching: str

    @property
    def margin(self) -> np.ndarray:
        """eta - ||S|| max ||Delta f|| (eq. 22 holds along the manoeuvre when > 0)."""
        return self.eta - self.norm_S * self.sup_delta_f


@dataclasses.dataclass(frozen=True)
class Reproduction:
    """Everything reproduced for the paper's two operating points.

    Attributes
    ----------
    params : VehicleParams
        The vehicle (from the config).
    model : Model
        Its compiled 6-DOF model.
    speeds : ndarray, (2,)
        The paper's operating speeds, m/s.
    trim : TrimPoint
        Trim at both speeds (eq. 6).
    full : LinearModel
        12-state linearisation at both speeds.
    numeric : LinearModel
        Its yaw plane (eq. 10 at 0.75 m/s).
    analytic : LinearModel
        The small-perturbation model of eqs. 7-8 (eq. 9 at 0.75 m/s).
    law : SlidingModeLaw
        Sliding-mode laws designed from ``numeric`` with the config's poles, eta, phi (eqs. 28, 29).
    law_printed10 : SlidingModeLaw
        The law designed from the *printed* eq. 10 with the paper's printed poles (eqs. 23-25).
    design : object
        The design inputs used (a :class:`~auvcli.control.spec.DesignSpec`).
    eq22 : Eq22Evaluation or None
        The model evaluation of eq. 22 along the manoeuvre (``None`` when not run).
    """

    params: VehicleParams
    model: Model
    speeds: np.ndarray
    trim: TrimPoint
    full: LinearModel
    numeric: LinearModel
    analytic: LinearModel
    law: SlidingModeLaw
    law_printed10: SlidingModeLaw
    design: object = None
    eq22: Eq22Evaluation | None = None

    @functools.cached_property
    def eq5_evidence(self) -> dict[str, float]:
        """Our Euler-rate map T against its definition at the eq. 5 angles
        (:func:`auvcli.paper.checks.references.euler_rate_evidence` at ``EQ5_ANGLES``): computed once per
        reproduction, read by the eq. 5 check and the eq. 5 finding (~20 ms of RK4 steps each time)."""
        from auvcli.paper.checks.references import EQ5_ANGLES, euler_rate_evidence

        return euler_rate_evidence(*EQ5_ANGLES)


def reproduce(params: VehicleParams, speeds=P.PAPER_SPEEDS, spec: DesignSpec | None = None,
              simulation=None) -> Reproduction:
    """Trim, linearise and design at the paper's operating points with the config's design inputs.

    Parameters
    ----------
    params : VehicleParams
        Single-vehicle parameters (from the config: vehicle file and rho).
    speeds : sequence of float
        Operating speeds, m/s (the paper's 0.75 and 1.5 by default).
    spec : DesignSpec, optional
        The config's design inputs (poles, eta rule, phi, Delta f bound, model); the paper's
        (:func:`auvcli.paper.published.paper_design_spec`) when omitted.
    simulation : SimulationSection, optional
        The config's ``[simulation]`` manoeuvre; when given, eq. 22 is evaluated on the model
        along it (:func:`eq22_model_evaluation`).

    Returns
    -------
    Reproduction
    """
    spec = P.paper_design_spec() if spec is None else spec
    sp = np.asarray(speeds, float)
    model = compile_model(params)
    tp = trim(params, sp, model=model)
    full = numeric(params, tp, model=model)
    yaw = full.yaw()
    an = analytic_yaw(params, sp)
    law = design(yaw, spec)
    # eqs. 23-25 are the paper's own chain: printed eq. 10 with the printed design inputs, whatever the config
    law10 = design(P.printed_eq10_model(), P.paper_design_spec())
    rep = Reproduction(params, model, sp, tp, full, yaw, an, law, law10, spec)
    if simulation is not None:
        rep = dataclasses.replace(rep, eq22=eq22_model_evaluation(rep, simulation))
    return rep


def eq22_model_evaluation(rep: Reproduction, simulation) -> Eq22Evaluation:
    """Fly the ``[simulation]`` manoeuvre at each design speed and bound ||Delta f|| along it.

    Parameters
    ----------
    rep : Reproduction
    simulation : SimulationSection

    Returns
    -------
    Eq22Evaluation
    """
    from auvcli.simulate.pipeline import fly_manoeuvre

    sim = simulation
    N = len(rep.speeds)
    res = fly_manoeuvre(rep.params, rep.trim, rep.law, sim, switching=[sim.switching] * N, trace_every=1,
                        model=rep.model)
    return eq22_from_trace(rep, res.trace, list(range(N)), sim)


def eq22_from_trace(rep: Reproduction, trace, runs: list[int], simulation) -> Eq22Evaluation:
    """||Delta f|| along traced closed-loop runs of the ``[simulation]`` manoeuvre (one run per design speed).

    Parameters
    ----------
    rep : Reproduction
    trace : Trace
        Every-step trace (``trace_every = 1``) of runs flown with ``rep.law`` and ``simulation``.
    runs : list of int
        Trace column of the run at each of ``rep.speeds``.
    simulation : SimulationSection
        The manoeuvre (its disturbance and current enter Delta f).

    Returns
    -------
    Eq22Evaluation
    """
    from auvcli.simulate.scenario import disturbance_batch

    sim = simulation
    yaw = [1, 5, 11]
    d = disturbance_batch([sim.disturbance])
    t = np.asarray(trace.t, float)
    cur = np.asarray(sim.current_ned, float) if np.any(sim.current_ned) else None
    f = (d.bias[0] + d.step[0] * (t >= d.start[0])[:, None]
         + d.amp[0] * np.sin(d.omega[0] * t + d.phase[0])[:, None])  # (n, 2): Y_d, N_d
    dist = (f @ rep.model.M_inv[:, [1, 5]].T)[:, [1, 5]]  # acceleration of the disturbance in (v, r)
    sups, nls, dists, tmax = [], [], [], []
    for i, j in enumerate(runs):
        x = trace.state[:, j, :]
        u = np.broadcast_to(rep.trim.inputs[i], (len(t), 3)).copy()
        u[:, 0] = trace.rudder_actual[:, j]
        xd = rep.model.derivative(x, u, cur)
        lin = ((x[:, yaw] - rep.trim.state[i, yaw]) @ rep.law.A[i].T
               + np.outer(u[:, 0] - rep.trim.inputs[i, 0], rep.law.b[i]))
        nl = xd[:, yaw] - lin
        df = nl.copy()
        df[:, :2] += dist
        n = np.linalg.norm(df, axis=1)
        finite = bool(np.all(np.isfinite(n)))
        k = int(np.argmax(n)) if finite else 0
        sups.append(float(n[k]) if finite else float("inf"))
        nls.append(float(np.max(np.linalg.norm(nl, axis=1))))
        dists.append(float(np.max(np.linalg.norm(dist, axis=1))))
        tmax.append(float(t[k]))
    return Eq22Evaluation(rep.speeds.copy(), rep.law.eta.copy(), np.linalg.norm(rep.law.S, axis=1), np.array(sups),
                          np.array(nls), np.array(dists), np.array(tmax), float(sim.duration), float(sim.dt),
                          sim.switching)


def _speed_index(rep: Reproduction, speed: float) -> int:
    hits = np.flatnonzero(np.isclose(rep.speeds, speed))
    if hits.size == 0:
        raise ValueError(f"speed {speed} m/s not among the reproduced speeds {rep.speeds.tolist()}")
    return int(hits[0])
