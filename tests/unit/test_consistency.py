"""Unit tests of the published-inconsistency analysis (auvcli/paper/consistency.py).

Expected values are *analytic* (derivations: J2 = T^-1, null vectors, rank one) or
*published* (printed matrices of eqs. 10, 23-25, 28 with their print precision).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvcli.paper import published as P
from auvcli.paper.checks import Check, printed_ac_from_eq10, reproduce, verdict
from auvcli.paper.consistency import (
    VERDICTS,
    finding_eq5,
    findings,
    left_null_vector,
    rank1_ratio,
)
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
    assert f.verdict == "published-inconsistency"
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


def test_verdict_rule():
    """Analytic: out of tolerance is 'fail' for our numbers, 'published-inconsistency' for the paper's."""
    assert verdict(1.0, 1.0 + 1e-3, 1e-2, "model") == "pass"
    assert verdict(1.0, 1.1, 1e-2, "model") == "fail"
    assert verdict(1.0, 1.1, 1e-2, "analytic") == "fail"
    assert verdict(1.0, 1.1, 1e-2, "paper") == "published-inconsistency"
    assert verdict(1.0, float("nan"), 1e-2, "model") == "fail"
    with pytest.raises(ValueError):
        verdict(1.0, 1.0, 0.1, "guess")
    c = Check("x", "(1)", "q", 2.0, 2.5, 0.1, "fail", "", basis="model")
    assert c.abs_error == pytest.approx(0.5) and c.rel_error == pytest.approx(0.25)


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
    incons = {i for i, f in all_findings.items() if f.verdict == "published-inconsistency"}
    assert incons == {"F5", "F22", "F24", "F25", "F28"}, incons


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
    """Published eta (0.002, 0.004) against the bound 0.002 with unit S: zero margin at 0.75 m/s."""
    n = all_findings["F22"].numbers
    assert n["u0.75"]["margin"] == pytest.approx(0.0, abs=1e-15) and not n["u0.75"]["strict_holds"]
    assert n["u1.5"]["margin"] == pytest.approx(0.002, rel=1e-12) and n["u1.5"]["strict_holds"]
