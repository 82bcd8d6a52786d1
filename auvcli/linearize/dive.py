"""The diving plane: the analytic (small-perturbation) models and their comparison with the linearisation.

:func:`analytic_dive` (states w, q, theta, z; stern plane) and :func:`analytic_dive_reduced`
(the Healey-Lienard model, w = 0) from the hydrodynamic derivatives; :func:`dive_model_comparison`
sets them beside the numeric linearisation (:func:`auvcli.linearize.numeric`) per speed.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import pandas as pd

from auvcli.linearize import (
    DIVE_INPUTS,
    DIVE_REDUCED_STATES,
    DIVE_STATES,
    LinearModel,
    analytic_speeds,
    batched,
    numeric,
    plane_model,
)
from auvcli.vehicle.dynamics import Model
from auvcli.vehicle.models import compile_model, for_params
from auvcli.vehicle.params import VehicleParams


def dive_coefficients(params: VehicleParams, speed: float | np.ndarray) -> dict[str, np.ndarray]:
    """Dimensional heave/pitch coefficients of the diving plane at speed u0.

    The small-perturbation counterparts of :func:`eq8_coefficients` for the diving plane
    (u = u0, v = p = r = phi = 0, theta = 0): the added masses and the linear heave and
    pitch derivatives scaled with r2..r5 as in the model, and the hydrostatic pitch
    stiffness.

    Parameters
    ----------
    params : VehicleParams
        Single-vehicle or batched parameters.
    speed : float or array_like
        Forward speed u0, m/s (only the stern-plane terms depend on it).

    Returns
    -------
    dict
        ``Zwdot, Zqdot, Mwdot, Mqdot`` (added-mass derivatives, kg, kg m, kg m^2),
        ``Zw, Zq, Mw, Mq`` (per unit u0: Z_w u0 is the heave force per m/s of w),
        ``Zds, Mds`` (stern-plane force and moment per rad, with the u0^2 factor),
        ``Mtheta`` (pitch moment per rad of theta, -(z_G W - z_B B), N m; < 0 restoring)
        and ``Ztheta`` (heave force per rad, -(W - B) sin 0 = 0).
    """
    for_params(params).check_analytic("dive", "analytic linearisation")  # the NPS AUV II's derivatives only
    u0 = np.asarray(speed, float)
    rho, L, d = params.water_density, params.length, params.derivatives
    h = 0.5 * rho
    zero = 0 * u0
    W, B = np.asarray(params.weight, float), np.asarray(params.buoyancy, float)
    return {
        "Zwdot": h * d["Zwdot"] * L**3 + zero, "Zqdot": h * d["Zqdot"] * L**4 + zero,
        "Mwdot": h * d["Mwdot"] * L**4 + zero, "Mqdot": h * d["Mqdot"] * L**5 + zero,
        "Zw": h * d["Zw"] * L**2 + zero, "Zq": h * d["Zq"] * L**3 + zero,
        "Mw": h * d["Muw"] * L**3 + zero, "Mq": h * d["Muq"] * L**4 + zero,
        "Zds": h * d["Zds"] * L**2 * u0**2, "Mds": h * d["Mds"] * L**3 * u0**2,
        "Mtheta": -(params.cg[2] * W - params.cb[2] * B) + zero,
        "Ztheta": 0.0 * (W - B) + zero,
    }


def analytic_dive(params: VehicleParams, speeds: float | np.ndarray) -> LinearModel:
    """The small-perturbation diving-plane model (states w, q, theta, z; stern plane).

    The diving-plane counterpart of eqs. 7-8, linearised about u = u0 with v = p = r =
    phi = theta = 0 (straight, level flight; the propulsion terms carrying epsilon vanish
    there because the trim propeller gives epsilon = 0)::

        M_d [w_dot, q_dot]^T = R [w, q, theta]^T + b_d delta_s

        M_d = [[m - Z_wdot,         -(m x_G + Z_qdot)],
               [-(m x_G + M_wdot),  I_y - M_qdot     ]]
        R   = [[Z_w u0,  (Z_q + m) u0,      0      ],
               [M_w u0,  (M_q - m x_G) u0,  M_theta]]
        b_d = [Z_ds u0^2, M_ds u0^2]^T
        theta_dot = q,        z_dot = w - u0 theta

    with M_theta = -(z_G W - z_B B) (restoring when z_G W > z_B B) and the coefficients
    of :func:`dive_coefficients`. The +m u0 in the heave equation is the rigid-body
    term -m (omega x v), the -m x_G u0 in pitch its moment about the origin; z_dot is the
    NED kinematics z_dot = -u sin(theta) + v cos(theta) sin(phi) + w cos(theta) cos(phi)
    linearised (d/dw = 1, d/dtheta = -u0). Left out, relative to the 6-DOF model: every
    coupling to u, v, p, r (the inertial ones m z_G and the products of inertia; the
    force ones vanish at this trim, see :func:`dive_model_comparison`).

    Parameters and speed check as :func:`auvcli.linearize.analytic_yaw`; returns the
    :class:`LinearModel` of states (w, q, theta, z), input stern_plane.
    """
    u0 = analytic_speeds(speeds)
    c = dive_coefficients(params, u0)
    m, xg, Iy = params.mass, params.cg[0], params.inertia[1]
    S = len(u0)
    Ml = batched(S, (2, 2), {(0, 0): m - c["Zwdot"], (0, 1): -(m * xg + c["Zqdot"]),
                             (1, 0): -(m * xg + c["Mwdot"]), (1, 1): Iy - c["Mqdot"]})
    R = batched(S, (2, 3), {(0, 0): c["Zw"] * u0, (0, 1): (c["Zq"] + m) * u0, (0, 2): c["Ztheta"],
                            (1, 0): c["Mw"] * u0, (1, 1): (c["Mq"] - m * xg) * u0, (1, 2): c["Mtheta"]})
    bb = np.stack([c["Zds"], c["Mds"]], -1)[..., None]
    # theta_dot = q, z_dot = w - u0 theta
    return plane_model(Ml, R, bb, {(2, 1): 1.0, (3, 0): 1.0, (3, 2): -u0}, DIVE_STATES, DIVE_INPUTS, u0)


def analytic_dive_reduced(params: VehicleParams, speeds: float | np.ndarray) -> LinearModel:
    """The reduced Healey-Lienard (1993) diving model (states q, theta, z; stern plane).

    w is neglected as Healey & Lienard do: w = 0 and w_dot = 0 in the pitch equation, the
    heave equation dropped, so::

        (I_y - M_qdot) q_dot = (M_q - m x_G) u0 q + M_theta theta + M_ds u0^2 delta_s
        theta_dot = q,        z_dot = -u0 theta

    This differs from the q, theta, z block of :func:`analytic_dive` only through the
    heave-pitch inertial coupling m x_G + Z_qdot, m x_G + M_wdot (with both zero the two
    are equal).

    Parameters and speed check as :func:`auvcli.linearize.analytic_yaw`; returns the
    :class:`LinearModel` of states (q, theta, z), input stern_plane.
    """
    u0 = analytic_speeds(speeds)
    c = dive_coefficients(params, u0)
    m, xg, Iy = params.mass, params.cg[0], params.inertia[1]
    Iq = Iy - c["Mqdot"]
    S = len(u0)
    A = batched(S, (3, 3), {(0, 0): (c["Mq"] - m * xg) * u0 / Iq, (0, 1): c["Mtheta"] / Iq, (1, 0): 1.0, (2, 1): -u0})
    B = batched(S, (3, 1), {(0, 0): c["Mds"] / Iq})
    return LinearModel(A, B, DIVE_REDUCED_STATES, DIVE_INPUTS, u0, "analytic")


def _sorted_eigs(A: np.ndarray) -> np.ndarray:
    ev = np.linalg.eigvals(A)
    out = np.array([sorted(e, key=lambda z: (-round(z.real, 12), round(z.imag, 12))) for e in ev])
    return np.where(np.abs(out.imag) < 1e-14, out.real, out) + 0j


def _rel_diff(other: np.ndarray, ref: np.ndarray, zero_tol: float = 1e-12) -> np.ndarray:
    """|other - ref| / |ref| where ref is non-zero, NaN elsewhere."""
    nz = np.abs(ref) > zero_tol
    out = np.full(ref.shape, np.nan)
    out[nz] = np.abs(other - ref)[nz] / np.abs(ref[nz])
    return out


def controllability(lm: LinearModel) -> tuple[np.ndarray, np.ndarray]:
    """Rank of [b, A b, ...] and the PBH margin of each model of a batch.

    Parameters
    ----------
    lm : LinearModel
        Single-input models.

    Returns
    -------
    rank : ndarray of int, (S,)
        Rank of the controllability matrix (numpy's default tolerance).
    pbh_margin : ndarray, (S,)
        min over the eigenvalues lambda of A of sigma_min([lambda I - A, b]) divided by
        ||[A, b]||_2: 0 for an uncontrollable mode, of order 1e-2..1 for a well
        controllable one (scale-free).
    """
    S, n = lm.A.shape[0], lm.A.shape[1]
    rank = np.empty(S, int)
    margin = np.empty(S)
    for i in range(S):  # a few 4x4 problems, not a hot path
        A, b = lm.A[i], lm.B[i]
        C = np.concatenate([np.linalg.matrix_power(A, k) @ b for k in range(n)], 1)
        rank[i] = np.linalg.matrix_rank(C)
        scale = np.linalg.norm(np.concatenate([A, b], 1), 2)
        margin[i] = min(np.linalg.svd(np.concatenate([lam * np.eye(n) - A, b], 1), compute_uv=False)[-1]
                        for lam in np.linalg.eigvals(A)) / scale
    return rank, margin


def inertial_coupling(model: Model, plane: tuple[int, ...] = (2, 4),
                      others: tuple[int, ...] = (0, 1, 3, 5)) -> np.ndarray:
    """kappa = max |M_io| / sqrt(M_ii M_oo), i in ``plane``, o in ``others`` (mass matrix M).

    Parameters
    ----------
    model : Model
        Compiled model (single or batched).
    plane, others : tuple of int
        Indices of nu = (u, v, w, p, q, r); default the diving plane (w, q) against the rest.

    Returns
    -------
    ndarray
        Shape of the parameter batch (a 0-d array for one vehicle).
    """
    M = np.asarray(model.M)
    d = np.sqrt(np.diagonal(M, axis1=-2, axis2=-1))
    C = np.abs(M) / (d[..., :, None] * d[..., None, :])
    return C[..., list(plane), :][..., list(others)].max(axis=(-2, -1))


@dataclasses.dataclass(frozen=True)
class DiveComparison:
    """Numeric, analytic and reduced diving-plane models side by side, per speed.

    Attributes
    ----------
    speed : ndarray, (S,)
        Trim speeds, m/s.
    numeric, analytic : LinearModel
        The (w, q, theta, z) models: the block of the 6-DOF linearisation and
        :func:`analytic_dive`.
    reduced_numeric, reduced_analytic : LinearModel
        The (q, theta, z) models: :meth:`LinearModel.dive_reduced` of the numeric one and
        :func:`analytic_dive_reduced` (Healey-Lienard).
    rel_A_analytic, rel_B_analytic : ndarray, (S, 4, 4) and (S, 4, 1)
        |analytic - numeric| / |numeric| per entry (NaN where the numeric entry is 0).
    rel_A_reduced, rel_B_reduced : ndarray, (S, 3, 3) and (S, 3, 1)
        The same for the Healey-Lienard model against the reduced numeric one.
    eig_numeric, eig_analytic : ndarray, complex, (S, 4)
        Open-loop eigenvalues (real part descending).
    eig_reduced_numeric, eig_reduced_analytic : ndarray, complex, (S, 3)
        Open-loop eigenvalues of the reduced models.
    ctrb_rank, pbh_margin : dict of str to ndarray (S,)
        Controllability of (A, b) of each model (keys numeric, analytic,
        reduced_numeric, reduced_analytic); see :func:`controllability`.
    kappa : float
        Largest normalised inertial coupling between (w, q) and (u, v, p, r); the
        analytic model's error is predicted to be O(kappa^2).
    explanation : str
        Why the models differ, with the measured numbers.
    """

    speed: np.ndarray
    numeric: LinearModel
    analytic: LinearModel
    reduced_numeric: LinearModel
    reduced_analytic: LinearModel
    rel_A_analytic: np.ndarray
    rel_B_analytic: np.ndarray
    rel_A_reduced: np.ndarray
    rel_B_reduced: np.ndarray
    eig_numeric: np.ndarray
    eig_analytic: np.ndarray
    eig_reduced_numeric: np.ndarray
    eig_reduced_analytic: np.ndarray
    ctrb_rank: dict
    pbh_margin: dict
    kappa: float
    explanation: str

    def __len__(self) -> int:
        return len(self.speed)

    def max_rel(self) -> dict[str, np.ndarray]:
        """Largest relative entry difference per speed: keys A_analytic, B_analytic, A_reduced, B_reduced."""
        f = lambda a: np.nanmax(a.reshape(len(self), -1), axis=1)  # noqa: E731
        return {"A_analytic": f(self.rel_A_analytic), "B_analytic": f(self.rel_B_analytic),
                "A_reduced": f(self.rel_A_reduced), "B_reduced": f(self.rel_B_reduced)}

    def to_pandas(self) -> pd.DataFrame:
        """One row per speed: largest relative differences, slowest non-zero poles, controllability."""
        mr = self.max_rel()
        data: dict[str, object] = {"speed_mps": self.speed}
        for k, v in mr.items():
            data[f"max_rel_{k}"] = v
        for name, ev in (("numeric", self.eig_numeric), ("analytic", self.eig_analytic),
                         ("reduced_numeric", self.eig_reduced_numeric),
                         ("reduced_analytic", self.eig_reduced_analytic)):
            data[f"zero_pole_{name}"] = np.abs(ev).min(axis=1)
            data[f"slowest_real_{name}"] = np.array([e[np.abs(e) > 1e-9].real.max() for e in ev])
        for k in self.ctrb_rank:
            data[f"ctrb_rank_{k}"] = self.ctrb_rank[k]
            data[f"pbh_margin_{k}"] = self.pbh_margin[k]
        import pandas as pd

        return pd.DataFrame(data)

    def record(self, i: int = 0) -> dict:
        """JSON-ready dict of speed ``i`` (eigenvalues as [re, im] pairs)."""
        c = lambda e: [[float(z.real), float(z.imag)] for z in e]  # noqa: E731
        mr = self.max_rel()
        return {"speed_mps": float(self.speed[i]),
                "max_rel": {k: float(v[i]) for k, v in mr.items()},
                "eigenvalues": {"numeric": c(self.eig_numeric[i]), "analytic": c(self.eig_analytic[i]),
                                "reduced_numeric": c(self.eig_reduced_numeric[i]),
                                "reduced_analytic": c(self.eig_reduced_analytic[i])},
                "ctrb_rank": {k: int(v[i]) for k, v in self.ctrb_rank.items()},
                "pbh_margin": {k: float(v[i]) for k, v in self.pbh_margin.items()},
                "kappa": self.kappa, "explanation": self.explanation}


def dive_model_comparison(params: VehicleParams, speeds: float | np.ndarray, *,
                          model: Model | None = None) -> DiveComparison:
    """How far the analytic and reduced diving models are from the numeric one, and why.

    Parameters
    ----------
    params : VehicleParams
        Single-vehicle parameters.
    speeds : float or array_like
        Trim speeds u0, m/s (e.g. the envelope 0.5-1.8 m/s).
    model : Model, optional
        Compiled model of ``params``.

    Returns
    -------
    DiveComparison
    """
    from auvcli.trim import trim

    u0 = np.atleast_1d(np.asarray(speeds, float))
    model = model or compile_model(params)
    num = numeric(params, trim(params, u0, model=model), model=model).dive()
    an = analytic_dive(params, u0)
    rn = num.dive_reduced()
    ra = analytic_dive_reduced(params, u0)
    models = {"numeric": num, "analytic": an, "reduced_numeric": rn, "reduced_analytic": ra}
    ctrb = {k: controllability(v) for k, v in models.items()}
    kappa = float(inertial_coupling(model))
    relA, relB = _rel_diff(an.A, num.A), _rel_diff(an.B, num.B)
    relAr, relBr = _rel_diff(ra.A, rn.A), _rel_diff(ra.B, rn.B)
    ev = {k: _sorted_eigs(v.A) for k, v in models.items()}
    f = lambda a: float(np.nanmax(a))  # noqa: E731
    Ml = np.asarray(model.M)
    mu_wq = float(np.abs(Ml[..., 2, 4]) / np.sqrt(Ml[..., 2, 2] * Ml[..., 4, 4]))
    explanation = (
        f"Analytic (w, q, theta, z) vs numeric: largest relative entry difference "
        f"{max(f(relA), f(relB)):.2e} (kappa^2 = {kappa**2:.2e}). At straight, level trim every "
        "force derivative that would couple the diving plane to u, v, p, r vanishes: the "
        "cross-flow drag is quadratic (|w| w), the propeller terms carry epsilon = 0 at the "
        "trim propeller speed, X_wq w q and the other products are second order, and with "
        "W = B the hydrostatic X_theta is zero. What remains is inertial: the mass-matrix "
        f"entries m z_G (surge-pitch) and -I_xy, -I_yz (pitch-roll, pitch-yaw), largest "
        f"normalised coupling kappa = {kappa:.4f}. The numeric rows use the dive block of "
        "M^-1, the inverse of the Schur complement M_dd - M_do M_oo^-1 M_od, so the "
        "analytic model is off by O(kappa^2). Healey-Lienard reduced (q, theta, z) vs the "
        f"numeric model with the w row and column dropped: up to {max(f(relAr), f(relBr)):.2e}, "
        "because H&L also drop w_dot from the pitch equation, whereas the numeric q row "
        "keeps the heave-pitch added-mass coupling (Z_qdot, M_wdot; normalised "
        f"{mu_wq:.3f}) folded in through M^-1. Neglecting w altogether moves the pitch mode: "
        "the coupled heave-pitch modes of the full model are replaced by one second-order "
        "pitch mode (M_q, M_theta) and the heave mode (Z_w) is gone.")
    return DiveComparison(u0, num, an, rn, ra, relA, relB, relAr, relBr, ev["numeric"],
                          ev["analytic"], ev["reduced_numeric"], ev["reduced_analytic"],
                          {k: v[0] for k, v in ctrb.items()}, {k: v[1] for k, v in ctrb.items()},
                          kappa, explanation)
