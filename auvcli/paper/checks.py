"""Reproduced numbers against the paper's printed ones: :class:`Check` records with verdicts from evidence.

Every check compares one number with one printed number (or, for eq. 8, whose paper prints
formulas only, with the full 6-DOF model; or, for eq. 22, tests a stated inequality). Two
labels say what it is:

``kind`` (:data:`KINDS`): *what is compared with what*
    ``model-vs-paper``: our model/design (from the config) against the paper; only these count
    as reproduction passes. ``paper-vs-paper``: a relation between the paper's own printed
    numbers (internal consistency of the paper; computed from printed numbers only, with the
    paper's printed design inputs, whatever the config says). ``formula-vs-model``: one of our
    computations against another of ours (internal: eq. 8 on the data file vs the model's
    coefficients, the Euler-rate map vs the rotation matrix). ``config-vs-paper``: a design
    input of the config (poles, eta, phi, the Delta f bound) against the paper's printed input.
``comparison`` (:data:`COMPARISONS`): *how*
    ``published`` (reproduced vs the printed value), ``analytic`` (reproduced vs a reference
    from the model, no printed value), ``condition`` (a margin that must be > 0).

Verdicts (:func:`verdict`, :func:`condition_verdict`), never written as literals:

``pass``
    within the tolerance of ``published.csv`` (and, where a second computation exists, our
    two computations agree);
``published-inconsistency``
    outside the tolerance, but only when the reproduced number was computed two independent
    ways (:mod:`auvcli.paper.evidence`) that agree with each other to the stated
    ``agreement_tol`` *and* both disagree with the printed number: then the paper is wrong,
    not our code;
``fail``
    any other disagreement: one computation only, or our two computations disagree (a bug of
    ours), or a formula-vs-model or config-vs-paper difference.

The model-vs-paper checks use the config: vehicle and rho, ``[design]`` poles, eta rule, phi
and the Delta f bound, and the ``[simulation]`` manoeuvre for the model evaluation of eq. 22
(:func:`eq22_model_evaluation`). :func:`reproduce` runs trim -> linearize -> design once;
:func:`paper_checks` turns the result into the list of checks (no figures, no files: this is
what ``auvcli check`` and the acceptance tests use).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd

from auvcli.control.design_stage import EQ22_RTOL
from auvcli.control.smc import SlidingModeLaw, design
from auvcli.control.spec import DesignSpec
from auvcli.linearize import LinearModel, analytic_yaw, eq8_coefficients, jacobians, numeric
from auvcli.paper import evidence as E
from auvcli.paper import published as P
from auvcli.trim import TrimPoint, trim
from auvcli.vehicle import kinematics
from auvcli.vehicle.dynamics import Model, compile_model
from auvcli.vehicle.params import VehicleParams

STATUSES = ("pass", "fail", "published-inconsistency")
#: What a check compares (see the module docstring); only model-vs-paper passes reproduce the paper.
KINDS = ("model-vs-paper", "paper-vs-paper", "formula-vs-model", "config-vs-paper")
#: Text of each kind, for checks.json readers, ``auvcli check`` and the report.
KIND_TEXT = {
    "model-vs-paper": "our model and design (from the config) vs the printed number: a reproduction",
    "paper-vs-paper": "a relation between the paper's own printed numbers (its internal consistency)",
    "formula-vs-model": "one of our computations vs another (internal: a formula vs the model)",
    "config-vs-paper": "a design input of the config vs the paper's printed input",
}
#: What a check compares (see the module docstring).
COMPARISONS = ("published", "analytic", "condition")
#: Text of each comparison, for checks.json readers and the report.
COMPARISON_TEXT = {
    "published": "reproduced vs the printed value: |reproduced - published| <= tolerance",
    "analytic": "the paper prints a formula only (published = null): reproduced = the formula on the data file, "
                "reference = the same coefficient in the full 6-DOF model, |reproduced - reference| <= tolerance",
    "condition": "an inequality the paper states: published = the printed input, reference = the bound it must "
                 "exceed, reproduced = the margin (published - reference), required > 0; no abs/rel error",
}
#: Tolerance of max |J2 - T| (eq. 5, a relation between exact matrices).
FD_FLOOR = 1e-9
#: Agreement required between T(phi, theta) and T from central differences of R (step 1e-6: error ~1e-10).
T_FD_AGREEMENT = 1e-7
#: Agreement required of the Euler-angle trajectory with the exact attitude (RK4, 100 steps: ~1e-9).
T_TRAJ_AGREEMENT = 1e-6
#: Agreement between two computations of a gain or null vector (3x3, well-conditioned: round-off ~1e-12).
AGREE_RTOL = 1e-8
#: ``published.csv`` notes starting with this mark a printed design input (checked as config-vs-paper).
INPUT_NOTE = "design input"
#: Relative tolerance of the eq. 8 coefficients against the full model (finite differences).
EQ8_RTOL = 1e-6
#: Step of the force Jacobian behind the eq. 8 reference. Small, because the cross-flow drag
#: (~ v|v|) biases a central difference by c h; the forces at trim are small, so round-off is too.
EQ8_STEP = 1e-8
#: Design-model names in the order of the ``input.design_model`` check's index.
DESIGN_MODELS: tuple[str, ...] = ("numeric", "analytic", "printed-eq10")
#: Print precision of a 4-decimal number (used for relations between printed numbers).
PRINT4 = 5e-5
#: Angles (phi, theta) at which the printed eq. 5 J_2 is evaluated, rad.
EQ5_ANGLES = (math.radians(30.0), math.radians(20.0))

#: Table key -> (equation as printed, heading), in report order.
TABLES: dict[str, tuple[str, str]] = {
    "inputs": ("(23)-(29)", "Design inputs: the config's against the printed ones"),
    "eq5": ("(5)", "Euler-rate transform J2 (kinematics)"),
    "eq6": ("(6)", "Trim inputs"),
    "eq8": ("(8)", "Dimensional coefficients (formulas only in the paper)"),
    "eq9": ("(9)", "Analytic yaw-plane model at 0.75 m/s"),
    "eq10": ("(10)", "Numeric (linmod) yaw-plane model at 0.75 m/s"),
    "eq23": ("(23)", "Ackermann K from the printed eq. 10"),
    "eq24": ("(24)", "Closed-loop matrix A_c = A - bK"),
    "eq25": ("(25)", "Sliding surface S (left null vector of A_c)"),
    "eq22": ("(22)", "Switching-gain condition eta > ||S|| ||Delta f||: as printed, and on the model"),
    "eq28": ("(28)", "Control law at 0.75 m/s"),
    "eq29": ("(29)", "Control law at 1.5 m/s"),
}


@dataclasses.dataclass(frozen=True)
class Check:
    """One reproduced number against one printed number.

    Attributes
    ----------
    id : str
        Unique id (the ``published.csv`` id where there is one, e.g. ``"eq10.A.v.r"``).
    equation : str
        Equation number as the paper prints it, e.g. ``"(28)"``.
    quantity : str
        What the number is.
    published : float or None
        The printed number (``None`` when the paper prints only a formula, eq. 8).
    reproduced : float
        Our number.
    tolerance : float
        Absolute tolerance on ``|reproduced - reference|``.
    status : str
        ``pass``, ``fail`` or ``published-inconsistency`` (from :func:`verdict`).
    evidence : str
        How the reproduced number was obtained and, for an inconsistency, what should be
        printed, which relation fails and what holds.
    unit : str
        Unit of the number.
    table : str
        Table key (see :data:`TABLES`).
    kind : str
        What is compared (:data:`KINDS`).
    reference : float or None
        The number compared with when it is not ``published`` (eq. 8), or the bound of a
        condition (eq. 22).
    comparison : str
        ``published``, ``analytic`` or ``condition`` (:data:`COMPARISONS`).
    independent : float or None
        The same number computed a second, independent way (:mod:`auvcli.paper.evidence`).
    agreement_tol : float or None
        How closely ``reproduced`` and ``independent`` must agree.
    tolerance_reason : str
        Why the tolerance is what it is (``published.csv``).
    computed_by : str
        ``module:function`` that built the check (:func:`paper_checks` fills it in), so a
        reader can go from a row of the report to the code behind it.
    """

    id: str
    equation: str
    quantity: str
    published: float | None
    reproduced: float
    tolerance: float
    status: str
    evidence: str
    unit: str = ""
    table: str = ""
    kind: str = "model-vs-paper"
    reference: float | None = None
    comparison: str = ""
    independent: float | None = None
    agreement_tol: float | None = None
    tolerance_reason: str = ""
    computed_by: str = ""

    def __post_init__(self) -> None:
        if not self.comparison:
            object.__setattr__(self, "comparison", "published" if self.published is not None else "analytic")
        if self.comparison not in COMPARISONS:
            raise ValueError(f"comparison must be one of {COMPARISONS}, got {self.comparison!r}")
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {STATUSES}, got {self.status!r}")
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {self.kind!r}")

    @property
    def target(self) -> float | None:
        """The number compared with (``published``, else ``reference``; ``None`` for a condition)."""
        if self.comparison == "condition":
            return None
        return self.published if self.published is not None else float(self.reference)

    @property
    def abs_error(self) -> float | None:
        """|reproduced - target| (``None`` for a condition)."""
        t = self.target
        return None if t is None else abs(self.reproduced - t)

    @property
    def rel_error(self) -> float | None:
        """abs_error / |target| (``None`` when the target is 0 or for a condition)."""
        t = self.target
        return self.abs_error / abs(t) if t is not None and t != 0 else None

    @property
    def agreement(self) -> float | None:
        """|reproduced - independent| (``None`` without a second computation)."""
        return None if self.independent is None else abs(self.reproduced - self.independent)

    def record(self) -> dict:
        """JSON-ready dict (the ``checks.json`` entry)."""
        return {
            "id": self.id, "equation": self.equation, "quantity": self.quantity, "kind": self.kind,
            "published": self.published, "reproduced": self.reproduced,
            "reference": self.reference, "abs_error": self.abs_error, "rel_error": self.rel_error,
            "tolerance": self.tolerance, "tolerance_reason": self.tolerance_reason, "status": self.status,
            "unit": self.unit, "comparison": self.comparison, "independent": self.independent,
            "agreement": self.agreement, "agreement_tol": self.agreement_tol, "evidence": self.evidence,
            "computed_by": self.computed_by,
        }


def _within(a: float, b: float, tol: float) -> bool:
    # a relative slack of 1e-12 on the tolerance absorbs round-off in computing the tolerance
    # itself; a tolerance of 0 (structural zeros and ones) demands exact equality
    return math.isfinite(a) and math.isfinite(b) and abs(a - b) <= tol * (1.0 + 1e-12)


def verdict(target: float, reproduced: float, tolerance: float, independent: float | None = None,
            agreement_tol: float | None = None, *, kind: str = "model-vs-paper") -> str:
    """Status of a comparison, from the evidence.

    Parameters
    ----------
    target : float
        The printed number (or the model reference).
    reproduced : float
        Our number.
    tolerance : float
        Absolute tolerance of ``|reproduced - target|``.
    independent : float, optional
        The same number computed a second, independent way.
    agreement_tol : float, optional
        Required ``|reproduced - independent|`` (needed with ``independent``).
    kind : str
        One of :data:`KINDS`; formula-vs-model and config-vs-paper differences are always ``fail``.

    Returns
    -------
    str
        ``pass`` (within tolerance, and our two computations agree), ``published-inconsistency``
        (both computations agree with each other and both are out of tolerance of the printed
        number) or ``fail`` (anything else).
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    agree = None
    if independent is not None:
        if agreement_tol is None:
            raise ValueError("agreement_tol is required with an independent value")
        agree = _within(reproduced, independent, agreement_tol)
        if not agree:
            return "fail"  # our two computations disagree: a bug of ours, whatever the paper says
    if _within(reproduced, target, tolerance):
        return "pass"
    if agree and kind in ("model-vs-paper", "paper-vs-paper") and not _within(independent, target, tolerance):
        return "published-inconsistency"
    return "fail"


def condition_verdict(margin: float, independent: float | None = None, agreement_tol: float | None = None,
                      *, equality_tol: float = 0.0, kind: str = "model-vs-paper") -> str:
    """Status of a strict inequality ``margin > 0`` (a margin within ``equality_tol`` of 0 does not hold).

    Parameters
    ----------
    margin : float
        Our margin.
    independent : float, optional
        The margin computed a second, independent way.
    agreement_tol : float, optional
        Required agreement of the two margins.
    equality_tol : float
        |margin| up to this is equality (round-off must not decide a strict inequality).
    kind : str
        One of :data:`KINDS`.

    Returns
    -------
    str
    """
    if independent is not None:
        if agreement_tol is None:
            raise ValueError("agreement_tol is required with an independent value")
        if not _within(margin, independent, agreement_tol):
            return "fail"
    if math.isfinite(margin) and margin > equality_tol:
        return "pass"
    if independent is not None and kind in ("model-vs-paper", "paper-vs-paper") and not independent > equality_tol:
        return "published-inconsistency"
    return "fail"


def _check(pid: str, reproduced: float, evidence: str, *, kind: str = "model-vs-paper", table: str | None = None,
           tolerance: float | None = None, floor: float = 0.0, inconsistency_evidence: str = "",
           independent: float | None = None, agreement_tol: float | None = None) -> Check:
    """A check against the printed number ``pid`` of ``published.csv``."""
    pub = P.get(pid)
    tol = max(pub.tolerance() if tolerance is None else tolerance, floor)
    rep = float(reproduced)
    ind = None if independent is None else float(independent)
    st = verdict(pub.value, rep, tol, ind, agreement_tol, kind=kind)
    ev = evidence + (" " + inconsistency_evidence if st == "published-inconsistency" and inconsistency_evidence else "")
    if st == "fail" and ind is not None and not _within(rep, ind, agreement_tol):
        ev += (f" FAIL: our two computations disagree ({rep:.10g} vs independent {ind:.10g}, "
               f"agreement required {agreement_tol:.1e}).")
    return Check(pid, pub.equation, pub.quantity, pub.value, rep, tol, st, ev, pub.unit,
                 table or pid.split(".")[0], kind, independent=ind, agreement_tol=agreement_tol,
                 tolerance_reason=pub.tolerance_reason)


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
    from auvcli.simulate.engine import simulate
    from auvcli.simulate.pipeline import build_batch

    sim = simulation
    N = len(rep.speeds)
    batch = build_batch(rep.params, rep.trim, rep.law, [sim.switching] * N, course=sim.course,
                        disturbance=sim.disturbance, current_ned=sim.current_ned,
                        initial_heading=sim.initial_heading)
    res = simulate(batch, **sim.engine_options(), plant="nonlinear", trace=True, trace_every=1, model=rep.model,
                   backend="auto")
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


# --------------------------------------------------------------------------------------
# the checks, one builder per table


def _speed_index(rep: Reproduction, speed: float) -> int:
    hits = np.flatnonzero(np.isclose(rep.speeds, speed))
    if hits.size == 0:
        raise ValueError(f"speed {speed} m/s not among the reproduced speeds {rep.speeds.tolist()}")
    return int(hits[0])


def euler_rate_evidence(phi: float, theta: float) -> dict[str, float]:
    """How well our Euler-rate map T agrees with its definition (the second computation behind eq. 5).

    Parameters
    ----------
    phi, theta : float
        Angles, rad.

    Returns
    -------
    dict
        ``T_vs_fd``: max |T - T_fd| with T_fd from central differences of R (defining identity
        R^T dR/dt = [omega]x); ``TJ_minus_I``: max |T J_fd - I|; ``trajectory``: the attitude
        error of Theta_dot = T omega along a trajectory (:func:`auvcli.paper.evidence.euler_rate_trajectory_error`).
    """
    T = kinematics.euler_rate_matrix(np.array(phi), np.array(theta))
    J = E.body_rate_map_fd(phi, theta)
    return {"T_vs_fd": float(np.abs(T - np.linalg.inv(J)).max()), "TJ_minus_I": float(np.abs(T @ J - np.eye(3)).max()),
            "trajectory": E.euler_rate_trajectory_error(kinematics.euler_rate_matrix)}


def eq5_checks() -> list[Check]:
    """Eq. 5: our Euler-rate map T verified against the rotation matrix, then the printed J2 against T."""
    phi, th = EQ5_ANGLES
    J2 = kinematics.paper_eq5_j2(np.array(phi), np.array(th))
    T = kinematics.euler_rate_matrix(np.array(phi), np.array(th))
    T_fd = E.euler_rate_from_rotation(phi, th)
    evd = euler_rate_evidence(phi, th)
    at = f"at (phi, theta) = ({math.degrees(phi):g}, {math.degrees(th):g}) deg"
    d_T = float(np.abs(J2 - T).max())
    d_fd = float(np.abs(J2 - T_fd).max())
    d_inv = float(np.abs(J2 @ T - np.eye(3)).max())
    J0 = kinematics.paper_eq5_j2(np.array(0.0), np.array(0.0))
    T0 = kinematics.euler_rate_matrix(np.array(0.0), np.array(0.0))
    d_0 = float(np.abs(J0 - T0).max())
    out = []
    worst = max(evd["T_vs_fd"], evd["TJ_minus_I"])
    st = condition_verdict(T_FD_AGREEMENT - worst, kind="formula-vs-model")
    if st == "pass":
        st = condition_verdict(T_TRAJ_AGREEMENT - evd["trajectory"], kind="formula-vs-model")
    out.append(Check(
        "eq5.T_vs_rotation", "(5)", f"max |T - T_fd|, |T J_fd - I| {at}, and the attitude error of Theta_dot = T omega "
        "along a trajectory (our T against its definition)",
        None, worst, T_FD_AGREEMENT, st,
        f"T(phi, theta) of the model vs T_fd = J_fd^-1, J_fd from central differences of R(phi, theta, psi) "
        f"(R^T dR = [omega]x): max |T - T_fd| = {evd['T_vs_fd']:.1e}, max |T J_fd - I| = {evd['TJ_minus_I']:.1e} "
        f"(required <= {T_FD_AGREEMENT:g}); integrating Theta_dot = T omega for a constant body rate over 2 s "
        f"leaves an attitude error of {evd['trajectory']:.1e} against R0 expm(t [omega]x) (required <= "
        f"{T_TRAJ_AGREEMENT:g}).",
        "-", "eq5", "formula-vs-model", 0.0, "analytic"))
    st = verdict(0.0, d_T, FD_FLOOR, d_fd, T_FD_AGREEMENT, kind="model-vs-paper")
    if st == "published-inconsistency" and out[0].status != "pass":
        st = "fail"  # the two computations of T disagree as matrices (eq5.T_vs_rotation): no verdict on the paper
    inc = (f" The map is computed two ways that agree (T closed form and T_fd from the rotation matrix, "
           f"|T - T_fd| = {evd['T_vs_fd']:.1e}); both differ from the printed J2 by {d_T:.4f}. What holds: "
           f"J2 T = I to {d_inv:.1e}, the printed J2 is the inverse map [p q r] = J2 [phi_dot theta_dot psi_dot].")
    out.append(Check(
        "eq5.J2_equals_T", "(5)", f"max |J2 - T| {at} (eq. 5 claims J2 maps body rates to Euler rates)",
        0.0, d_T, FD_FLOOR, st,
        f"J2 as printed vs T(phi, theta) = [[1, s(phi)t(theta), c(phi)t(theta)], [0, c(phi), -s(phi)], "
        f"[0, s(phi)/c(theta), c(phi)/c(theta)]] (Fossen 2021, eq. 2.29): they differ by {d_T:.4f} {at}; "
        f"independent: |J2 - T_fd| = {d_fd:.4f}." + (inc if st == "published-inconsistency" else ""),
        "-", "eq5", "model-vs-paper", independent=d_fd, agreement_tol=T_FD_AGREEMENT,
        tolerance_reason="exact matrices: only round-off"))
    out.append(Check(
        "eq5.yaw_plane", "(5)", "max |J2 - T| at phi = theta = 0 (yaw plane: r = psi_dot, used by eq. 7)",
        0.0, d_0, 1e-15, verdict(0.0, d_0, 1e-15, kind="model-vs-paper"),
        "Both are the identity at phi = theta = 0, so r = psi_dot and eq. 7 is unaffected by the eq. 5 error.",
        "-", "eq5", "model-vs-paper", tolerance_reason="exact matrices: only round-off"))
    return out


def eq6_checks(rep: Reproduction) -> list[Check]:
    """Eq. 6: trim rudder, stern plane and propeller rpm at both speeds."""
    out = []
    for s in P.PAPER_SPEEDS:
        i = _speed_index(rep, s)
        k = f"{s:g}"
        tp = rep.trim
        out.append(_check(f"eq6.rudder.{k}", tp.inputs[i, 0], f"Trim of the full 6-DOF model (bounded least "
                          f"squares, residual norm <= {float(np.max(tp.residual_norm)):.0e})."))
        out.append(_check(f"eq6.stern.{k}", tp.inputs[i, 1], f"Trim of the full 6-DOF model (bounded least "
                          f"squares, residual norm <= {float(np.max(tp.residual_norm)):.0e})."))
        rpm = float(tp.propeller_rpm[i])
        out.append(_check(
            f"eq6.rpm.{k}", rpm, f"Surge balance prop = 1 gives n = u0/0.012 rad/s = {rpm:.2f} rpm; the paper "
            f"prints {P.get(f'eq6.rpm.{k}').value:g}, i.e. the value truncated to an integer (within 1 rpm)."))
    return out


def eq8_reference(rep: Reproduction, speed: float) -> dict[str, float]:
    """The eq. 8 coefficients as they appear in the full model (mass matrix and force Jacobian).

    Independent of :func:`auvcli.linearize.eq8_coefficients`: the added masses are read off
    the compiled mass matrix M = M_RB + M_A, the damping and control coefficients from a
    central-difference Jacobian of the generalised forces at trim.
    """
    i = _speed_index(rep, speed)
    m, xg, Iz = rep.params.mass, rep.params.cg[0], rep.params.inertia[2]
    M = rep.model.M
    x0, u0 = rep.trim.state[i], rep.trim.inputs[i]
    Fx, Fu = jacobians(rep.model.generalized_forces, x0, u0, rel_step=EQ8_STEP)
    # rows: X Y Z K M N (0..5); states: u v w p q r ... ; input 0 = rudder
    return {
        "Xudot": m - M[0, 0], "Yvdot": m - M[1, 1], "Yrdot": m * xg - M[1, 5],
        "Nvdot": m * xg - M[5, 1], "Nrdot": Iz - M[5, 5],
        "Yv": Fx[1, 1] / speed, "Yr": Fx[1, 5] / speed + m, "Nv": Fx[5, 1] / speed,
        "Nr": Fx[5, 5] / speed + m * xg, "Ydr": Fu[1, 0], "Ndr": Fu[5, 0],
    }


EQ8_FORMULAS = {
    "Yvdot": ("1/2 rho L^3 Y_vdot", "kg", "m - M[v,v]"),
    "Yrdot": ("1/2 rho L^4 Y_rdot", "kg m", "m x_G - M[v,r]"),
    "Yv": ("1/2 rho L^2 Y_v", "kg/m", "(dY/dv)/u0"),
    "Yr": ("1/2 rho L^3 Y_r", "kg", "(dY/dr)/u0 + m"),
    "Xudot": ("1/2 rho L^3 X_udot", "kg", "m - M[u,u]"),
    "Ydr": ("1/2 rho L^2 u0^2 Y_dr", "N/rad", "dY/d(delta_r)"),
    "Nvdot": ("1/2 rho L^4 N_vdot", "kg m", "m x_G - M[r,v]"),
    "Nrdot": ("1/2 rho L^5 N_rdot", "kg m^2", "I_z - M[r,r]"),
    "Nv": ("1/2 rho L^3 N_v", "kg", "(dN/dv)/u0"),
    "Nr": ("1/2 rho L^4 N_r", "kg m", "(dN/dr)/u0 + m x_G"),
    "Ndr": ("1/2 rho L^3 u0^2 N_dr", "N m/rad", "dN/d(delta_r)"),
}


def eq8_checks(rep: Reproduction) -> list[Check]:
    """Eq. 8: each dimensional coefficient (formula on the data file) against the full model.

    The paper prints the formulas, not numbers, so nothing printed is checked here: the
    check is that eq. 8 applied to the data file gives the same coefficients the 6-DOF model
    uses (added masses in M, damping and rudder terms in the force Jacobian at trim).
    Speed-independent coefficients at 0.75 m/s; the u0^2 rudder terms at both speeds.
    """
    out = []
    for s in P.PAPER_SPEEDS:
        coef = eq8_coefficients(rep.params, s)
        ref = eq8_reference(rep, s)
        names = list(EQ8_FORMULAS) if s == P.PAPER_SPEEDS[0] else ["Ydr", "Ndr"]
        for n in names:
            formula, unit, how = EQ8_FORMULAS[n]
            val, r = float(coef[n]), float(ref[n])
            tol = EQ8_RTOL * max(abs(r), 1e-12)
            st = verdict(r, val, tol, kind="formula-vs-model")
            out.append(Check(
                f"eq8.{n}.{s:g}", "(8)", f"bar {n} = {formula} at u0 = {s:g} m/s vs the model's {how}", None,
                val, tol, st,
                f"Reproduced: eq. 8 on the data file (rho = "
                f"{rep.params.water_density:g} kg/m^3, L = {rep.params.length:g} m); compared with the same "
                "coefficient in the full 6-DOF model (mass matrix M, central-difference force Jacobian at trim).",
                unit, "eq8", "formula-vs-model", r, "analytic",
                tolerance_reason="finite-difference Jacobian (step 1e-8) against a closed formula: 1e-6 relative"))
    return out


def _matrix_checks(prefix: str, M: np.ndarray, evidence: str, *, kind: str = "model-vs-paper", floor: float = 0.0,
                   inconsistency=None) -> list[Check]:
    st = ("v", "r", "psi")
    out = []
    for a, row in zip(st, M, strict=True):
        for b, val in zip(st, row, strict=True):
            pid = f"{prefix}.{a}.{b}"
            inc = inconsistency(a, b, val) if inconsistency else ""
            out.append(_check(pid, val, evidence, kind=kind, floor=floor, inconsistency_evidence=inc))
    return out


def _vector_checks(prefix: str, v: np.ndarray, evidence: str, *, kind: str = "model-vs-paper", floor: float = 0.0,
                   inconsistency=None, tolerance: float | None = None) -> list[Check]:
    out = []
    for n, val in zip(("v", "r", "psi"), v, strict=True):
        pid = f"{prefix}.{n}"
        inc = inconsistency(n, val) if inconsistency else ""
        out.append(_check(pid, val, evidence, kind=kind, floor=floor, tolerance=tolerance,
                          inconsistency_evidence=inc))
    return out


def eq9_checks(rep: Reproduction) -> list[Check]:
    """Eq. 9: the analytic (eqs. 7-8) yaw model at 0.75 m/s."""
    i = _speed_index(rep, 0.75)
    ev = "Eqs. 7-8 solved for (v_dot, r_dot) with the data file (small-perturbation model)."
    return (_matrix_checks("eq9.A", rep.analytic.A[i], ev)
            + _vector_checks("eq9.b", rep.analytic.B[i, :, 0], ev))


def eq10_checks(rep: Reproduction) -> list[Check]:
    """Eq. 10: the numeric (linmod) yaw model at 0.75 m/s."""
    i = _speed_index(rep, 0.75)
    ev = ("Central-difference linearisation of the full 6-DOF model at trim (linmod), yaw rows/columns; "
          "the structural 0 and 1 entries are checked exactly (tolerance 0).")
    return (_matrix_checks("eq10.A", rep.numeric.A[i], ev)
            + _vector_checks("eq10.b", rep.numeric.B[i, :, 0], ev))


#: How close eig(A - b K) must be to the requested poles for an independent gain to count, 1/s.
POLE_TOL = 1e-9


def eq23_checks(rep: Reproduction) -> list[Check]:
    """Eq. 23: Ackermann K from the printed eq. 10 and the printed poles {0, -0.41, -0.42}.

    Reproduced by Ackermann's formula (the design's :func:`auvcli.control.placement.acker`);
    independent: the characteristic-polynomial coefficient equations solved directly
    (:func:`auvcli.paper.evidence.gain_by_charpoly`). The evidence also states what defines K:
    the eigenvalues of A - b K (LAPACK, ``numpy.linalg.eigvals``) for the independent K and for
    the printed one. For a single input the K placing n given poles is unique, so the first
    shows the independent K is the answer and the second where the printed K puts the poles;
    the independent K counts only if its eigenvalues are the poles within :data:`POLE_TOL`.
    ``scipy.signal.place_poles`` (a third algorithm) is checked on the printed eq. 10 in the unit
    tests; it is not loaded here (importing ``scipy.signal`` costs ~1.5 s).
    """
    K = rep.law_printed10.K[0]
    A10, b10 = P.matrix("eq10.A"), P.vector("eq10.b")
    Kc = E.gain_by_charpoly(A10, b10, P.PAPER_POLES)
    placed = E.closed_loop_poles(A10, b10, Kc)
    printed = E.closed_loop_poles(A10, b10, P.vector("eq23.K"))
    # the independent gain counts only if it does what defines K: eig(A - b Kc) = the poles
    places = (not np.iscomplexobj(placed)
              and np.allclose(np.sort(placed), np.sort(P.PAPER_POLES), rtol=0.0, atol=POLE_TOL))
    ev = ("Ackermann's formula on the printed eq. 10 (A, b) with the printed poles {0, -0.41, -0.42}; independent: "
          f"the characteristic-polynomial equations solved directly {_fmt(Kc)}, for which A - bK has eigenvalues "
          f"{_fmt(placed)} (LAPACK)" + ("." if places else
                                        f", not the poles (tolerance {POLE_TOL:g}): no independent value."))
    ind = Kc if places else np.full(len(Kc), np.nan)
    inc = f"The printed K does not place the printed poles for eq. 10: with it A - bK has eigenvalues {_fmt(printed)}."
    out = []
    for j, n in enumerate(("v", "r", "psi")):
        agree = AGREE_RTOL * max(1.0, abs(float(K[j])))
        out.append(_check(f"eq23.K.{n}", K[j], ev, kind="paper-vs-paper", independent=ind[j], agreement_tol=agree,
                          inconsistency_evidence=inc))
    return out


def printed_ac_from_eq10() -> np.ndarray:
    """A - b K with A, b of the printed eq. 10 and K of the printed eq. 23."""
    return P.matrix("eq10.A") - np.outer(P.vector("eq10.b"), P.vector("eq23.K"))


def _printed_ac_elementwise() -> list[list[float]]:
    """A - b K from the printed eqs. 10, 23 entry by entry in plain floats (second computation of eq. 24)."""
    st = ("v", "r", "psi")
    return [[P.get(f"eq10.A.{a}.{c}").value - P.get(f"eq10.b.{a}").value * P.get(f"eq23.K.{c}").value
             for c in st] for a in st]


def eq24_checks(rep: Reproduction) -> list[Check]:
    """Eq. 24: A_c = A - b K from the printed eqs. 10 and 23 against the printed A_c."""
    Ac = printed_ac_from_eq10()
    Ac2 = _printed_ac_elementwise()
    Acp = P.matrix("eq24.Ac")
    ev_p = np.sort(np.linalg.eigvals(Acp).real)[::-1]
    ev_c = np.sort(np.linalg.eigvals(Ac).real)[::-1]
    ev = ("A - bK with A, b of the printed (10) and K of the printed (23) (NumPy outer product; independent: "
          "entry by entry).")
    out = []
    for i, a in enumerate(("v", "r", "psi")):
        for j, b in enumerate(("v", "r", "psi")):
            val = float(Ac[i, j])
            inc = (f"Should be {val:.4f}. The relation A_c = A - bK fails for the printed A, b, K; what holds: "
                   f"A - bK has eigenvalues {_fmt(ev_c)} (the requested poles) and the printed A_c has "
                   f"{_fmt(ev_p)}, so the printed A_c has (nearly) the right spectrum but is not A - bK "
                   f"(see finding F24).")
            out.append(_check(f"eq24.Ac.{a}.{b}", val, ev, kind="paper-vs-paper", independent=Ac2[i][j],
                              agreement_tol=1e-12, inconsistency_evidence=inc))
    return out


def eq25_checks(rep: Reproduction) -> list[Check]:
    """Eq. 25: S, the unit left null vector of A_c (from the printed eqs. 10 and 23).

    Reproduced: the design's S (``scipy.linalg.null_space`` of A - b K_acker); independent: the
    eigenvector of A_c^T for lambda = 0 with K from the characteristic polynomial.
    """
    S = rep.law_printed10.S[0]
    A10, b10 = P.matrix("eq10.A"), P.vector("eq10.b")
    Kc = E.gain_by_charpoly(A10, b10, P.PAPER_POLES)
    S2, lam = E.left_null_by_eig(A10 - np.outer(b10, Kc))
    Sp = P.vector("eq25.S")
    res_printed = float(np.abs(Sp @ P.matrix("eq24.Ac")).max())
    res_computed = float(np.abs(Sp @ printed_ac_from_eq10()).max())
    ev = ("Unit left null vector (S_1 > 0) of A - bK from the printed (10) and (23) (the design's null space); "
          f"independent: eigenvector of A_c^T for lambda = {lam:.1e} with K from the characteristic polynomial.")
    out = []
    for j, n in enumerate(("v", "r", "psi")):
        val = float(S[j])

        def inc(val=val):
            return (f"Should be {val:.4f}. The printed S is the null vector of the printed (24) A_c "
                    f"(max |S^T A_c| = {res_printed:.1e}) but not of A - bK from (10), (23) "
                    f"(max |S^T A_c| = {res_computed:.4f}); it inherits the error of (24).")
        out.append(_check(f"eq25.S.{n}", val, ev, kind="paper-vs-paper", independent=S2[j], agreement_tol=AGREE_RTOL,
                          inconsistency_evidence=inc()))
    return out


def eq22_checks(rep: Reproduction) -> list[Check]:
    """Eq. 22, eta > ||S^T|| ||Delta f(x)||, read as printed (strict), twice.

    ``eq22.eta.*`` (paper-vs-paper): the printed eta against the paper's declared bound
    ||Delta f|| < 0.002 with the printed S of (28)/(29); ||S|| by ``numpy.linalg.norm`` and,
    independently, as ``math.fsum`` of squares. The printed S has 4 decimals, so |margin| below
    bound * sqrt(3) * 5e-5 is equality, which the strict inequality does not admit.

    ``eq22.model.*`` (model-vs-paper): the config's eta against ||S|| max ||Delta f|| of the
    model along the manoeuvre (:func:`eq22_model_evaluation`); present when ``rep.eq22`` is.
    """
    out = []
    for s, eq in ((0.75, "eq28"), (1.5, "eq29")):
        eta = P.PAPER_ETA[s]
        Sp = P.vector(f"{eq}.S")
        nS = float(np.linalg.norm(Sp))
        nS2 = math.sqrt(math.fsum(float(v) ** 2 for v in Sp))
        bound = P.PAPER_DELTA_F_BOUND
        need = nS * bound
        margin, margin2 = eta - need, eta - nS2 * bound
        eq_tol = bound * math.sqrt(3.0) * PRINT4
        st = condition_verdict(margin, margin2, 1e-15, equality_tol=eq_tol, kind="paper-vs-paper")
        pid = f"eq22.eta.{s:g}"
        state = "> 0: holds" if margin > eq_tol else ("= 0 within the print precision: only equality, the strict "
                                                       "inequality fails" if margin >= -eq_tol else "< 0: fails")
        ev = (f"(22) requires eta > ||S|| ||Delta f|| with the paper's bound ||Delta f|| < {bound:g} and the printed S "
              f"of {eq[2:]}: {nS:.5f} x {bound:g} = {need:.4g}; eta = {eta:g}: margin {margin:.3g} ({state}; "
              f"|margin| <= {eq_tol:.2g} is equality at the 4-decimal print precision of S).")
        if st == "published-inconsistency":
            ev += (" The text says 'eta must be equal and greater than 0.002' and picks the bound itself, but (22) is "
                   "strict; eta should exceed the bound. There is no uniform margin, so the reaching-time bound "
                   "|sigma(0)|/(eta - ||S|| sup||Delta f||) is unbounded.")
        try:
            pub = P.get(pid)
            unit, reason = pub.unit, pub.tolerance_reason
        except KeyError:
            unit, reason = "rad/s^2", "strict inequality; equality band from the 4-decimal print precision of S"
        out.append(Check(pid, "(22)", f"margin of (22) as printed, eta - ||S|| 0.002, at {s:g} m/s (must be > 0)",
                         eta, margin, eq_tol, st, ev, unit, "eq22", "paper-vs-paper", need, "condition",
                         independent=margin2, agreement_tol=1e-15, tolerance_reason=reason))
    ev22 = rep.eq22
    if ev22 is None:
        return out
    for i, s in enumerate(ev22.speed):
        eta, nS, sup = float(ev22.eta[i]), float(ev22.norm_S[i]), float(ev22.sup_delta_f[i])
        margin = float(ev22.margin[i])
        tol = EQ22_RTOL * eta
        st = condition_verdict(margin, equality_tol=tol, kind="model-vs-paper")
        ev = (f"Flown: the [simulation] manoeuvre ({ev22.duration:g} s, dt {ev22.dt:g} s, {ev22.switching}) on the "
              f"nonlinear 6-DOF model at {s:g} m/s with the design's law; Delta f = x_dot(model + disturbance) - "
              f"(A x + b delta) in the (v, r, psi) rows (f_hat = 0). max ||Delta f|| = {sup:.3e} at t = "
              f"{ev22.t_at_sup[i]:g} s (model nonlinearity alone {ev22.sup_nonlinear[i]:.2e}, disturbance alone "
              f"{ev22.sup_disturbance[i]:.2e}); eta = {eta:g} > ||S|| max||Delta f|| = {nS:.4f} x {sup:.3e} = "
              f"{nS * sup:.3e}? margin {margin:.3g}.")
        out.append(Check(f"eq22.model.{s:g}", "(22)",
                         f"margin of (22) on the model along the manoeuvre, eta - ||S|| max||Delta f||, at {s:g} m/s",
                         eta, margin, tol, st, ev, "rad/s^2", "eq22", "model-vs-paper", nS * sup, "condition",
                         tolerance_reason="strict inequality; |margin| <= 1e-9 eta is equality (round-off)"))
    return out


def law_checks(rep: Reproduction, eq: str, speed: float) -> list[Check]:
    """Eq. 28 (0.75 m/s) or eq. 29 (1.5 m/s): K, switching gain and S of our law (config design inputs)."""
    i = _speed_index(rep, speed)
    law = rep.law
    ev = (f"Designed from our full-model linmod at {speed:g} m/s (rho = {rep.params.water_density:g}) with "
          f"the config's poles {_fmt(law.poles)}, eta = {law.eta[i]:g}, phi = {law.phi[i]:g}.")
    out = _vector_checks(f"{eq}.K", law.K[i], ev, floor=0.0)
    out.append(_check(f"{eq}.gain", law.switching_gain[i],
                      ev + f" Gain -eta/(S^T b), S^T b = {law.S_dot_b[i]:.5f}."))
    out += _vector_checks(f"{eq}.S", law.S[i], ev)
    return out


def input_ids() -> list[str]:
    """Ids of the printed numbers that are design inputs (``published.csv`` note "design input")."""
    return [pid for pid in P.ids("eq") if (P.get(pid).note or "").startswith(INPUT_NOTE)]


def design_inputs(rep: Reproduction) -> list[dict]:
    """The printed design inputs and the values the reproduction used (from the config).

    Returns
    -------
    list of dict
        ``id``, ``equation``, ``quantity``, ``published`` (printed), ``used`` (by the
        design of the checks), ``unit``, ``note``; phi of (28) at 0.75 m/s and of (29) at 1.5.
    """
    used = {"phi": {float(s): float(p) for s, p in zip(rep.law.speed, rep.law.phi, strict=True)}}
    speed_of = {"eq28": 0.75, "eq29": 1.5}
    out = []
    for pid in input_ids():
        pub = P.get(pid)
        eq, name = pid.split(".")[0], pid.split(".")[1]
        val = used.get(name, {}).get(speed_of.get(eq, float("nan")))
        out.append({"id": pid, "equation": pub.equation, "quantity": pub.quantity, "published": pub.value,
                    "used": val, "unit": pub.unit, "note": pub.note})
    return out


def input_checks(rep: Reproduction) -> list[Check]:
    """Config-vs-paper: the design inputs used (config ``[design]``) against the paper's printed inputs.

    A config that designs with other poles, eta, phi or Delta f bound than the paper does not
    reproduce the paper: these checks fail (exactly, tolerance 0), they never count as
    reproduction passes.
    """
    out = []
    sec = rep.design
    ev = "The config's [design] value against the input printed in the paper's section 5."
    for j, p in enumerate(P.PAPER_POLES):
        got = float(np.sort(rep.law.poles)[::-1][j])
        out.append(Check(f"input.pole.{j + 1}", "(23)", f"design pole {j + 1} (1/s)", float(p), got, 0.0,
                         verdict(float(p), got, 0.0, kind="config-vs-paper"), ev, "1/s", "inputs", "config-vs-paper",
                         tolerance_reason="design input: must be the printed value exactly"))
    for s in P.PAPER_SPEEDS:
        i = _speed_index(rep, s)
        got = float(rep.law.eta[i])
        # the proportional rule computes 0.002 * 1.5 / 0.75 in floating point: 1e-15 relative slack
        tol = 1e-15 * P.PAPER_ETA[s]
        out.append(Check(f"input.eta.{s:g}", "(28)" if s == 0.75 else "(29)", f"reaching gain eta at {s:g} m/s",
                         P.PAPER_ETA[s], got, tol, verdict(P.PAPER_ETA[s], got, tol, kind="config-vs-paper"),
                         ev + f" Rule: {sec.eta.text}.", "rad/s^2", "inputs", "config-vs-paper",
                         tolerance_reason="design input: the printed value, up to the rule's floating-point round-off"))
    for pid in input_ids():
        pub = P.get(pid)
        s = 0.75 if pid.startswith("eq28") else 1.5
        got = float(rep.law.phi[_speed_index(rep, s)])
        out.append(Check(pid, pub.equation, pub.quantity, pub.value, got, pub.tolerance(),
                         verdict(pub.value, got, pub.tolerance(), kind="config-vs-paper"), ev, pub.unit, "inputs",
                         "config-vs-paper", tolerance_reason=pub.tolerance_reason))
    got = float(DESIGN_MODELS.index(sec.model.name)) if sec.model.name in DESIGN_MODELS else float(len(DESIGN_MODELS))
    out.append(Check("input.design_model", "(28)", "design model index (0 = numeric linmod, the paper's; "
                     + ", ".join(f"{i} = {m}" for i, m in enumerate(DESIGN_MODELS)) + ")", 0.0, got, 0.0,
                     verdict(0.0, got, 0.0, kind="config-vs-paper"),
                     f"The paper designs (28)/(29) on the linmod of the full model (section 5); the config's [design] "
                     f"model is {sec.model.name!r}. The model-vs-paper checks design on the numeric linmod.", "-",
                     "inputs", "config-vs-paper", tolerance_reason="design input: must be the paper's design model"))
    bound = float(sec.delta_f_bound)
    out.append(Check("input.delta_f_bound", "(22)", "declared bound ||Delta f|| of the eq. 22 assumption",
                     P.PAPER_DELTA_F_BOUND, bound, 0.0,
                     verdict(P.PAPER_DELTA_F_BOUND, bound, 0.0, kind="config-vs-paper"),
                     ev, "rad/s^2", "inputs", "config-vs-paper",
                     tolerance_reason="design input: must be the printed value exactly"))
    return out


def cross_checks(rep: Reproduction) -> list[Check]:
    """Relations between printed numbers that the paper implies: eq. 28 from eqs. 23 and 25 (paper-vs-paper)."""
    out = []
    K10 = rep.law_printed10.K[0]
    Kc = E.gain_by_charpoly(P.matrix("eq10.A"), P.vector("eq10.b"), P.PAPER_POLES)
    i75 = _speed_index(rep, 0.75)
    for n, k in (("v", 0), ("r", 1)):
        pub = P.get(f"eq28.K.{n}")
        val = float(K10[k])
        agree = AGREE_RTOL * max(1.0, abs(val))
        st = verdict(pub.value, val, PRINT4, float(Kc[k]), agree, kind="paper-vs-paper")
        out.append(Check(
            f"eq28.K.{n}.from_eq10", "(28)", f"K[{n}] of (28) vs Ackermann on the printed (10) (= (23))",
            pub.value, val, PRINT4, st,
            f"The text designs (28) from (10); Ackermann on the printed (10) gives {val:.4f} (characteristic "
            f"polynomial: {float(Kc[k]):.4f}; (23) prints {P.get(f'eq23.K.{n}').value:.4f}), the printed (28) has "
            f"{pub.value:.4f}: a {abs(val - pub.value) / abs(pub.value):.2%} difference, against the 4-decimal print "
            f"precision. Our full model gives {rep.law.K[i75, k]:.4f}, "
            f"{abs(rep.law.K[i75, k] - pub.value) / abs(pub.value):.2%} from (28).",
            pub.unit, "eq28", "paper-vs-paper", independent=float(Kc[k]), agreement_tol=agree,
            tolerance_reason="4 printed decimals of both numbers"))
    Sp = P.vector("eq25.S")
    b10 = P.vector("eq10.b")
    g25 = -P.PAPER_ETA[0.75] / float(Sp @ b10)
    g25b = -P.PAPER_ETA[0.75] / math.fsum(float(a) * float(c) for a, c in zip(Sp, b10, strict=True))
    pub = P.get("eq28.gain")
    out.append(Check(
        "eq28.gain.from_eq25", "(28)", "gain of (28) vs -eta/(S^T b) with S of (25) and b of (10)",
        pub.value, g25, pub.tolerance(), verdict(pub.value, g25, pub.tolerance(), g25b, 1e-12, kind="paper-vs-paper"),
        f"With the printed S (25) and b (10) the gain -eta/(S^T b) should be {g25:.4f}; (28) prints {pub.value:.4f}. "
        f"With the S printed inside (28) it is "
        f"{-P.PAPER_ETA[0.75] / float(P.vector('eq28.S') @ b10):.4f}: (28) does not use the S of (25).",
        pub.unit, "eq28", "paper-vs-paper", independent=g25b, agreement_tol=1e-12,
        tolerance_reason=pub.tolerance_reason))
    for n, k in (("v", 0), ("r", 1), ("psi", 2)):
        pub = P.get(f"eq28.S.{n}")
        val = float(Sp[k])
        # no computation: two printed numbers; the second "computation" is the printed value itself
        out.append(Check(
            f"eq28.S.{n}.from_eq25", "(28)", f"S[{n}] inside (28) vs the printed (25)",
            pub.value, val, pub.tolerance(), verdict(pub.value, val, pub.tolerance(), val, 0.0, kind="paper-vs-paper"),
            f"(28) should use the S of (25), {val:.4f}; it prints {pub.value:.4f} (two printed numbers, no "
            f"computation of ours). Our full-model S is {rep.law.S[i75, k]:.4f}.",
            pub.unit, "eq28", "paper-vs-paper", independent=val, agreement_tol=0.0,
            tolerance_reason=pub.tolerance_reason))
    return out


def paper_checks(rep: Reproduction) -> list[Check]:
    """All checks, in report order.

    Parameters
    ----------
    rep : Reproduction
        From :func:`reproduce`.

    Returns
    -------
    list of Check
    """
    groups = ((input_checks, (rep,)), (eq5_checks, ()), (eq6_checks, (rep,)), (eq8_checks, (rep,)),
              (eq9_checks, (rep,)), (eq10_checks, (rep,)), (eq23_checks, (rep,)), (eq24_checks, (rep,)),
              (eq25_checks, (rep,)), (eq22_checks, (rep,)), (law_checks, (rep, "eq28", 0.75)),
              (cross_checks, (rep,)), (law_checks, (rep, "eq29", 1.5)))
    checks = []
    for fn, args in groups:
        by = f"{fn.__module__}:{fn.__name__}"
        checks += [c if c.computed_by else dataclasses.replace(c, computed_by=by) for c in fn(*args)]
    ids = [c.id for c in checks]
    if len(set(ids)) != len(ids):
        raise RuntimeError("duplicate check ids")
    return checks


def counts(checks: list[Check]) -> dict[str, int]:
    """Number of checks per status (all three keys present)."""
    return {s: sum(c.status == s for c in checks) for s in STATUSES}


def counts_by_kind(checks: list[Check]) -> dict[str, dict[str, int]]:
    """Checks per kind and status: ``{kind: {"n": .., "pass": .., "fail": .., "published-inconsistency": ..}}``.

    Only the ``model-vs-paper`` passes are reproduction passes.
    """
    out = {}
    for k in KINDS:
        cs = [c for c in checks if c.kind == k]
        out[k] = {"n": len(cs), **counts(cs)}
    return out


def summary_line(checks: list[Check]) -> str:
    """One sentence: checks by kind and verdict (``auvcli check``, the report, README)."""
    by = counts_by_kind(checks)
    n = counts(checks)
    m = by["model-vs-paper"]
    parts = [f"{len(checks)} checks: {n['pass']} pass, {n['published-inconsistency']} published-inconsistency, "
             f"{n['fail']} fail. Reproduction (model vs paper): {m['pass']} of {m['n']} pass"
             + (f", {m['published-inconsistency']} published-inconsistency" if m["published-inconsistency"] else "")
             + (f", {m['fail']} FAIL" if m["fail"] else "")]
    for k, label in (("paper-vs-paper", "paper vs paper (its internal consistency)"),
                     ("formula-vs-model", "formula vs model (internal)"),
                     ("config-vs-paper", "config inputs vs printed inputs")):
        b = by[k]
        parts.append(f"{label}: {b['n']} ({b['pass']} pass, {b['published-inconsistency']} published-inconsistency, "
                     f"{b['fail']} fail)")
    return "; ".join(parts) + "."


def failed(checks: list[Check]) -> list[Check]:
    """The checks with status ``fail``."""
    return [c for c in checks if c.status == "fail"]


def to_frame(checks: list[Check]) -> pd.DataFrame:
    """The checks as a table (one row per check)."""
    cols = ["id", "equation", "quantity", "kind", "comparison", "published", "reference", "reproduced", "abs_error",
            "rel_error", "tolerance", "status", "unit", "independent", "agreement", "agreement_tol", "tolerance_reason",
            "evidence", "computed_by"]
    return pd.DataFrame([c.record() for c in checks], columns=cols)


def run_checks(params: VehicleParams, spec: DesignSpec | None = None,
               simulation=None) -> tuple[Reproduction, list[Check]]:
    """:func:`reproduce` then :func:`paper_checks` (what ``auvcli check`` runs).

    Parameters
    ----------
    params : VehicleParams
        The config's vehicle (and rho).
    spec : DesignSpec, optional
        The config's design inputs (the paper's when omitted).
    simulation : SimulationSection, optional
        The ``[simulation]`` manoeuvre: evaluate eq. 22 on the model along it (a closed-loop
        run at each paper speed); ``None`` skips those checks.

    Returns
    -------
    (Reproduction, list of Check)
    """
    rep = reproduce(params, spec=spec, simulation=simulation)
    return rep, paper_checks(rep)


def _fmt(v) -> str:
    if np.iscomplexobj(v):  # eigenvalues: a complex pair as a+bj
        parts = (f"{_z(x.real)}{x.imag:+.4f}j" if x.imag else _z(x.real) for x in np.asarray(v))
        return "{" + ", ".join(parts) + "}"
    return "{" + ", ".join(_z(x) for x in np.asarray(v, float)) + "}"


def _z(x: float) -> str:
    """``x`` to 4 decimals, a value that rounds to zero as 0.0000 whatever its sign (BLAS-independent)."""
    return f"{round(float(x), 4) + 0.0:.4f}"
