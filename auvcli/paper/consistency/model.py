"""Findings on the paper's model: eq. 5 (the Euler-rate map), eq. 6 (trim) and eqs. 9-10 (the yaw models)."""

from __future__ import annotations

import math

import numpy as np

from auvcli.linearize import analytic_yaw, numeric
from auvcli.paper import published as P
from auvcli.paper.checks.references import (
    FD_FLOOR,
    PRINT4,
    T_FD_AGREEMENT,
    T_TRAJ_AGREEMENT,
    euler_rate_evidence,
)
from auvcli.paper.checks.reproduction import Reproduction
from auvcli.paper.consistency.record import _FAIL_SUMMARY, ROLL_COUPLING_DERIVATIVES, Finding, _v, finding_verdict
from auvcli.trim import trim
from auvcli.vehicle import kinematics


def finding_eq5(rep: Reproduction | None = None, grid_deg: float = 60.0, n: int = 13) -> Finding:
    """Eq. 5: the printed J2 is T^-1 (Euler rates -> body rates), not T (body rates -> Euler rates).

    ``rep``: the reproduction whose :attr:`~auvcli.paper.checks.reproduction.Reproduction.eq5_evidence`
    to use (shared with the eq. 5 check); ``None``: computed here.
    """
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
    evd = euler_rate_evidence(i30, i20) if rep is None else rep.eq5_evidence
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
