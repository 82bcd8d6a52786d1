"""The checks of our model and design against the paper: eqs. 5, 6, 8, 9, 10, 28, 29 and the design inputs.

One builder per table; each returns a list of :class:`~auvcli.paper.checks.record.Check`.
"""

from __future__ import annotations

import math

import numpy as np

from auvcli.linearize import eq8_coefficients
from auvcli.paper import evidence as E
from auvcli.paper import published as P
from auvcli.paper.checks.record import Check, _check, _matrix_checks, _vector_checks, condition_verdict, verdict
from auvcli.paper.checks.references import (
    DESIGN_MODELS,
    EQ5_ANGLES,
    EQ8_RTOL,
    FD_FLOOR,
    T_FD_AGREEMENT,
    T_TRAJ_AGREEMENT,
    _fmt,
    eq8_reference,
    euler_rate_evidence,
    input_ids,
)
from auvcli.paper.checks.reproduction import Reproduction, _speed_index
from auvcli.vehicle import kinematics


def eq5_checks(rep: Reproduction | None = None) -> list[Check]:
    """Eq. 5: our Euler-rate map T verified against the rotation matrix, then the printed J2 against T.

    ``rep``: the reproduction whose :attr:`~Reproduction.eq5_evidence` to use (shared with the eq. 5
    finding); ``None``: computed here.
    """
    phi, th = EQ5_ANGLES
    J2 = kinematics.paper_eq5_j2(np.array(phi), np.array(th))
    T = kinematics.euler_rate_matrix(np.array(phi), np.array(th))
    T_fd = E.euler_rate_from_rotation(phi, th)
    evd = euler_rate_evidence(phi, th) if rep is None else rep.eq5_evidence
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
    out.append(Check("input.design_model", "(28)", "design model index ("
                     + ", ".join(f"{i} = {m}" for i, m in enumerate(DESIGN_MODELS)) + "; the paper's is 0, the linmod)",
                     0.0, got, 0.0,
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
