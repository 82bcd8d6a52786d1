"""Findings on the paper's design chain: eqs. 22-25 and 28 (gain, closed loop, sliding surface, law)."""

from __future__ import annotations

import itertools
import math

import numpy as np

from auvcli.paper import evidence as E
from auvcli.paper import published as P
from auvcli.paper.checks.references import (
    AGREE_RTOL,
    PRINT4,
    _printed_ac_elementwise,
    printed_ac_from_eq10,
)
from auvcli.paper.checks.reproduction import Reproduction
from auvcli.paper.consistency.record import (
    _FAIL_SUMMARY,
    MODEL_MATCH_RTOL,
    Finding,
    _cset,
    _real_sorted,
    _set,
    _v,
    finding_verdict,
    left_null_vector,
    rank1_ratio,
)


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
