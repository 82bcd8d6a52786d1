"""The registry of control laws: names, their design through the one design path, their channel blocks.

Names (``[design] law``, ``follow --laws``, the ``law`` field of every run's JSON):

``smc``
    the paper's law (eqs. 26-28): sigma = S^T e, u = u_trim - K^T e + g sat(sigma / phi),
    g = -eta / (S^T b), sat = tanh (boundary layer) or sign. Unchanged; the paper's default.
``ismc``
    integral sliding mode: the same design (:func:`auvcli.control.smc.design`) on the plane model
    augmented with z, the integral of the tracked error (psi or z),
    A_a = [A 0; c^T 0], b_a = [b; 0], poles = the spec's poles + ``integral_pole``; then
    sigma = S^T e + s_z z, u = u_trim - K^T e - k_z z + g sat(sigma / phi). At an equilibrium
    z_dot = e_tracked = 0: no steady offset under a constant disturbance (a vertical current).
``sta``
    super-twisting (Levant 1993) on the surface of ``smc``: with sigma = S^T e,

        u = u_trim - K^T e - (k1 |sigma|^(1/2) sign(sigma) - v) / (S^T b),   v_dot = -k2 sign(sigma)

    so that on the design model (S^T A_c = 0) sigma_dot = -k1 |sigma|^(1/2) sign(sigma) + x2,
    x2 = v + Delta, x2_dot = -k2 sign(sigma) + Delta_dot, with Delta = (S^T b) d the matched
    disturbance d (input units, rad) in sigma units. The stated bound is on the rate of d:
    |d_dot| <= L_u (rad/s of equivalent fin angle), so L = |S^T b| L_u. Gains: :func:`sta_gains`.
``pid``
    the baseline (:mod:`auvcli.control.pid`).

``all`` expands to every name (:func:`expand`). The channel blocks of the laws and the per-run rows of a
batch that mixes them are built by :mod:`auvcli.simulate.law_channels`.

Your own law: a name ``FILE.py:Name`` or ``module:Name`` (:func:`auvcli.control.user_laws.is_user_law`) is a
user's per-sample equations on one plane, loaded and checked by :mod:`auvcli.control.user_laws` and flown
as that plane's channel by :mod:`auvcli.simulate.blocks.user_law` (``follow --laws``, ``autopilot --laws``
and ``[autopilot] switching``, ``simulate --laws``, ``montecarlo --autopilot coupled --laws``).

Super-twisting gains (Moreno & Osorio 2012, "Strict Lyapunov functions for the super-twisting
algorithm", IEEE TAC 57(4)): with zeta = (|sigma|^(1/2) sign(sigma), x2) and their quadratic
strict Lyapunov function V = zeta^T P zeta, P = 1/2 [[4 k2 + k1^2, -k1], [-k1, 2]],

    V_dot = -(1 / |zeta_1|) zeta^T Q(theta) zeta,
    Q(theta) = [[k1 k2 + k1^3 / 2 + k1 theta, -(k1^2 / 2 + theta)], [-(k1^2 / 2 + theta), k1 / 2]],

where theta = Delta_dot sign(sigma), |theta| <= L (derived here: zeta_dot = (1 / |zeta_1|)
[[-k1/2, 1/2], [theta - k2, 0]] zeta). Q is affine in theta, so Q > 0 on |theta| <= L iff it holds
at theta = +-L: k1 > 0 and det Q(L) = k1^2 (k2 - L) / 2 - L^2 > 0, i.e.

    k1 > 0,   k2 > L + 2 L^2 / k1^2                                      (condition MO)

and then V_dot <= -gamma V^(1/2), gamma = lambda_min(Q) / lambda_max(P)^(1/2) (lambda_min(Q) over
theta = +-L), so sigma = sigma_dot = 0 after at most T = 2 V(zeta_0)^(1/2) / gamma (the paper's
finite-time estimate, with its constant from this P). k2 > L is necessary: v must follow
-Delta at Delta's largest rate. The design picks k1 = c1 L^(1/2) and k2 = m (L + 2 L^2 / k1^2)
(c1 = ``sta_k1_factor``, m = ``sta_k2_margin`` > 1) and prints L, k1, k2 and both margins.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from auvcli.errors import UsageError

if TYPE_CHECKING:  # pragma: no cover
    from auvcli.control.smc import SlidingModeLaw
    from auvcli.linearize import LinearModel

#: Every law, in report order; ``all`` expands to these.
LAWS: tuple[str, ...] = ("smc", "ismc", "sta", "pid")
#: The sliding-mode laws (a surface from :func:`auvcli.control.smc.design`).
SLIDING: tuple[str, ...] = ("smc", "ismc", "sta")
#: What each law is, in words (reports, ``--help``).
DESCRIPTION: dict[str, str] = {
    "smc": "sliding mode, boundary layer (the paper's law)",
    "ismc": "integral sliding mode",
    "sta": "super-twisting (second-order sliding mode)",
    "pid": "PID baseline",
}
#: Defaults of the laws' parameters (``[design]`` / ``[mission.autopilot]`` keys).
DEFAULT_INTEGRAL_POLE = -0.05
DEFAULT_RATE_BOUND = 0.05
DEFAULT_K1_FACTOR = 1.5
DEFAULT_K2_MARGIN = 1.5


def expand(names: str | Sequence[str], choices: Sequence[str] = LAWS) -> tuple[str, ...]:
    """Law names with ``all`` expanded to ``choices`` (order kept, duplicates dropped).

    Parameters
    ----------
    names : str or sequence of str
        Comma-separated or a sequence.
    choices : sequence of str
    """
    items = [x.strip() for x in names.split(",")] if isinstance(names, str) else [str(x) for x in names]
    out: list[str] = []
    for x in items:
        for y in (choices if x == "all" else (x,)):
            if y not in out:
                out.append(y)
    return tuple(out)


def check(name: str, where: str = "law", choices: Sequence[str] = SLIDING) -> str:
    """``name`` when it is one of ``choices`` (UsageError naming ``where`` otherwise)."""
    if name not in choices:
        raise UsageError(f"{where}: value {name!r} not allowed: choose one of {', '.join(choices)}")
    return name


@dataclasses.dataclass(frozen=True)
class LawTuning:
    """Parameters of the laws beyond the paper's (one plane).

    Attributes
    ----------
    integral_pole : float
        Extra closed-loop pole of the ISMC's augmented model, 1/s (< 0, distinct from the poles).
    rate_bound : float
        L_u, stated bound on the rate of the matched disturbance, rad/s of equivalent fin angle (> 0).
    k1_factor : float
        c1 in k1 = c1 L^(1/2) (> 0).
    k2_margin : float
        m in k2 = m (L + 2 L^2 / k1^2) (> 1: condition MO strictly).
    """

    integral_pole: float = DEFAULT_INTEGRAL_POLE
    rate_bound: float = DEFAULT_RATE_BOUND
    k1_factor: float = DEFAULT_K1_FACTOR
    k2_margin: float = DEFAULT_K2_MARGIN

    def __post_init__(self) -> None:
        if not (math.isfinite(self.integral_pole) and self.integral_pole < 0):
            raise UsageError(f"integral_pole: must be < 0 (1/s), got {self.integral_pole!r}")
        if not (math.isfinite(self.rate_bound) and self.rate_bound > 0):
            raise UsageError(f"disturbance_rate_bound: must be > 0 (rad/s), got {self.rate_bound!r}")
        if not (math.isfinite(self.k1_factor) and self.k1_factor > 0):
            raise UsageError(f"sta_k1_factor: must be > 0, got {self.k1_factor!r}")
        if not (math.isfinite(self.k2_margin) and self.k2_margin > 1):
            raise UsageError(f"sta_k2_margin: must be > 1, got {self.k2_margin!r}")


#: The default parameters (every key at its default).
DEFAULT_TUNING = LawTuning()


def sta_gains(L: np.ndarray | float, k1_factor: float = DEFAULT_K1_FACTOR,
              k2_margin: float = DEFAULT_K2_MARGIN) -> tuple[np.ndarray, np.ndarray]:
    """Super-twisting gains k1 = c1 L^(1/2), k2 = m (L + 2 L^2 / k1^2) (condition MO, module docstring).

    Parameters
    ----------
    L : float or ndarray
        Bound on |Delta_dot| in sigma units per s^2 (> 0).
    k1_factor, k2_margin : float
        c1 and m.

    Returns
    -------
    (k1, k2) : ndarray
    """
    L = np.asarray(L, float)
    k1 = k1_factor * np.sqrt(L)
    k2 = k2_margin * (L + 2.0 * L ** 2 / k1 ** 2)
    return k1, k2


def sta_margins(k1, k2, L) -> dict:
    """The gain conditions' margins: ``mo`` = k2 - (L + 2 L^2 / k1^2) (condition MO, sufficient),
    ``necessary`` = k2 - L, and ``k1`` (> 0); positive = holds."""
    k1, k2, L = (np.asarray(a, float) for a in (k1, k2, L))
    with np.errstate(divide="ignore"):
        mo = k2 - (L + 2.0 * L ** 2 / k1 ** 2)
    return {"k1": k1, "mo": mo, "necessary": k2 - L}


def sta_lyapunov(k1: float, k2: float, L: float) -> tuple[np.ndarray, float]:
    """P of V = zeta^T P zeta and gamma = lambda_min(Q) / lambda_max(P)^(1/2) (module docstring;
    gamma <= 0: condition MO fails)."""
    P = 0.5 * np.array([[4.0 * k2 + k1 ** 2, -k1], [-k1, 2.0]])
    qmin = min(float(np.linalg.eigvalsh(np.array([[k1 * k2 + k1 ** 3 / 2 + k1 * th, -(k1 ** 2 / 2 + th)],
                                                  [-(k1 ** 2 / 2 + th), k1 / 2]]))[0]) for th in (-L, L))
    return P, qmin / math.sqrt(float(np.linalg.eigvalsh(P)[-1]))


def sta_time_bound(k1: float, k2: float, L: float, sigma0: float, x2_0: float) -> float:
    """Upper bound T = 2 V(zeta_0)^(1/2) / gamma on the time to sigma = sigma_dot = 0, s (inf when the
    condition fails).

    Parameters
    ----------
    k1, k2, L : float
    sigma0 : float
        sigma at t = 0.
    x2_0 : float
        v + Delta at t = 0 (v_0 = 0: the disturbance at t = 0, sigma units / s).
    """
    P, gamma = sta_lyapunov(k1, k2, L)
    if gamma <= 0:
        return math.inf
    z = np.array([math.sqrt(abs(sigma0)) * np.sign(sigma0), x2_0])
    return 2.0 * math.sqrt(float(z @ P @ z)) / gamma


@dataclasses.dataclass(frozen=True)
class LawDesign:
    """A plane's law: the sliding-mode design it rests on and the law's own gains.

    Attributes
    ----------
    name : str
        One of :data:`SLIDING`.
    design : DesignResult
        The design the channel flies: ``smc``/``sta``: the plane's; ``ismc``: on the augmented model
        (states + ``int_<tracked>``).
    tuning : LawTuning
    L : ndarray, (N,)
        ``sta``: bound on |Delta_dot| in sigma units, |S^T b| L_u.
    k1, k2 : ndarray, (N,)
        ``sta`` gains (zeros otherwise).
    asked_pole : float or None
        ``ismc``: the requested integral pole (``tuning.integral_pole`` is the one placed, re-placed when the
        requested one fails the held-surface condition of :mod:`auvcli.control.integral`).
    """

    name: str
    design: object
    tuning: LawTuning
    L: np.ndarray
    k1: np.ndarray
    k2: np.ndarray
    asked_pole: float | None = None

    @property
    def n(self) -> int:
        """States of the plane (without the integral)."""
        return len(self.design.law.states) - (1 if self.name == "ismc" else 0)

    @property
    def replaced(self) -> bool:
        """``ismc``: the integral pole was re-placed (:mod:`auvcli.control.integral`)."""
        return self.asked_pole is not None and self.asked_pole != self.tuning.integral_pole

    def plane_law(self) -> SlidingModeLaw:
        """The :class:`~auvcli.control.smc.SlidingModeLaw` on the plane's states (ismc: K, S of e)."""
        law = self.design.law
        if self.name != "ismc":
            return law
        n = self.n
        return dataclasses.replace(law, K=law.K[:, :n], S=law.S[:, :n], A=law.A[:, :n, :n], b=law.b[:, :n],
                                   Ac=law.Ac[:, :n, :n], states=law.states[:n])

    def extras(self, i: int = 0) -> dict:
        """The channel's gains beyond the plane law of row ``i``: ``k_z``, ``s_z`` (ismc), ``k1``, ``k2``,
        ``inv_sb`` = 1 / (S^T b) (sta); zeros where the law has none."""
        law = self.design.law
        out = dict.fromkeys(("k_z", "s_z", "k1", "k2", "inv_sb"), 0.0)
        if self.name == "ismc":
            out.update(k_z=float(law.K[i, -1]), s_z=float(law.S[i, -1]))
        elif self.name == "sta":
            out.update(k1=float(self.k1[i]), k2=float(self.k2[i]), inv_sb=1.0 / float(law.S_dot_b[i]))
        return out

    def extras_rows(self) -> dict:
        """:meth:`extras` of every row, as arrays (N,)."""
        rows = [self.extras(i) for i in range(len(self.design))]
        return {k: np.array([r[k] for r in rows]) for k in rows[0]}

    def record(self, i: int = 0) -> dict:
        """JSON-ready dict: the design's record plus the law's name and gains."""
        rec = {"law": self.name, **self.design.law.record(i)}
        if self.name == "ismc":
            rec.update(integral_pole=self.tuning.integral_pole, k_z=float(self.design.law.K[i, -1]),
                       s_z=float(self.design.law.S[i, -1]))
            if self.replaced:
                rec["integral_pole_asked"] = self.asked_pole
        if self.name == "sta":
            m = sta_margins(self.k1[i], self.k2[i], self.L[i])
            rec.update(disturbance_rate_bound_radps=self.tuning.rate_bound, L=float(self.L[i]),
                       k1=float(self.k1[i]), k2=float(self.k2[i]), margin_mo=float(m["mo"]),
                       margin_necessary=float(m["necessary"]), condition="k1 > 0, k2 > L + 2 L^2 / k1^2 "
                       "(Moreno & Osorio 2012 quadratic Lyapunov function)")
        return rec

    def lines(self, i: int = 0) -> list[str]:
        """What ``design`` prints for law ``i`` beyond the paper's lines (empty for ``smc``)."""
        if self.name == "ismc":
            law = self.design.law
            row = ", ".join(f"{s_}" for s_ in law.states)
            return [f"law ismc: integral of the {law.states[-1][4:]} error in the surface, extra pole "
                    f"{self.tuning.integral_pole:g} 1/s: k_z = {law.K[i, -1]:.6g}, s_z = {law.S[i, -1]:.6g}",
                    f"  on [{row}]: K = [{_vec(law.K[i])}], S = [{_vec(law.S[i])}], "
                    f"switching gain {law.switching_gain[i]:.6g}"] + ([
                    f"  integral pole re-placed from {self.asked_pole:g} 1/s: with the integral held the surface "
                    "had a zero slower than it (auvcli.control.integral)"] if self.replaced else [])
        if self.name == "sta":
            m = sta_margins(self.k1[i], self.k2[i], self.L[i])
            ok = "holds" if m["mo"] > 0 else "FAILS"
            return ["law sta: u = u_eq - (k1 |sigma|^1/2 sign(sigma) - v) / (S^T b), v_dot = -k2 sign(sigma)",
                    f"  L = |S^T b| * {self.tuning.rate_bound:g} rad/s = {self.L[i]:.6g} (sigma units / s^2)",
                    f"  k1 = {self.k1[i]:.6g}, k2 = {self.k2[i]:.6g}",
                    f"  Moreno-Osorio condition k2 > L + 2 L^2 / k1^2: margin {float(m['mo']):.6g} ({ok}); "
                    f"necessary k2 > L: margin {float(m['necessary']):.6g}"]
        return []


def _vec(v) -> str:
    return ", ".join(f"{float(x):.6g}" for x in v)


def augmented(linear: LinearModel, tracked: str) -> LinearModel:
    """The plane model with the integral of ``tracked``'s error appended: [A 0; c^T 0], [b; 0].

    Parameters
    ----------
    linear : LinearModel
        Single-input plane model (N, n, n).
    tracked : str
        The tracked state (``psi``, ``z``).
    """
    from auvcli.linearize import LinearModel

    A = np.asarray(linear.A, float)
    N, n, _ = A.shape
    Aa = np.zeros((N, n + 1, n + 1))
    Aa[:, :n, :n] = A
    Aa[:, n, list(linear.states).index(tracked)] = 1.0
    Ba = np.zeros((N, n + 1, 1))
    Ba[:, :n] = np.asarray(linear.B, float)
    return LinearModel(Aa, Ba, (*linear.states, f"int_{tracked}"), tuple(linear.inputs), linear.speed,
                       linear.method)


def design_law(name: str, linear, trim, spec, tuning: LawTuning = DEFAULT_TUNING) -> LawDesign:
    """The law ``name`` of one plane through the one design path (:func:`auvcli.control.design_stage.design_on`).

    Parameters
    ----------
    name : str
        One of :data:`SLIDING`.
    linear : LinearModel
        The plane's single-input model.
    trim : TrimPoint or None
    spec : DesignSpec
    tuning : LawTuning

    Returns
    -------
    LawDesign
    """
    from auvcli.control.design_stage import design_on

    check(name)
    N = len(linear.speed)
    zeros = np.zeros(N)
    if name == "ismc":
        tracked = [s for s in linear.states if s in ("psi", "z")]
        if not tracked:
            raise UsageError(f"law ismc: the plane {list(linear.states)} has no tracked state (psi or z)")
        from auvcli.control.integral import integral_pole

        aug = augmented(linear, tracked[-1])
        pole, d = integral_pole(lambda p: design_on(aug, trim, dataclasses.replace(spec, poles=(*spec.poles, p))),
                                float(tuning.integral_pole), len(linear.states))
        used = tuning if pole == tuning.integral_pole else dataclasses.replace(tuning, integral_pole=pole)
        return LawDesign(name, d, used, zeros, zeros, zeros, asked_pole=float(tuning.integral_pole))
    d = design_on(linear, trim, spec)
    if name == "smc":
        return LawDesign(name, d, tuning, zeros, zeros, zeros)
    return sta_design(d, tuning)


def sta_design(design, tuning: LawTuning = DEFAULT_TUNING) -> LawDesign:
    """The super-twisting law on a sliding-mode design's surface: L = |S^T b| L_u and the gains of
    :func:`sta_gains` (the ``sta`` of :func:`design_law`, for a design already made).

    Parameters
    ----------
    design : DesignResult
    tuning : LawTuning

    Returns
    -------
    LawDesign
    """
    L = np.abs(design.law.S_dot_b) * tuning.rate_bound
    k1, k2 = sta_gains(L, tuning.k1_factor, tuning.k2_margin)
    return LawDesign("sta", design, tuning, L, k1, k2)
