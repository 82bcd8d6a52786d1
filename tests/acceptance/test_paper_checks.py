"""Acceptance: every printed number of the paper, through the check machinery of ``auvcli check``.

Expected values are *published* (``auvcli/paper/published.csv``: equation, value, tolerance);
each test puts the reproduced value, the printed one and the error in its message. The
set of *published-inconsistency* verdicts is pinned as well (*analytic*: it follows from
the paper's own printed numbers, see auvcli/paper/consistency.py), so a change that turns
an inconsistency into a silent pass, or a pass into a fail, breaks CI.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvcli.paper import published
from auvcli.paper.checks import counts, design_inputs, input_ids, paper_checks, reproduce

#: Printed numbers that do not follow from the paper's own earlier equations (analytic).
EXPECTED_INCONSISTENT = {
    "eq5.J2_equals_T",                                   # printed J2 is T^-1
    "eq24.Ac.v.v", "eq24.Ac.v.r", "eq24.Ac.r.v", "eq24.Ac.r.r",  # A_c != A - bK of (10), (23)
    "eq25.S.v", "eq25.S.r", "eq25.S.psi",                # S is the null vector of the wrong A_c
    "eq22.eta.0.75",                                     # eta = bound, (22) is strict
    "eq28.K.v.from_eq10", "eq28.K.r.from_eq10",          # (28) not designed from the printed (10)
    "eq28.gain.from_eq25", "eq28.S.v.from_eq25", "eq28.S.psi.from_eq25",  # (28) does not use S of (25)
}


@pytest.fixture(scope="module")
def rep(params):
    return reproduce(params)


@pytest.fixture(scope="module")
def checks(rep):
    return paper_checks(rep)


@pytest.fixture(scope="module")
def by_id(checks):
    return {c.id: c for c in checks}


def _msg(c) -> str:
    if c.comparison == "condition":
        return (f"{c.equation} {c.quantity} [{c.id}]: printed {c.published:g}, bound {c.reference:.6g}, margin "
                f"{c.reproduced:.3g}, status {c.status}")
    rel = "n/a" if c.rel_error is None else f"{c.rel_error:.3%}"
    return (f"{c.equation} {c.quantity} [{c.id}]: reproduced {c.reproduced!r}, "
            f"{'published' if c.published is not None else 'reference'} {c.target!r}, abs err "
            f"{c.abs_error:.3g}, rel err {rel}, tolerance {c.tolerance:.3g}, status {c.status}")


CHECKED_IDS = [pid for pid in published.ids("eq") if pid not in input_ids()]


@pytest.mark.parametrize("pid", CHECKED_IDS)
def test_every_printed_number_is_checked_and_not_failed(by_id, pid):
    """Published (each row of published.csv except design inputs, its tolerance): reproduced and not a fail."""
    assert pid in by_id, f"printed number {pid} ({published.get(pid).equation}) has no check"
    c = by_id[pid]
    assert c.published == published.get(pid).value, _msg(c)
    assert c.status != "fail", _msg(c)


def test_design_inputs_are_listed_not_checked(rep, by_id):
    """Published: phi = 0.01 of (28)/(29) is a design input; it is reported with the value used, not counted."""
    ids = input_ids()
    assert ids == ["eq28.phi", "eq29.phi"], ids
    assert not set(ids) & set(by_id), f"design inputs counted as checks: {sorted(set(ids) & set(by_id))}"
    for x in design_inputs(rep):
        assert x["used"] == x["published"] == published.PAPER_PHI, x


@pytest.mark.parametrize("prefix", ["eq9.", "eq10."])
def test_structural_zeros_and_ones_are_exact(by_id, prefix):
    """Published (9)/(10), issue 2: the printed 0 and 1 entries are checked with tolerance 0 and reproduced exactly.

    Analytic: v_dot and r_dot do not depend on psi (psi enters only the kinematics and the
    current), psi_dot = r at phi = theta = 0, and the rudder does not act on psi directly.
    """
    cs = [c for i, c in by_id.items() if i.startswith(prefix) and published.get(i).value in (0.0, 1.0)]
    assert len(cs) == 6, [c.id for c in cs]  # A[v,psi], A[r,psi], A[psi,v], A[psi,r]=1, A[psi,psi], b[psi]
    for c in cs:
        assert c.tolerance == 0.0, _msg(c)
        assert c.reproduced == c.published and c.status == "pass", _msg(c)


def test_full_linearisation_psi_column_is_exactly_zero(rep):
    """Analytic: in the 12-state numeric model no dynamic row (u..r) depends on psi; exactly 0.0, not round-off."""
    A = rep.full.A  # (2 speeds, 12, 12), states u v w p q r x y z phi theta psi
    col = A[:, :6, 11]
    assert np.all(col == 0.0), f"d(u..r)_dot/dpsi not exactly zero: {col.tolist()}"
    row = A[:, 11, :]
    # psi_dot = (sin(phi) q + cos(phi) r) / cos(theta): 1 for r; for q it is sin(phi_trim), tiny but nonzero
    # because the least-squares trim leaves |phi| ~ 1e-20 rad (regression: < 1e-15)
    assert np.all(row[:, 5] == 1.0), row[:, 5]
    others = np.delete(row, [4, 5], axis=1)
    assert np.all(others == 0.0), others.tolist()
    assert np.all(np.abs(row[:, 4]) < 1e-15), row[:, 4]


@pytest.mark.parametrize("prefix", ["eq6.", "eq9.", "eq10.", "eq23.", "eq28.K.", "eq28.S.", "eq28.gain",
                                    "eq29."])
def test_model_reproduces_printed_values_within_tolerance(by_id, prefix):
    """Published: eqs. 6, 9, 10, 23, 28, 29 pass within their tolerance (except the cross checks)."""
    cs = [c for i, c in by_id.items() if i.startswith(prefix) and ".from_" not in i]
    assert cs, prefix
    bad = [_msg(c) for c in cs if c.status != "pass"]
    assert not bad, "\n".join(bad)


def test_eq8_coefficients_match_full_model(by_id):
    """Analytic: eq. 8 on the data file equals the full model's mass matrix / force Jacobian (rel 1e-6)."""
    cs = [c for i, c in by_id.items() if i.startswith("eq8.")]
    assert len(cs) == 13
    bad = [_msg(c) for c in cs if c.status != "pass" or c.rel_error > 1e-6]
    assert not bad, "\n".join(bad)
    for c in cs:  # the paper prints formulas only: no published number, labelled analytic
        assert c.published is None and c.comparison == "analytic" and c.basis == "analytic", c.record()
        assert c.reference is not None and c.record()["comparison"] == "analytic"


def test_eq22_is_a_condition_with_margin(by_id):
    """Published eta (28)/(29) vs the analytic bound ||S|| 0.002 (unit S): margin 0 at 0.75 m/s, 0.002 at 1.5 m/s."""
    lo, hi = by_id["eq22.eta.0.75"], by_id["eq22.eta.1.5"]
    for c, eta in ((lo, 0.002), (hi, 0.004)):
        assert c.comparison == "condition" and c.published == eta, _msg(c)
        assert math.isclose(c.reference, published.PAPER_DELTA_F_BOUND, rel_tol=1e-12), _msg(c)
        assert math.isclose(c.reproduced, eta - c.reference, rel_tol=0, abs_tol=1e-15), _msg(c)
        assert c.abs_error is None and c.rel_error is None, _msg(c)  # no "rel err 50 %" for a bound
    assert abs(lo.reproduced) < 1e-15 and lo.status == "published-inconsistency", _msg(lo)
    assert "only equality" in lo.evidence, lo.evidence
    assert math.isclose(hi.reproduced, 0.002, rel_tol=1e-9) and hi.status == "pass", _msg(hi)


def test_inconsistency_set_is_exactly_the_expected_one(checks):
    """Analytic: the printed numbers that contradict the paper's own equations, and only those."""
    got = {c.id for c in checks if c.status == "published-inconsistency"}
    assert got == EXPECTED_INCONSISTENT, (f"missing {sorted(EXPECTED_INCONSISTENT - got)}, "
                                          f"unexpected {sorted(got - EXPECTED_INCONSISTENT)}")
    for c in checks:
        if c.status == "published-inconsistency":
            assert c.basis == "paper", _msg(c)
            assert "should" in c.evidence.lower() or "requires" in c.evidence or "differ" in c.evidence, c.evidence


def test_no_fail_and_enough_checks(checks):
    """Issue 4: at least 20 checks, none failing, on the real model at rho = 1000."""
    n = counts(checks)
    assert len(checks) >= 20, n
    assert n["fail"] == 0, "\n".join(_msg(c) for c in checks if c.status == "fail")


def test_eq28_matches_full_model_closer_than_eq23(by_id):
    """Published (28) vs (23): our full model reproduces (28) K to 0.2 %, (23) is 0.55 % away."""
    ours = by_id["eq28.K.v"]
    printed10 = by_id["eq28.K.v.from_eq10"]
    assert ours.rel_error < 0.002, _msg(ours)
    assert printed10.rel_error > 0.005, _msg(printed10)


def test_sea_water_fails_the_checks(params):
    """Regression of the verdict logic: rho = 1025 moves eq. 10 out of tolerance -> fail, not inconsistency."""
    cs = paper_checks(reproduce(params.replace(water_density=1025.0)))
    failed = {c.id for c in cs if c.status == "fail"}
    assert "eq10.A.v.r" in failed, f"sea water should move eq. 10 A[v,r] out of 1.5 %: failed {sorted(failed)}"
