"""Trim for straight, level flight (paper eq. 6), vectorised over speeds.

Bounds: the solver searches within wide physical bounds (fins +-90 deg, propeller up to
20x its limit, attitude +-45 deg, |v|, |w| <= u0) and the result is then checked against
the actuator limits of the vehicle data. A speed whose trim lies outside them is flagged
``feasible=False`` with the reason (e.g. the rpm it would need); :func:`trim` refuses it
with :class:`InfeasibleError` unless ``require_feasible=False``.

For each commanded surge speed u0 the unknowns are the inputs (rudder, stern plane,
propeller) and the free attitude and velocities (phi, theta, v, w); p = q = r = 0. The
residual is nu_dot = 0 (six equations) plus level flight (z_dot = 0) and no sideslip
(y_dot = 0 at psi = 0).

Solver (``method``): ``"newton"`` (default), a bounded damped Gauss-Newton iteration batched over
the speeds (each speed its own 8 x 7 problem; NumPy only, ~50 ms for 12 speeds), which converges
to the rounding of the equations (residual ~1e-17); when it leaves a speed at a residual >=
:data:`RESIDUAL_TOL` (a bound holds the least-squares minimum: no trim), the call is solved by the
reference instead, so its flagged values and messages are the reference's. ``"least_squares"``: the reference, all
speeds in one bounded ``scipy.optimize.least_squares`` problem (TRF, block-diagonal Jacobian
sparsity), which stops at its tolerances (residual 1e-11 .. 1e-14 at the paper's speeds, worse
with many speeds in one problem) and loads SciPy (~0.3 s). The two agree within the reference's
own error (``tests/unit/test_trim_newton.py``).
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import pandas as pd

from auvcli.errors import InfeasibleError, UsageError
from auvcli.vehicle.dynamics import Model
from auvcli.vehicle.models import compile_model
from auvcli.vehicle.params import VehicleParams

RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)
#: Residual norm (SI: m/s^2, rad/s^2, m/s) below which a trim is accepted.
RESIDUAL_TOL = 1e-9
_UNKNOWNS = ("rudder", "stern_plane", "propeller", "phi", "theta", "v", "w")
_N_RES = 8
#: Speed range of the trim, m/s. Below MIN_SPEED the fins have (almost) no authority
#: (their forces scale with u0^2) and the trim inputs are not unique; above MAX_SPEED the
#: model is far outside its data (the propeller limit is reached near 1.9 m/s anyway).
MIN_SPEED = 0.05
MAX_SPEED = 10.0
#: The propeller search bound, as a multiple of the actuator limit.
SEARCH_PROPELLER_FACTOR = 20.0


@dataclasses.dataclass(frozen=True)
class TrimPoint:
    """Trim solutions for a vector of speeds (leading axis B).

    Attributes
    ----------
    speed : ndarray, (B,)
        Commanded surge speed u0, m/s.
    state : ndarray, (B, 12)
        Trim state (SI; position zero, heading zero).
    inputs : ndarray, (B, 3)
        Trim inputs [rudder rad, stern plane rad, propeller rad/s].
    residual_norm : ndarray, (B,)
        Euclidean norm of the trim residual (nu_dot, z_dot, y_dot), SI.
    feasible : ndarray of bool, (B,)
        Whether a trim exists within the actuator limits.
    reason : tuple of str
        Why a speed is infeasible ("" when feasible).
    required_propeller : ndarray, (B,)
        Propeller speed the trim would need without the rpm limit, rad/s.
    """

    speed: np.ndarray
    state: np.ndarray
    inputs: np.ndarray
    residual_norm: np.ndarray
    feasible: np.ndarray
    reason: tuple[str, ...]
    required_propeller: np.ndarray

    def __len__(self) -> int:
        return len(self.speed)

    @property
    def propeller_rpm(self) -> np.ndarray:
        """Trim propeller speed in rpm (for display)."""
        return self.inputs[:, 2] * RPM_PER_RAD_S

    def to_pandas(self) -> pd.DataFrame:
        """One row per speed, with display units in the column names."""
        import pandas as pd

        return pd.DataFrame({
            "speed_mps": self.speed,
            "rudder_rad": self.inputs[:, 0],
            "stern_plane_rad": self.inputs[:, 1],
            "propeller_rpm": self.propeller_rpm,
            "theta_rad": self.state[:, 10],
            "phi_rad": self.state[:, 9],
            "residual_norm": self.residual_norm,
            "feasible": self.feasible,
            "reason": list(self.reason),
        })

    def record(self, i: int = 0) -> dict:
        """JSON-ready dict of speed ``i``."""
        return {
            "speed_mps": float(self.speed[i]),
            "rudder_rad": float(self.inputs[i, 0]),
            "stern_plane_rad": float(self.inputs[i, 1]),
            "propeller_rpm": float(self.propeller_rpm[i]),
            "propeller_rad_s": float(self.inputs[i, 2]),
            "theta_rad": float(self.state[i, 10]),
            "phi_rad": float(self.state[i, 9]),
            "v_mps": float(self.state[i, 1]),
            "w_mps": float(self.state[i, 2]),
            "residual_norm": float(self.residual_norm[i]),
            "feasible": bool(self.feasible[i]),
            "reason": self.reason[i],
        }

    def select(self, mask: np.ndarray) -> TrimPoint:
        """The subset of speeds where ``mask`` is true (or at the given indices)."""
        idx = np.arange(len(self))[mask]
        return TrimPoint(self.speed[idx], self.state[idx], self.inputs[idx],
                         self.residual_norm[idx], self.feasible[idx],
                         tuple(self.reason[i] for i in idx), self.required_propeller[idx])


def check_speed_range(speeds: np.ndarray, what: str = "trim") -> None:
    """Refuse speeds outside the model's range [MIN_SPEED, MAX_SPEED] (InfeasibleError, exit 3)."""
    sp = np.atleast_1d(np.asarray(speeds, dtype=float))
    ok = (sp >= MIN_SPEED) & (sp <= MAX_SPEED)
    if not ok.all():
        bad = sp[~ok][0]
        why = ("the fins have almost no authority there, so the trim is not unique"
               if bad < MIN_SPEED else "far beyond the propeller limit and the model's data")
        raise InfeasibleError(f"no {what} at {bad:g} m/s: outside the model's speed range "
                              f"[{MIN_SPEED:g}, {MAX_SPEED:g}] m/s ({why})")


def _assemble(z: np.ndarray, speeds: np.ndarray):
    B = len(speeds)
    x = np.zeros((B, 12))
    x[:, 0] = speeds
    x[:, 1] = z[:, 5]
    x[:, 2] = z[:, 6]
    x[:, 9] = z[:, 3]
    x[:, 10] = z[:, 4]
    uin = z[:, :3]
    return x, uin


#: Damped Gauss-Newton iterations of :func:`_newton` (it converges in 4-8 from the neutral guess).
NEWTON_MAX_ITER = 40
#: Step halvings of its line search.
NEWTON_MAX_HALVINGS = 30
#: A speed whose accepted step changes no unknown by more than this fraction of it plus
#: :data:`NEWTON_STEP_FLOOR` of its search box has converged: the next step would be below its rounding.
NEWTON_STEP_TOL = 4 * 2.0 ** -52
#: The absolute part of that test, as a fraction of the search box (an unknown that is zero in exact
#: arithmetic, e.g. the rudder of a symmetric vehicle, shrinks towards 0 by a factor ~10 per step forever).
NEWTON_STEP_FLOOR = 1e-18
#: Singular values of the box-scaled Jacobian below this fraction of the largest count as zero
#: (central differences resolve it to ~1e-10 relative).
NEWTON_RCOND = 1e-9


def _residual(model: Model, speeds: np.ndarray, z: np.ndarray) -> np.ndarray:
    """The trim residual (..., B, 8): nu_dot, z_dot and y_dot at the unknowns ``z`` (..., B, 7)."""
    x = np.zeros(z.shape[:-1] + (12,))
    x[..., 0] = speeds
    x[..., [1, 2, 9, 10]] = z[..., [5, 6, 3, 4]]
    xd = model.derivative(x, z[..., :3])
    return np.concatenate([xd[..., :6], xd[..., 7:9]], axis=-1)


def _newton(model: Model, speeds: np.ndarray, lo: np.ndarray, hi: np.ndarray, z0: np.ndarray):
    """Bounded damped Gauss-Newton, each speed its own 8 x 7 problem, all speeds in one batch.

    Each iteration: the Jacobian by central differences (14 residuals per speed in one model
    call), the Gauss-Newton step from the minimum-norm least-squares solution in the box-scaled
    unknowns (SVD, :data:`NEWTON_RCOND`), the iterate
    projected into the bounds, the step halved until the residual norm decreases. A speed stops
    when its residual is zero, its accepted step is within the rounding of the unknowns
    (:data:`NEWTON_STEP_TOL`), or no halving decreases the residual (a bound holds the minimum).

    Returns
    -------
    z : ndarray, (B, 7)
    norm : ndarray, (B,)
        Residual norm at ``z``.
    """
    B, n = z0.shape
    z = z0.copy()
    r = _residual(model, speeds, z)
    f = np.linalg.norm(r, axis=1)
    scale = np.maximum(np.abs(hi - lo), 1e-3)  # the search box: angles, rad/s, m/s
    eye = np.eye(n)
    going = np.isfinite(f)
    for _ in range(NEWTON_MAX_ITER):
        if not going.any():
            break
        h = 6e-6 * np.maximum(np.abs(z), 1e-2 * scale)  # ~ eps^(1/3) relative steps
        zz = z[None] + np.concatenate([eye, -eye])[:, None, :] * h[None]  # (14, B, 7)
        rr = _residual(model, speeds, zz)
        J = np.moveaxis((rr[:n] - rr[n:]) / (2 * h.T[:, :, None]), 0, -1)  # (B, 8, 7)
        # the unknowns in units of the search box; directions the residual does not see (e.g. the roll
        # angle of a vehicle without roll stiffness) get no step: a free unknown stays at its guess
        step = -(np.linalg.pinv(J * scale[:, None, :], rcond=NEWTON_RCOND) @ r[:, :, None])[..., 0] * scale
        t = np.ones(B)
        todo = going & (f > 0)
        moved = np.zeros(B, bool)  # the accepted step still changed z beyond its rounding
        for _ in range(NEWTON_MAX_HALVINGS):
            trial = np.clip(z + t[:, None] * step, lo, hi)
            big = np.any(np.abs(trial - z) > NEWTON_STEP_TOL * np.abs(z) + NEWTON_STEP_FLOOR * scale, axis=1)
            rt = _residual(model, speeds, trial)
            ft = np.linalg.norm(rt, axis=1)
            ok = todo & (ft < f)
            moved[ok] = big[ok]
            todo &= big  # a step within the rounding that does not decrease the residual: converged
            z[ok], r[ok], f[ok] = trial[ok], rt[ok], ft[ok]
            todo &= ~ok
            if not todo.any():
                break
            t[todo] *= 0.5
        # done: a zero residual, a step within the rounding of z (converged), or no halving decreased it
        going &= moved
    return z, f


#: The solvers of :func:`trim` (``method``).
METHODS = ("newton", "least_squares")


def _solve(model: Model, speeds: np.ndarray, lo: np.ndarray, hi: np.ndarray, nmax: float, method: str):
    """The trim unknowns (B, 7) and residual norms (B,): :func:`_newton`; when it leaves a speed at a
    residual >= :data:`RESIDUAL_TOL` (a bound holds it: no trim), the reference :func:`_least_squares`
    for the whole call, so a call with such a speed gives the reference's values and messages (as
    before the Newton iteration); ``method`` ``"least_squares"``: the reference always."""
    # A neutral initial guess: half the propeller limit, everything else zero.
    z0 = np.zeros((len(speeds), len(_UNKNOWNS)))
    z0[:, 2] = 0.5 * nmax
    z0 = np.clip(z0, lo, hi)
    if method == "least_squares":
        return _least_squares(model, speeds, lo, hi, z0)
    z, res = _newton(model, speeds, lo, hi, z0)
    if not np.all(res < RESIDUAL_TOL):
        return _least_squares(model, speeds, lo, hi, z0)
    return z, res


def _least_squares(model: Model, speeds: np.ndarray, lo: np.ndarray, hi: np.ndarray, z0: np.ndarray):
    """The reference solver: all speeds in one bounded ``scipy.optimize.least_squares`` problem (TRF,
    block-diagonal Jacobian sparsity); stops at its tolerances (residual ~1e-11 .. 1e-14 at the
    paper's speeds). Returns (z (B, 7), residual norms (B,))."""
    B = len(speeds)

    def resid(zf: np.ndarray) -> np.ndarray:
        return _residual(model, speeds, zf.reshape(B, len(_UNKNOWNS))).ravel()

    from scipy.optimize import least_squares  # lazy: only an infeasible trim (and the tests) load scipy
    from scipy.sparse import block_diag, csr_matrix

    sparsity = block_diag([csr_matrix(np.ones((_N_RES, len(_UNKNOWNS))))] * B, format="csr")
    try:
        sol = least_squares(
            resid, z0.ravel(), bounds=(lo.ravel(), hi.ravel()), method="trf",
            jac_sparsity=sparsity, x_scale="jac", xtol=1e-15, ftol=1e-15, gtol=1e-15,
            max_nfev=100,
        )
    except ValueError as exc:  # e.g. non-finite residuals for absurd parameters
        raise InfeasibleError(f"trim failed: {exc}") from None
    z = sol.x.reshape(B, len(_UNKNOWNS))
    r = sol.fun.reshape(B, _N_RES)
    return z, np.linalg.norm(r, axis=1)


def exceeds(value: float, limit: float, decimals: int = 0) -> tuple[str, str]:
    """``value`` and ``limit`` as text with enough decimals that the excess shows (1500.04 vs 1500).

    Parameters
    ----------
    value, limit : float
        A value above its limit.
    decimals : int
        Fewest decimals shown.

    Returns
    -------
    (str, str)
        The value with the decimals it needs (at most 6), and the limit as ``%g``.
    """
    lim = f"{limit:g}"
    d = decimals
    while d < 6 and float(f"{value:.{d}f}") <= float(lim):
        d += 1
    return f"{value:.{d}f}", lim


def trim(
    params: VehicleParams,
    speeds: float | np.ndarray,
    *,
    model: Model | None = None,
    require_feasible: bool = True,
    alone: bool = False,
    method: str = "newton",
) -> TrimPoint:
    """Trim the vehicle for straight, level flight at each speed (paper eq. 6).

    Parameters
    ----------
    params : VehicleParams
        Vehicle parameters (single, or batched with batch size equal to ``len(speeds)``).
    speeds : float or array_like
        Commanded surge speeds u0, m/s; each must be finite and > 0.
    model : Model, optional
        A compiled model of ``params`` (compiled here when omitted).
    require_feasible : bool
        Raise :class:`InfeasibleError` (exit 3) when any speed has no trim within the
        actuator limits; otherwise return all points with ``feasible`` flags.
    alone : bool
        Solve each distinct speed in a problem of its own, so that its trim is a function of that
        speed alone: the same bytes in any batch, order or split. The Newton iteration treats every
        speed on its own anyway; this matters for the speeds the reference solves (``least_squares``,
        or a speed without a trim), whose joint problem's trust region and scaling couple the speeds
        (a speed's trim then differs with the other speeds of the call). Single vehicle only.
    method : {"newton", "least_squares"}
        The solver (module docstring): the batched Newton iteration, or the reference
        ``scipy.optimize.least_squares`` for every speed.

    Returns
    -------
    TrimPoint
    """
    sp = np.atleast_1d(np.asarray(speeds, dtype=float))
    if sp.ndim != 1 or sp.size == 0:
        raise UsageError("speeds must be a non-empty 1-D array")
    ok = np.isfinite(sp) & (sp > 0)
    if not ok.all():
        bad = sp[~ok][0]
        raise UsageError(f"speed {bad} m/s is not allowed: must be a finite number > 0")
    check_speed_range(sp)
    if method not in METHODS:
        raise UsageError(f"trim: method {method!r} not allowed: one of {', '.join(METHODS)}")
    model = model or compile_model(params)
    B = len(sp)
    fin, nmax = params.fin_limit, params.propeller_limit
    # Search bounds: physically meaningful, wider than the actuator limits, so that a speed
    # beyond the limits still gets a (flagged) solution that says what it would need.
    ang = math.radians(45.0)
    lo = np.tile([-math.pi / 2, -math.pi / 2, 0.0, -ang, -ang, 0.0, 0.0], (B, 1))
    hi = np.tile([math.pi / 2, math.pi / 2, SEARCH_PROPELLER_FACTOR * nmax, ang, ang, 0.0, 0.0],
                 (B, 1))
    lo[:, 5:] = -sp[:, None]
    hi[:, 5:] = sp[:, None]
    if alone:
        if params.batch_shape:
            raise UsageError("trim: alone=True needs a single vehicle")
        uniq, inv = np.unique(sp, return_inverse=True)
        parts = [_solve(model, sp[j:j + 1], lo[j:j + 1], hi[j:j + 1], nmax, method)
                 for j in (int(np.flatnonzero(sp == u)[0]) for u in uniq)]
        z = np.concatenate([p[0] for p in parts])[inv]
        res = np.concatenate([p[1] for p in parts])[inv]
    else:
        z, res = _solve(model, sp, lo, hi, nmax, method)
    required = z[:, 2].copy()
    reasons = []
    for i in range(B):
        msgs = []
        if res[i] >= RESIDUAL_TOL:
            msgs.append(f"no trim found (residual {res[i]:.2e} >= {RESIDUAL_TOL:g})")
        if z[i, 2] > nmax * (1 + 1e-12):
            need, lim = exceeds(z[i, 2] * RPM_PER_RAD_S, nmax * RPM_PER_RAD_S)
            msgs.append(f"propeller would need {need} rpm > {lim} rpm limit")
        if np.any(np.abs(z[i, :2]) > fin * (1 + 1e-12)):
            need, lim = exceeds(math.degrees(np.abs(z[i, :2]).max()), math.degrees(fin), 1)
            msgs.append(f"fins would need {need} deg > {lim} deg limit")
        reasons.append("; ".join(msgs))
    feasible = np.array([not r for r in reasons])
    x, uin = _assemble(z, sp)
    tp = TrimPoint(sp, x, uin.copy(), res, feasible, tuple(reasons), required)
    if require_feasible and not feasible.all():
        i = int(np.flatnonzero(~feasible)[0])
        raise InfeasibleError(f"no trim at {sp[i]:g} m/s within the actuator limits: {reasons[i]}")
    return tp
