"""Unit tests of the published-inconsistency analysis (auvcli/paper/consistency/).

Expected values are *analytic* (derivations: J2 = T^-1, null vectors, rank one) or
*published* (printed matrices of eqs. 10, 23-25, 28 with their print precision).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvcli.paper import evidence as E
from auvcli.paper import published as P
from auvcli.paper.checks.record import Check, condition_verdict, verdict
from auvcli.paper.checks.references import printed_ac_from_eq10
from auvcli.paper.checks.reproduction import reproduce
from auvcli.paper.consistency import findings
from auvcli.paper.consistency.model import finding_eq5
from auvcli.paper.consistency.record import VERDICTS, finding_verdict, left_null_vector, rank1_ratio
from auvcli.vehicle import kinematics

angle = st.floats(-1.2, 1.2, allow_nan=False)


@settings(max_examples=50, deadline=None)
@given(angle, angle)
def test_paper_j2_is_inverse_of_euler_rate_matrix(phi, theta):
    """Analytic: the printed J2 times T is the identity for any (phi, theta) off the singularity."""
    J2 = kinematics.paper_eq5_j2(np.array(phi), np.array(theta))
    T = kinematics.euler_rate_matrix(np.array(phi), np.array(theta))
    err = np.abs(J2 @ T - np.eye(3)).max()
    assert err < 1e-12, f"J2 T - I = {err:.2e} at phi={phi}, theta={theta}"


def test_paper_j2_is_not_T_but_is_at_zero():
    """Analytic: J2 != T at (0.3, 0.2) rad, J2 == T == I at phi = theta = 0 (so r = psi_dot)."""
    J2 = kinematics.paper_eq5_j2(np.array(0.3), np.array(0.2))
    T = kinematics.euler_rate_matrix(np.array(0.3), np.array(0.2))
    assert np.abs(J2 - T).max() > 0.1, f"J2 and T should differ, max diff {np.abs(J2 - T).max():.3g}"
    z = np.array(0.0)
    assert np.array_equal(kinematics.paper_eq5_j2(z, z), np.eye(3))
    assert np.array_equal(kinematics.euler_rate_matrix(z, z), np.eye(3))
    f = finding_eq5()
    assert f.numbers["max_abs_J2_minus_Tinv_grid"] < 1e-12, f.numbers


def test_left_null_vector_and_rank1_ratio():
    """Analytic: known null vector; an outer product has sigma2/sigma1 = 0, the identity 1."""
    A = np.array([[1.0, 2.0, 0.0], [2.0, 4.0, 0.0], [0.0, 0.0, 3.0]])  # rows 1, 2 dependent
    s, res = left_null_vector(A)
    expected = np.array([2.0, -1.0, 0.0]) / np.sqrt(5.0)
    assert np.allclose(s, expected, atol=1e-12), s
    assert res < 1e-12
    assert rank1_ratio(np.outer([1.0, 2.0], [3.0, -1.0])) < 1e-15
    assert rank1_ratio(np.eye(2)) == pytest.approx(1.0)


def test_verdict_rule_needs_two_agreeing_computations_to_blame_the_paper():
    """Analytic: out of tolerance is 'published-inconsistency' only with an independent value that agrees with
    ours and is itself out of tolerance; one computation, or two that disagree, give 'fail'."""
    assert verdict(1.0, 1.0 + 1e-3, 1e-2) == "pass"
    assert verdict(1.0, 1.1, 1e-2) == "fail"                                   # one computation only
    assert verdict(1.0, 1.1, 1e-2, kind="paper-vs-paper") == "fail"             # ... whatever the kind
    assert verdict(1.0, 1.1, 1e-2, 1.1 + 1e-13, 1e-12, kind="paper-vs-paper") == "published-inconsistency"
    assert verdict(1.0, 1.1, 1e-2, 1.0, 1e-12, kind="paper-vs-paper") == "fail"  # our two computations disagree
    assert verdict(1.0, 1.0, 1e-2, 1.1, 1e-12) == "fail"                         # ... even when one matches
    assert verdict(1.0, 1.1, 1e-2, 1.1, 1e-12, kind="formula-vs-model") == "fail"  # internal: never the paper
    assert verdict(1.0, 1.1, 1e-2, 1.1, 1e-12, kind="config-vs-paper") == "fail"
    assert verdict(1.0, float("nan"), 1e-2) == "fail"
    with pytest.raises(ValueError):
        verdict(1.0, 1.0, 0.1, kind="guess")
    with pytest.raises(ValueError):
        verdict(1.0, 1.0, 0.1, 1.0)  # an independent value needs its agreement tolerance
    c = Check("x", "(1)", "q", 2.0, 2.5, 0.1, "fail", "")
    assert c.abs_error == pytest.approx(0.5) and c.rel_error == pytest.approx(0.25) and c.agreement is None


def test_condition_verdict_is_strict():
    """Analytic: a margin must exceed the equality band; equality is an inconsistency only with two computations."""
    assert condition_verdict(1e-3) == "pass"
    assert condition_verdict(0.0) == "fail"
    assert condition_verdict(1e-9, equality_tol=1e-8) == "fail"
    assert condition_verdict(0.0, 0.0, 1e-15, kind="paper-vs-paper") == "published-inconsistency"
    assert condition_verdict(0.0, 1e-3, 1e-15, kind="paper-vs-paper") == "fail"
    assert condition_verdict(-1e-3, -1e-3, 1e-15, kind="formula-vs-model") == "fail"


def test_finding_verdict_rule():
    """Analytic: the findings' verdict follows the evidence (discrepancy vs print precision, our agreement)."""
    assert finding_verdict(1e-6, 5e-5) == "holds"
    assert finding_verdict(1e-3, 5e-5, approx_tol=1e-2) == "holds-approximately"
    assert finding_verdict(0.1, 5e-5, approx_tol=1e-2) == "published-inconsistency"
    assert finding_verdict(0.1, 5e-5, 1e-6, 1e-9) == "fail"
    assert finding_verdict(float("nan"), 5e-5) == "fail"
    assert set(VERDICTS) == {"published-inconsistency", "holds-approximately", "holds", "fail"}


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(-2.0, 2.0, allow_nan=False), min_size=9, max_size=9),
       st.lists(st.floats(0.1, 2.0, allow_nan=False), min_size=3, max_size=3))
def test_independent_gains_place_the_poles(a, bb):
    """Analytic: K from the characteristic polynomial and from place_poles both put eig(A - bK) on the request."""
    A = np.array(a).reshape(3, 3)
    b = np.array(bb)
    ctrb = np.column_stack([b, A @ b, A @ A @ b])
    if np.linalg.cond(ctrb) > 1e6:
        return
    poles = [0.0, -0.41, -0.42]
    for K in (E.gain_by_charpoly(A, b, poles), E.gain_by_place_poles(A, b, poles)):
        ev = np.sort(np.linalg.eigvals(A - np.outer(b, K)).real)
        assert np.allclose(ev, sorted(poles), atol=1e-6), ev


def test_closed_loop_poles_analytic():
    """Analytic: a companion-form A with b = e_n; A - bK is companion with the last row shifted by
    K, so K = a_desired - a gives prod(s - p); a complex pair comes back as a conjugate pair."""
    import numpy as np

    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-6.0, -11.0, -6.0]])  # poles -1, -2, -3
    b = np.array([0.0, 0.0, 1.0])
    want = np.poly([-0.5, -4.0, -5.0])[1:][::-1]  # (a0, a1, a2) of the requested polynomial
    K = want - np.array([6.0, 11.0, 6.0])
    np.testing.assert_allclose(E.closed_loop_poles(A, b, K), [-0.5, -4.0, -5.0], atol=1e-12)
    Kc = np.poly([-1 + 2j, -1 - 2j, -3])[1:][::-1].real - np.array([6.0, 11.0, 6.0])
    w = E.closed_loop_poles(A, b, Kc)
    assert np.iscomplexobj(w)
    np.testing.assert_allclose(sorted(w, key=lambda z: (z.real, z.imag)), [-3, -1 - 2j, -1 + 2j], atol=1e-12)


def test_null_vectors_by_svd_and_eig_agree():
    """Analytic: the left null vector of A - bK (printed 10, 23) by SVD and by eigenvector agree to 1e-12."""
    Ac = printed_ac_from_eq10()
    s1, _ = E.left_null_by_svd(Ac)
    s2, lam = E.left_null_by_eig(Ac)
    assert np.abs(s1 - s2).max() < 1e-10 and lam < 1e-9, (s1, s2, lam)


def test_euler_rate_map_from_rotation_catches_a_sign_error():
    """Analytic: T(phi, theta) equals its definition from the rotation matrix; a flipped sign does not."""
    from auvcli.vehicle import kinematics

    phi, th = 0.5, -0.35
    T = kinematics.euler_rate_matrix(np.array(phi), np.array(th))
    assert np.abs(T - E.euler_rate_from_rotation(phi, th)).max() < 1e-7
    assert E.euler_rate_trajectory_error(kinematics.euler_rate_matrix) < 1e-6

    def flipped(p, t):
        M = kinematics.euler_rate_matrix(p, t).copy()
        M[..., 1, 2] *= -1
        return M

    assert np.abs(flipped(np.array(phi), np.array(th)) - E.euler_rate_from_rotation(phi, th)).max() > 0.1
    assert E.euler_rate_trajectory_error(flipped) > 1e-2


@pytest.mark.parametrize("v", [(0.0, 0.0, 0.0), (0.006, -0.004, 0.01), (0.3, -0.2, 0.5), (2.5, 1.0, -3.0)])
def test_expm_skew_is_the_matrix_exponential(v):
    """Analytic: Rodrigues' formula (the exact attitude of the eq. 5 trajectory evidence) equals the
    matrix exponential of [v]x (``scipy.linalg.expm``, Pade) to its round-off, and is a rotation."""
    import scipy.linalg

    x, y, z = v
    S = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    R = E._expm_skew(np.array(v))
    assert np.abs(R - scipy.linalg.expm(S)).max() < 1e-13  # expm: scaling and squaring, ~1e-14 at |v| = 4
    assert np.abs(R @ R.T - np.eye(3)).max() < 1e-15 and abs(np.linalg.det(R) - 1.0) < 1e-14


def test_printed_ac_is_not_a_minus_bk_but_has_requested_poles():
    """Published (24) vs (10), (23): mismatch >> print precision; printed A_c's spectrum ~ {0, -0.41, -0.42}."""
    Acp = P.matrix("eq24.Ac")
    Acc = printed_ac_from_eq10()
    diff = np.abs(Acp - Acc).max()
    assert diff > 0.05, f"A_c(24) vs A - bK from (10), (23): max diff {diff:.4f}"
    ev_c = np.sort(np.linalg.eigvals(Acc).real)
    assert np.allclose(ev_c, [-0.42, -0.41, 0.0], atol=1e-4), f"A - bK eigenvalues {ev_c}"
    ev_p = np.sort(np.linalg.eigvals(Acp).real)
    assert np.allclose(ev_p, [-0.42, -0.41, 0.0], atol=5e-4), f"printed A_c eigenvalues {ev_p}"
    assert np.array_equal(Acp[:, 2], np.zeros(3))
    # no (b, K) maps the printed A of (10) to the printed A_c: A - A_c is not rank one
    r = rank1_ratio((P.matrix("eq10.A") - Acp)[:2, :2])
    assert r > 0.05, f"sigma2/sigma1 of A(10) - A_c(24) = {r:.3f}"


def test_printed_s_is_null_vector_of_printed_ac_only():
    """Published (25): S^T A_c(24) ~ 0 to print precision, but S^T (A - bK) from (10), (23) is not."""
    S = P.vector("eq25.S")
    res_p = np.abs(S @ P.matrix("eq24.Ac")).max()
    res_c = np.abs(S @ printed_ac_from_eq10()).max()
    assert res_p < 1e-4, f"S(25)^T A_c(24) = {res_p:.2e}"
    assert res_c > 0.01, f"S(25)^T (A - bK)(10, 23) = {res_c:.3f}"


@pytest.fixture(scope="module")
def all_findings(params):
    return {f.id: f for f in findings(reproduce(params))}


def test_findings_are_complete_and_serialisable(all_findings):
    """Regression: the eight findings exist, have evidence, a known verdict and JSON numbers."""
    assert set(all_findings) == {"F5", "F6", "F9-10", "F22", "F23", "F24", "F25", "F28"}
    for f in all_findings.values():
        assert f.verdict in VERDICTS, f.verdict
        assert f.evidence and all(isinstance(e, str) and e for e in f.evidence)
        json.dumps(f.record(), allow_nan=False)
    # analytic (from the printed numbers, see the evidence): these relations fail, and the verdict came from it
    incons = {i for i, f in all_findings.items() if f.verdict == "published-inconsistency"}
    assert incons == {"F5", "F22", "F24", "F25", "F28"}, incons
    assert all_findings["F23"].numbers["acker_vs_charpoly"] < 1e-9
    assert all_findings["F25"].numbers["svd_vs_eig"] < 1e-9


def test_eq28_finding_numbers(all_findings):
    """Published (28), (23) vs our full model: K(28) is 0.55 % from (23) but < 0.2 % from the full model."""
    n = all_findings["F28"].numbers
    assert n["rel_diff_28_vs_23"][0] == pytest.approx(abs(9.8847 - 9.8307) / 9.8847, rel=1e-9)
    assert max(n["rel_diff_28_vs_full_model"]) < 0.002, n["rel_diff_28_vs_full_model"]


def test_eq9_eq10_difference_is_roll_coupling(all_findings):
    """Analytic: with the roll coupling removed from M, linmod equals eq. 7 (to finite-difference error)."""
    n = all_findings["F9-10"].numbers
    assert n["decoupled_max_abs_diff"] < 1e-5, n["decoupled_max_abs_diff"]
    assert max(n["reproduced_rel_diff"].values()) > 1e-3  # ... and with it, they do differ


def test_eq22_margin(all_findings):
    """Published eta (0.002, 0.004) against the bound 0.002 with the printed S: margin inside the print band
    (analytic: 0.002 (1 - ||S(28)||) = 8.3e-8 < 0.002 sqrt(3) 5e-5) at 0.75 m/s; 0.002 at 1.5 m/s."""
    n = all_findings["F22"].numbers
    S28 = P.vector("eq28.S")
    assert n["u0.75"]["margin"] == pytest.approx(0.002 * (1 - np.linalg.norm(S28)), rel=1e-9)
    assert not n["u0.75"]["strict_holds"]
    assert n["u1.5"]["margin"] == pytest.approx(0.002, rel=1e-4) and n["u1.5"]["strict_holds"]


def test_f24_verdict_follows_the_evidence(params, monkeypatch):
    """Analytic: if the printed A_c were A - bK of (10), (23), F24 would say 'holds' (the verdict is computed)."""
    from auvcli.paper.consistency.design import finding_eq24

    Acc = printed_ac_from_eq10()
    real_matrix = P.matrix
    monkeypatch.setattr(P, "matrix", lambda prefix, *a: Acc.copy() if prefix == "eq24.Ac" else real_matrix(prefix, *a))
    f = finding_eq24(reproduce(params))
    assert f.verdict == "holds", f.summary


def test_place_poles_on_the_printed_eq10_gives_the_reproduced_eq23_gain():
    """Analytic (third algorithm on the paper's own numbers): scipy.signal.place_poles on the printed
    eq. 10 with the printed poles gives the K that Ackermann's formula (the design) and the
    characteristic-polynomial equations (the report's independent value) give."""
    from auvcli.control.placement import acker

    A, b = P.matrix("eq10.A"), P.vector("eq10.b")
    Kp = E.gain_by_place_poles(A, b, P.PAPER_POLES)
    Ka = np.asarray(acker(A, b.reshape(-1, 1), P.PAPER_POLES), float).ravel()
    Kc = E.gain_by_charpoly(A, b, P.PAPER_POLES)
    np.testing.assert_allclose(Kp, Ka, rtol=1e-9, atol=1e-10)
    np.testing.assert_allclose(Kc, Ka, rtol=1e-9, atol=1e-10)


def test_an_independent_gain_that_misplaces_the_poles_is_no_evidence(params, monkeypatch):
    """analytic: the eq. 23 checks use the characteristic-polynomial gain as the independent value
    only if eig(A - b Kc) is the requested poles; a gain that misplaces them (here: perturbed by
    1e-3) gives no independent value, so the checks fail (ours are in doubt), never blame the paper."""
    from auvcli.paper.checks.printed import eq23_checks

    rep = reproduce(params)
    good = eq23_checks(rep)
    assert {c.status for c in good} == {"pass"}
    real = E.gain_by_charpoly
    monkeypatch.setattr(E, "gain_by_charpoly", lambda *a: real(*a) + 1e-3)
    bad = eq23_checks(rep)
    assert {c.status for c in bad} == {"fail"}
    assert all("no independent value" in c.evidence for c in bad)
