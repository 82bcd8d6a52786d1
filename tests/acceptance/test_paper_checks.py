"""Acceptance: every printed number of the paper, through the check machinery of ``auvcli check``.

Expected values are *published* (``auvcli/paper/published.csv``: equation, value, tolerance);
each test puts the reproduced value, the printed one and the error in its message. The
set of *published-inconsistency* verdicts is pinned as well (*analytic*: it follows from
the paper's own printed numbers, see auvcli/paper/consistency.py), so a change that turns
an inconsistency into a silent pass, or a pass into a fail, breaks CI.
"""

from __future__ import annotations

import pytest

from auvcli.paper import published
from auvcli.paper.checks import counts, paper_checks, reproduce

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
def checks(params):
    return paper_checks(reproduce(params))


@pytest.fixture(scope="module")
def by_id(checks):
    return {c.id: c for c in checks}


def _msg(c) -> str:
    rel = "n/a" if c.rel_error is None else f"{c.rel_error:.3%}"
    return (f"{c.equation} {c.quantity} [{c.id}]: reproduced {c.reproduced:.6g}, "
            f"{'published' if c.published is not None else 'reference'} {c.target:.6g}, abs err "
            f"{c.abs_error:.3g}, rel err {rel}, tolerance {c.tolerance:.3g}, status {c.status}")


@pytest.mark.parametrize("pid", published.ids("eq"))
def test_every_printed_number_is_checked_and_not_failed(by_id, pid):
    """Published (each row of published.csv, its tolerance): reproduced and not a fail."""
    assert pid in by_id, f"printed number {pid} ({published.get(pid).equation}) has no check"
    c = by_id[pid]
    assert c.published == published.get(pid).value, _msg(c)
    assert c.status != "fail", _msg(c)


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
