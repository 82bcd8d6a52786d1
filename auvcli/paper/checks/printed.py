"""The checks of the paper's printed chain: eqs. 23, 24, 25, 22 and the relations between printed numbers.

One builder per table; each returns a list of :class:`~auvcli.paper.checks.record.Check`.
"""

from __future__ import annotations

import math

import numpy as np

from auvcli.control.design_stage import EQ22_RTOL
from auvcli.paper import evidence as E
from auvcli.paper import published as P
from auvcli.paper.checks.record import Check, _check, condition_verdict, verdict
from auvcli.paper.checks.references import AGREE_RTOL, PRINT4, _fmt, _printed_ac_elementwise, printed_ac_from_eq10
from auvcli.paper.checks.reproduction import Reproduction, _speed_index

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

    Reproduced: the design's S (null space by SVD, as ``scipy.linalg.null_space``, of A - b K_acker); independent: the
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
