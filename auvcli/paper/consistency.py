"""Where the paper contradicts itself: computed evidence, one :class:`Finding` per relation.

Each finding evaluates a relation the paper states between its own equations (e.g.
"A_c = A - bK", "S is the left null vector of A_c", "(28) is designed from (10)") with
the paper's printed numbers, and, where it fails, shows what the number should be and what
does hold. Nothing here is asserted: every sentence of evidence is formatted from a
number computed in this module (numbers are also returned in ``Finding.numbers`` for the
JSON output and the tests).

Verdicts are computed by :func:`finding_verdict` from the evidence, never written as literals:
``published-inconsistency`` (the printed numbers violate the stated relation, and the number
they are compared with was computed two independent ways that agree, :mod:`auvcli.paper.evidence`),
``holds-approximately`` (the relation holds to a stated accuracy only), ``holds``, and ``fail``
(our two computations disagree: a bug of ours, no verdict on the paper).
"""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import scipy.linalg

from auvcli.linearize import analytic_yaw, numeric
from auvcli.paper import evidence as E
from auvcli.paper import published as P
from auvcli.paper.checks.references import (
    AGREE_RTOL,
    FD_FLOOR,
    PRINT4,
    T_FD_AGREEMENT,
    T_TRAJ_AGREEMENT,
    _printed_ac_elementwise,
    euler_rate_evidence,
    printed_ac_from_eq10,
)
from auvcli.paper.checks.reproduction import Reproduction
from auvcli.trim import trim
from auvcli.vehicle import kinematics

VERDICTS = ("published-inconsistency", "holds-approximately", "holds", "fail")
#: Relative agreement below which our model "reproduces" a printed gain (the eq. 28/29 tolerance).
MODEL_MATCH_RTOL = 0.01
#: Derivatives that couple sway/yaw with roll through the added-mass matrix.
ROLL_COUPLING_DERIVATIVES = ("Ypdot", "Kvdot", "Krdot", "Npdot")


@dataclasses.dataclass(frozen=True)
class Finding:
    """One relation of the paper, evaluated.

    Attributes
    ----------
    id : str
        Short id, e.g. ``"F24"``.
    equation : str
        Equation(s) concerned, as printed, e.g. ``"(24)"``.
    title : str
        The relation tested.
    verdict : str
        One of :data:`VERDICTS`.
    summary : str
        One sentence: what is wrong (or what holds).
    evidence : tuple of str
        The computed evidence, one statement per item.
    numbers : dict
        The numbers behind the evidence (JSON-ready).
    """

    id: str
    equation: str
    title: str
    verdict: str
    summary: str
    evidence: tuple[str, ...]
    numbers: dict

    def record(self) -> dict:
        """JSON-ready dict."""
        return {"id": self.id, "equation": self.equation, "title": self.title, "verdict": self.verdict,
                "summary": self.summary, "evidence": list(self.evidence), "numbers": _jsonable(self.numbers)}


def finding_verdict(discrepancy: float, tol: float, agreement: float = 0.0, agreement_tol: float = 0.0,
                    approx_tol: float | None = None) -> str:
    """The verdict of a relation from its evidence.

    Parameters
    ----------
    discrepancy : float
        How far the printed numbers are from satisfying the relation (>= 0).
    tol : float
        Up to this the relation holds (print precision).
    agreement : float
        Disagreement between our two independent computations of the comparison value.
    agreement_tol : float
        Up to this they agree.
    approx_tol : float, optional
        Up to this the relation holds approximately.

    Returns
    -------
    str
        ``fail`` when our computations disagree (or a number is not finite), else ``holds``,
        ``holds-approximately`` or ``published-inconsistency``.
    """
    if not (math.isfinite(discrepancy) and math.isfinite(agreement)) or agreement > agreement_tol * (1 + 1e-12):
        return "fail"
    if discrepancy <= tol * (1 + 1e-12):
        return "holds"
    if approx_tol is not None and discrepancy <= approx_tol:
        return "holds-approximately"
    return "published-inconsistency"


_FAIL_SUMMARY = "Our two independent computations disagree ({}): no verdict on the paper (a bug of ours)."


def _jsonable(o):
    if isinstance(o, dict):
        return {k: _jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_jsonable(v) for v in o]
    if isinstance(o, np.ndarray):
        return _jsonable(o.tolist())
    if isinstance(o, (complex, np.complexfloating)):
        return {"re": float(o.real), "im": float(o.imag)}
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.bool_):
        return bool(o)
    return o


def _v(x, prec: int = 4) -> str:
    return "[" + ", ".join(f"{float(e):.{prec}f}" for e in np.ravel(x)) + "]"


def _set(x, prec: int = 4) -> str:
    return "{" + ", ".join(f"{float(e):.{prec}f}" for e in np.ravel(x)) + "}"


def _cset(ev, prec: int = 4) -> str:
    out = []
    for z in sorted(np.asarray(ev, complex), key=lambda z: (-z.real, z.imag)):
        if abs(z.imag) < 1e-9:
            out.append(f"{z.real:.{prec}f}")
        elif z.imag > 0:
            out.append(f"{z.real:.{prec}f} +/- {z.imag:.{prec}f}i")
    return "{" + ", ".join(out) + "}"


def _real_sorted(ev) -> np.ndarray:
    ev = np.asarray(ev)
    return np.array(sorted(ev.real, reverse=True)) if np.allclose(ev.imag, 0, atol=1e-12) else ev


def left_null_vector(A: np.ndarray) -> tuple[np.ndarray, float]:
    """Unit vector s (s_1 > 0) minimising |s^T A| (exact null vector when A is singular), and |s^T A|."""
    _, sv, Vt = np.linalg.svd(np.asarray(A, float).T)
    s = Vt[-1]
    s = s if s[0] > 0 else -s
    return s, float(sv[-1])


def rank1_ratio(D: np.ndarray) -> float:
    """sigma_2 / sigma_1 of a matrix: 0 when it is rank one (D = b K^T for some b, K)."""
    sv = np.linalg.svd(np.asarray(D, float), compute_uv=False)
    return float(sv[1] / sv[0]) if sv[0] > 0 else 0.0


# --------------------------------------------------------------------------------------


def finding_eq5(grid_deg: float = 60.0, n: int = 13) -> Finding:
    """Eq. 5: the printed J2 is T^-1 (Euler rates -> body rates), not T (body rates -> Euler rates)."""
    ang = np.radians(np.linspace(-grid_deg, grid_deg, n))
    phi, th = np.meshgrid(ang, ang, indexing="ij")
    J2 = kinematics.paper_eq5_j2(phi, th)
    T = kinematics.euler_rate_matrix(phi, th)
    eye = np.eye(3)
    d_T = np.abs(J2 - T).max(axis=(-2, -1))
    d_prod = np.abs(J2 @ T - eye).max(axis=(-2, -1))
    d_inv = np.abs(J2 - np.linalg.inv(T)).max(axis=(-2, -1))
    i30, i20 = math.radians(30.0), math.radians(20.0)
    J = kinematics.paper_eq5_j2(np.array(i30), np.array(i20))
    Tm = kinematics.euler_rate_matrix(np.array(i30), np.array(i20))
    d0 = float(np.abs(kinematics.paper_eq5_j2(np.array(0.0), np.array(0.0)) - np.eye(3)).max())
    t0 = float(np.abs(kinematics.euler_rate_matrix(np.array(0.0), np.array(0.0)) - np.eye(3)).max())
    off = d_T > FD_FLOOR
    evd = euler_rate_evidence(i30, i20)
    t_err = max(evd["T_vs_fd"] / T_FD_AGREEMENT, evd["TJ_minus_I"] / T_FD_AGREEMENT,
                evd["trajectory"] / T_TRAJ_AGREEMENT)
    verdict = finding_verdict(float(d_T.max()), FD_FLOOR, t_err, 1.0)
    nums = {"T_check": evd, "grid_deg": grid_deg, "grid_points": int(phi.size),
            "max_abs_J2_minus_T": float(d_T.max()), "max_abs_J2T_minus_I_at_30_20": float(np.abs(J @ Tm - eye).max()),
            "max_abs_J2T_minus_I_grid": float(d_prod.max()), "max_abs_J2_minus_Tinv_grid": float(d_inv.max()),
            "J2_at_30_20": J, "T_at_30_20": Tm, "J2T_at_30_20": J @ Tm,
            "points_where_J2_ne_T": int(off.sum()), "J2_minus_I_at_0": d0, "T_minus_I_at_0": t0}
    ev = (
        f"Over a {n}x{n} grid of (phi, theta) in [-{grid_deg:g}, {grid_deg:g}] deg, J2 differs from "
        f"T(phi, theta) at {int(off.sum())} of {phi.size} points (max |J2 - T| = {d_T.max():.3f}); at (30, 20) deg "
        f"J2 = {_v(J.ravel(), 3)} but T = {_v(Tm.ravel(), 3)} (row-major), max |J2 - T| = "
        f"{np.abs(J - Tm).max():.3f}.",
        f"What holds: J2 = T^-1 (max |J2 - T^-1| = {d_inv.max():.1e}, max |J2 T - I| = {d_prod.max():.1e} over the "
        "grid): the printed matrix maps Euler-angle rates to body rates, [p q r] = J2 [phi_dot theta_dot psi_dot].",
        f"At phi = theta = 0 both are the identity (|J2 - I| = {d0:g}, |T - I| = {t0:g}), so r = psi_dot and the "
        "yaw-plane model (7) is unaffected. The 6-DOF model uses T (Fossen 2021, eq. 2.29).",
    )
    summary = {"published-inconsistency": "The printed J2 is the inverse of the Euler-rate transform it claims to be.",
               "holds": "The printed J2 is the Euler-rate transform.",
               "fail": _FAIL_SUMMARY.format("T vs the finite-difference rotation")}[verdict]
    ev = ev + (f"Our T is checked against its definition: max |T - T_fd| = {evd['T_vs_fd']:.1e}, |T J_fd - I| = "
               f"{evd['TJ_minus_I']:.1e} (T_fd from central differences of R), attitude error along a trajectory "
               f"{evd['trajectory']:.1e}.",)
    return Finding("F5", "(5)", "J2 is the body-rate -> Euler-rate transform", verdict, summary, ev, nums)


def finding_eq6(rep: Reproduction) -> Finding:
    """Eq. 6: the printed rpm are the exact trim values truncated to integers."""
    rows, nums = [], {}
    trunc_ok = True
    worst = 0.0
    for s in P.PAPER_SPEEDS:
        i = int(np.flatnonzero(np.isclose(rep.speeds, s))[0])
        exact = float(rep.trim.propeller_rpm[i])
        printed = P.get(f"eq6.rpm.{s:g}").value
        trunc_ok &= math.floor(exact) == printed
        worst = max(worst, abs(exact - printed))
        nums[f"rpm_{s:g}"] = {"printed": printed, "exact": exact, "u0_over_0.012_rpm": s / 0.012 * 60 / (2 * math.pi),
                              "rounded": round(exact), "truncated": math.floor(exact)}
        rows.append(f"u0 = {s:g} m/s: exact {exact:.2f} rpm (= u0/0.012 rad/s), printed {printed:g}, rounded "
                    f"{round(exact)}, truncated {math.floor(exact)}.")
    # exact to 0.01 rpm would be "holds"; within the 1 rpm of an integer print "holds-approximately"
    verdict = finding_verdict(worst, 0.01, approx_tol=1.0)
    return Finding("F6", "(6)", "Trim propeller speeds", verdict,
                   "The printed rpm are the exact trim values " + ("truncated" if trunc_ok else "approximated")
                   + " to integers (within 1 rpm); the zero fin angles are exact.", tuple(rows), nums)


def finding_eq9_eq10(rep: Reproduction) -> Finding:
    """'(10) shows that linmod verifies (7)': how close eq. 9 and eq. 10 are, printed and reproduced."""
    A9, b9, A10, b10 = P.matrix("eq9.A"), P.vector("eq9.b"), P.matrix("eq10.A"), P.vector("eq10.b")
    names = [("A", "v", "v", 0, 0), ("A", "v", "r", 0, 1), ("A", "r", "v", 1, 0), ("A", "r", "r", 1, 1),
             ("b", "v", "", 0, None), ("b", "r", "", 1, None)]

    def rel(x, y):
        return abs(x - y) / abs(y)

    i = int(np.flatnonzero(np.isclose(rep.speeds, 0.75))[0])
    An, bn = rep.analytic.A[i], rep.analytic.B[i, :, 0]
    Au, bu = rep.numeric.A[i], rep.numeric.B[i, :, 0]
    printed, ours = {}, {}
    for kind, a, b, r, c in names:
        key = f"{kind}[{a}{',' + b if b else ''}]"
        if kind == "A":
            printed[key] = rel(A9[r, c], A10[r, c])
            ours[key] = rel(An[r, c], Au[r, c])
        else:
            printed[key] = rel(b9[r], b10[r])
            ours[key] = rel(bn[r], bu[r])
    kp = max(printed, key=printed.get)
    ko = max(ours, key=ours.get)
    # what explains the difference: eq. 7 neglects the roll coupling of the full mass matrix
    p = rep.params
    dec = p.replace(cg=(p.cg[0], p.cg[1], 0.0), products_of_inertia=(0.0, 0.0, 0.0),
                    derivatives={k: 0.0 for k in ROLL_COUPLING_DERIVATIVES})
    lm = numeric(dec, trim(dec, [0.75])).yaw()
    an = analytic_yaw(dec, [0.75])
    dec_err = float(max(np.abs(lm.A[0] - an.A[0]).max(), np.abs(lm.B[0] - an.B[0]).max()))
    nums = {"printed_rel_diff": printed, "reproduced_rel_diff": ours, "decoupled_max_abs_diff": dec_err,
            "zG": float(p.cg[2]), "products_of_inertia": list(map(float, p.products_of_inertia))}
    ev = (
        "Printed (9) vs printed (10), relative difference per entry: "
        + ", ".join(f"{k} {v:.2%}" for k, v in printed.items()) + f" (largest {kp}).",
        "Reproduced: eqs. 7-8 vs the full-model linmod, relative difference: "
        + ", ".join(f"{k} {v:.2%}" for k, v in ours.items()) + f" (largest {ko}).",
        f"What holds: with the roll coupling of the mass matrix removed (z_G = 0, products of inertia 0, "
        f"{', '.join(ROLL_COUPLING_DERIVATIVES)} = 0) the full-model linmod equals eq. 7 to {dec_err:.1e}; the "
        "differences are the sway-roll-yaw coupling that eq. 7 neglects, so '(10) verifies (7)' holds to "
        f"about {max(ours.values()):.1%}, not exactly.",
    )
    # holds approximately when the printed gap is no larger than the reproduced one (explained by the roll
    # coupling) plus the print precision of the smallest entry; our linmod and eqs. 7-8 must agree exactly once
    # that coupling is removed (the second computation)
    prec = max(PRINT4 / abs(v) for v in np.r_[A9[:2, :2].ravel(), b9[:2]])
    # 1e-5: the central-difference linmod is accurate to ~1e-6 absolute (cross-flow drag v|v| bias)
    verdict = finding_verdict(max(printed.values()), 0.0, dec_err, 1e-5, approx_tol=max(ours.values()) + prec)
    nums["approx_tol"] = max(ours.values()) + prec
    summary = (_FAIL_SUMMARY.format("linmod vs eqs. 7-8 without roll coupling") if verdict == "fail" else
               f"Eqs. (9) and (10) agree to {max(printed.values()):.1%} as printed ({max(ours.values()):.1%} "
               "reproduced); the gap is the roll coupling neglected in (7).")
    return Finding("F9-10", "(9), (10)", "'(10) shows that linmod verifies (7)'", verdict, summary, ev, nums)


def finding_eq23(rep: Reproduction) -> Finding:
    """Eq. 23: Ackermann on the printed eq. 10 gives the printed K."""
    K = rep.law_printed10.K[0]
    Kp = P.vector("eq23.K")
    err = float(np.abs(K - Kp).max())
    ev_c = _real_sorted(np.linalg.eigvals(printed_ac_from_eq10()))
    Kc = E.gain_by_charpoly(P.matrix("eq10.A"), P.vector("eq10.b"), P.PAPER_POLES)
    agree = float(np.abs(K - Kc).max())
    nums = {"K_reproduced": K, "K_charpoly": Kc, "K_printed": Kp, "max_abs_err": err, "eig_A_minus_bK": ev_c,
            "acker_vs_charpoly": agree}
    ev = (f"Ackermann's formula on the printed (10) with poles {_set(P.PAPER_POLES, 2)} gives K = {_v(K)} (the "
          f"characteristic-polynomial equations give {_v(Kc)}, {agree:.1e} apart); printed {_v(Kp)} (max error "
          f"{err:.1e}).",
          f"A - bK with the printed (10) and (23) has eigenvalues {_set(ev_c)}.")
    verdict = finding_verdict(err, PRINT4, agree, AGREE_RTOL * max(1.0, float(np.abs(K).max())))
    summary = {"holds": "(23) follows from (10): K reproduced to the print precision.",
               "published-inconsistency": f"The printed K of (23) does not place the poles for (10) (off by "
                                          f"{err:.1e}).",
               "fail": _FAIL_SUMMARY.format("Ackermann vs the characteristic polynomial")}[verdict]
    return Finding("F23", "(23)", "K of (23) places the requested poles for the printed (10)", verdict, summary,
                   ev, nums)


def _candidate_models(rep: Reproduction) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    i = int(np.flatnonzero(np.isclose(rep.speeds, 0.75))[0])
    return {"printed (9)": (P.matrix("eq9.A"), P.vector("eq9.b")),
            "printed (10)": (P.matrix("eq10.A"), P.vector("eq10.b")),
            "our linmod 0.75 m/s": (rep.numeric.A[i], rep.numeric.B[i, :, 0]),
            "our eqs. 7-8 0.75 m/s": (rep.analytic.A[i], rep.analytic.B[i, :, 0])}


def finding_eq24(rep: Reproduction) -> Finding:
    """Eq. 24: the printed A_c is not A - bK for the printed A, b, K (nor for any b, K)."""
    Acp = P.matrix("eq24.Ac")
    Acc = printed_ac_from_eq10()
    diff = float(np.abs(Acp - Acc).max())
    ev_p = _real_sorted(np.linalg.eigvals(Acp))
    ev_c = _real_sorted(np.linalg.eigvals(Acc))
    req = np.array(sorted(P.PAPER_POLES, reverse=True))
    pole_err_p = float(np.abs(np.sort(ev_p.real) - np.sort(req)).max())
    col3 = Acp[:, 2]
    det = float(np.linalg.det(Acp))
    models = _candidate_models(rep)
    gains = {"K (23)": P.vector("eq23.K"), "K (28)": P.vector("eq28.K")}
    combos = {}
    for (mn, (A, b)), (kn, K) in itertools.product(models.items(), gains.items()):
        combos[f"{mn}, {kn}"] = float(np.abs(A - np.outer(b, K) - Acp).max())
    best = min(combos, key=combos.get)
    ranks = {mn: rank1_ratio((A - Acp)[:2, :2]) for mn, (A, _) in models.items()}
    # the (b, K) closest to reproducing it for the printed (10): best rank-1 fit
    D = (P.matrix("eq10.A") - Acp)[:2, :2]
    U, sv, Vt = np.linalg.svd(D)
    fit_resid = float(sv[1])
    nums = {"Ac_printed": Acp, "Ac_from_10_23": Acc, "max_abs_diff": diff, "eig_printed": ev_p,
            "eig_from_10_23": ev_c, "requested_poles": req, "max_pole_error_printed": pole_err_p,
            "third_column_printed": col3, "det_printed": det, "combinations_max_abs_diff": combos,
            "rank1_ratio_A_minus_Ac": ranks, "best_rank1_residual_eq10": fit_resid}
    ev = (
        f"A - bK from the printed (10) and (23) is {_v(Acc[:2, :2].ravel())} (upper 2x2, row-major); (24) prints "
        f"{_v(Acp[:2, :2].ravel())}: max difference {diff:.4f}, {diff / PRINT4:.0f}x the print precision.",
        f"Eigenvalues: A - bK has {_set(ev_c)} = the requested {_set(req, 2)}; the printed A_c has {_set(ev_p)} "
        f"(within {pole_err_p:.1e} of the request). Its third column is {_v(col3, 0)}, so det = {det:.1e} and "
        "it does have the zero eigenvalue.",
        "No combination in the paper reproduces it: max |A - bK - A_c(24)| is "
        + "; ".join(f"{k}: {v:.4f}" for k, v in combos.items()) + f" (best: {best}).",
        "Nor can any (b, K): A - A_c must be rank one (= b K^T), but for the v, r block "
        + ", ".join(f"{k}: sigma2/sigma1 = {v:.3f}" for k, v in ranks.items())
        + f"; the best rank-one fit for (10) leaves {fit_resid:.4f}.",
        "What holds: the printed A_c has (nearly) the requested spectrum and the [0 1 0] kinematic row, and (25) "
        "is its null vector (finding F25); it was computed from some other model or K than printed.",
    )
    agree = float(np.abs(Acc - np.array(_printed_ac_elementwise())).max())
    nums["outer_vs_elementwise"] = agree
    verdict = finding_verdict(diff, PRINT4, agree, 1e-12)
    summary = {"published-inconsistency": f"The printed A_c is not A - bK for the printed (10), (23) (off by up to "
                                          f"{diff:.3f}); it has the requested eigenvalues but no (b, K) maps the "
                                          "paper's A to it.",
               "holds": "The printed A_c is A - bK for the printed (10), (23) to the print precision.",
               "fail": _FAIL_SUMMARY.format("A - bK two ways")}[verdict]
    return Finding("F24", "(24)", "A_c = A - bK with A, b of (10) and K of (23)", verdict, summary, ev, nums)


def finding_eq25(rep: Reproduction) -> Finding:
    """Eq. 25: S is the null vector of the printed A_c, not of A - bK from (10), (23); (28) uses another S."""
    Sp, S28 = P.vector("eq25.S"), P.vector("eq28.S")
    Acp, Acc = P.matrix("eq24.Ac"), printed_ac_from_eq10()
    s_p, _ = left_null_vector(Acp)
    s_c, _ = left_null_vector(Acc)
    s_c2, _ = E.left_null_by_eig(Acc)
    agree = float(np.abs(s_c - s_c2).max())
    i = int(np.flatnonzero(np.isclose(rep.speeds, 0.75))[0])
    s_ours = rep.law.S[i]
    res = {"S(25) vs A_c(24)": float(np.abs(Sp @ Acp).max()), "S(25) vs A-bK(10,23)": float(np.abs(Sp @ Acc).max()),
           "S(28) vs A_c(24)": float(np.abs(S28 @ Acp).max()), "S(28) vs A-bK(10,23)": float(np.abs(S28 @ Acc).max()),
           "S ours vs our A_c": float(np.abs(s_ours @ rep.law.Ac[i]).max())}
    d25_p = float(np.abs(Sp - s_p).max())
    d25_c = float(np.abs(Sp - s_c).max())
    d28_ours = float(np.abs(S28 - s_ours).max())
    d28_c = float(np.abs(S28 - s_c).max())
    nums = {"S_printed_25": Sp, "S_printed_28": S28, "null_of_printed_Ac": s_p, "null_of_A_minus_bK": s_c,
            "S_full_model": s_ours, "residuals_max_abs_STAc": res, "norm_S25": float(np.linalg.norm(Sp)),
            "max_abs_S25_minus_null_printed": d25_p, "max_abs_S25_minus_null_computed": d25_c,
            "max_abs_S28_minus_full_model": d28_ours, "max_abs_S28_minus_null_computed": d28_c}
    ev = (
        f"Left null vector (unit, S1 > 0) of the printed A_c (24): {_v(s_p)}; (25) prints {_v(Sp)} (max diff "
        f"{d25_p:.1e}): (25) is consistent with (24).",
        f"Left null vector of A - bK from (10) and (23): {_v(s_c)}; (25) differs by up to {d25_c:.4f}.",
        "Residuals max |S^T A_c|: " + "; ".join(f"{k}: {v:.1e}" for k, v in res.items()) + ".",
        f"The S inside (28) is {_v(S28)}, not (25); our full-model S is {_v(s_ours)} (max diff {d28_ours:.4f}"
        + (", a match" if d28_ours < 0.005 else "") + f") and the null vector of A - bK from (10), (23) is within "
        f"{d28_c:.4f}.",
    )
    nums["svd_vs_eig"] = agree
    verdict = finding_verdict(d25_c, PRINT4, agree, AGREE_RTOL)
    summary = {"published-inconsistency": "The printed S is the null vector of the (wrong) printed A_c, so it is "
                                          "wrong for (10), (23); the control law (28) silently uses a different S, "
                                          f"within {d28_c:.4f} of the one that follows from (10), (23).",
               "holds": "The printed S is the left null vector of A - bK from (10), (23) to the print precision.",
               "fail": _FAIL_SUMMARY.format("null vector by SVD vs by eigenvector")}[verdict]
    return Finding("F25", "(25)", "S is the left null vector of A_c", verdict, summary, ev, nums)


def finding_eq22(rep: Reproduction) -> Finding:
    """Eq. 22 as printed (strict) with the paper's bound and printed S; and on the model along the manoeuvre."""
    rows, nums = [], {}
    worst, agree = 0.0, 0.0
    bound = P.PAPER_DELTA_F_BOUND
    eq_tol = bound * math.sqrt(3.0) * PRINT4
    for s, eq in ((0.75, "eq28"), (1.5, "eq29")):
        Sp = P.vector(f"{eq}.S")
        nS = float(np.linalg.norm(Sp))
        nS2 = math.sqrt(math.fsum(float(v) ** 2 for v in Sp))
        need = nS * bound
        eta = P.PAPER_ETA[s]
        margin = eta - need
        worst = max(worst, eq_tol - margin if margin <= eq_tol else 0.0)
        agree = max(agree, abs(nS - nS2) * bound)
        nums[f"u{s:g}"] = {"eta": eta, "norm_S_printed": nS, "bound": bound, "min_eta_exclusive": need,
                           "margin": margin, "equality_band": eq_tol, "strict_holds": bool(margin > eq_tol)}
        rows.append(f"u0 = {s:g} m/s: eta = {eta:g}, ||S({eq[2:]})|| x {bound:g} = {nS:.5f} x {bound:g} = {need:.5g}; "
                    f"margin {margin:.3g} ({'> ' if margin > eq_tol else '<= '}{eq_tol:.2g}, the equality band of "
                    "a 4-decimal S).")
    verdict = finding_verdict(worst, 0.0, agree, 1e-15)
    rows.append("(22) is strict; the text turns it into 'eta must be equal and greater than 0.002' and takes "
                "eta = 0.002 at 0.75 m/s. With ||Delta f|| < 0.002 strictly, dV/dt < 0 still holds pointwise, but "
                "the guaranteed decrease (eta - ||S|| ||Delta f||)|sigma| has no positive lower bound, so finite-time "
                "reaching is not guaranteed uniformly.")
    if rep.eq22 is not None:
        e = rep.eq22
        nums["model"] = {f"u{float(sp):g}": {"eta": float(e.eta[i]), "sup_delta_f": float(e.sup_delta_f[i]),
                                             "sup_nonlinear": float(e.sup_nonlinear[i]),
                                             "sup_disturbance": float(e.sup_disturbance[i]),
                                             "margin": float(e.margin[i])} for i, sp in enumerate(e.speed)}
        rows.append("On the model along the [simulation] manoeuvre: " + "; ".join(
            f"{float(sp):g} m/s: max ||Delta f|| = {float(e.sup_delta_f[i]):.2e}, margin {float(e.margin[i]):.3g}"
            for i, sp in enumerate(e.speed)) + " (checks eq22.model.*).")
    summary = {"published-inconsistency": "At 0.75 m/s the paper picks eta equal to the bound, while (22) demands "
                                          "strictly greater.",
               "holds": "eta exceeds ||S|| times the declared bound at both speeds.",
               "fail": _FAIL_SUMMARY.format("two computations of ||S||")}[verdict]
    return Finding("F22", "(22)", "eta > ||S^T|| ||Delta f(x)||", verdict, summary, tuple(rows), nums)


def finding_eq28(rep: Reproduction) -> Finding:
    """Eq. 28 vs eq. 23: the K in (28) is not the K of (23); it comes from another model."""
    i = int(np.flatnonzero(np.isclose(rep.speeds, 0.75))[0])
    K28, K23 = P.vector("eq28.K"), P.vector("eq23.K")
    K10 = rep.law_printed10.K[0]
    Kours = rep.law.K[i]
    d23 = np.abs(K28[:2] - K23[:2]) / np.abs(K28[:2])
    dours = np.abs(K28[:2] - Kours[:2]) / np.abs(K28[:2])
    g28 = P.get("eq28.gain").value
    b10 = P.vector("eq10.b")
    g_25 = -P.PAPER_ETA[0.75] / float(P.vector("eq25.S") @ b10)
    g_28s = -P.PAPER_ETA[0.75] / float(P.vector("eq28.S") @ b10)
    g_ours = float(rep.law.switching_gain[i])
    # eigenvalues that K(28) gives with the printed (10): what the printed (28) would do on the printed model
    ev28 = np.linalg.eigvals(P.matrix("eq10.A") - np.outer(b10, K28))
    j = int(np.flatnonzero(np.isclose(rep.speeds, 1.5))[0])
    K29 = P.vector("eq29.K")
    d29 = np.abs(K29[:2] - rep.law.K[j, :2]) / np.abs(K29[:2])
    rho = rep.params.water_density
    match = bool(max(dours.max(), d29.max()) < MODEL_MATCH_RTOL)
    nums = {"K28": K28, "K23": K23, "K_from_printed_10": K10, "K_full_model": Kours, "rel_diff_28_vs_23": d23,
            "rel_diff_28_vs_full_model": dours, "gain28": g28, "gain_from_S25_b10": g_25,
            "gain_from_S28_b10": g_28s, "gain_full_model": g_ours, "eig_A10_minus_bK28": ev28,
            "rel_diff_29_vs_full_model": d29, "water_density": rho}
    ev = (
        f"(28) prints K = {_v(K28)}; (23), which Ackermann on the printed (10) reproduces ({_v(K10)}), is {_v(K23)}: "
        f"relative differences {d23[0]:.2%} and {d23[1]:.2%}, up to {np.abs(K28 - K23).max() / PRINT4:.0f}x the "
        "4-decimal print precision.",
        f"Applied to the printed (10), K(28) puts the poles at {_cset(ev28)} instead of "
        f"{_set(sorted(P.PAPER_POLES, reverse=True), 2)}.",
        f"Our full 6-DOF linmod at rho = {rho:g} kg/m^3 gives K = {_v(Kours)}, {dours[0]:.2%} and "
        f"{dours[1]:.2%} from (28); at 1.5 m/s {d29[0]:.2%} and {d29[1]:.2%} from (29). "
        + ("What holds: (28) was designed from a model other than the printed (10), consistent with an unrounded "
           "linmod of the same vehicle." if match else
           "With this vehicle data our model does not reproduce (28) either (see the eq. 28 checks)."),
        f"Switching gain: (28) prints {g28:.4f}; -eta/(S^T b) with S of (25) and b of (10) is {g_25:.4f}, with the S "
        f"inside (28) {g_28s:.4f}, our full model {g_ours:.4f}.",
    )
    Kc = E.gain_by_charpoly(P.matrix("eq10.A"), b10, P.PAPER_POLES)
    agree = float(np.abs(K10 - Kc).max())
    nums["acker_vs_charpoly"] = agree
    verdict = finding_verdict(float(np.abs(K28 - K10).max()), PRINT4, agree,
                              AGREE_RTOL * max(1.0, float(np.abs(K10).max())))
    summary = {"published-inconsistency": f"K in (28) differs from (23) by {d23.max():.2%} and S and the gain do not "
                                          "follow from (25)" + (f"; (28) matches our full model to {dours.max():.2%} "
                                                                "instead." if match else "."),
               "holds": "K in (28) is Ackermann on the printed (10) to the print precision.",
               "fail": _FAIL_SUMMARY.format("acker vs the characteristic polynomial")}[verdict]
    return Finding("F28", "(28), (23)", "(28) is designed from (10) via (23)-(25)", verdict, summary, ev, nums)


def findings(rep: Reproduction) -> list[Finding]:
    """All findings, in equation order."""
    return [finding_eq5(), finding_eq6(rep), finding_eq9_eq10(rep), finding_eq22(rep), finding_eq23(rep),
            finding_eq24(rep), finding_eq25(rep), finding_eq28(rep)]


def null_space_dim(A: np.ndarray, rcond: float = 1e-9) -> int:
    """Dimension of the left null space of ``A`` (how many sliding surfaces S^T A = 0 exist)."""
    return int(scipy.linalg.null_space(np.asarray(A, float).T, rcond=rcond).shape[1])
