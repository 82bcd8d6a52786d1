"""Acceptance: every printed number of the paper, through the check machinery of ``auvcli check``,
on the shipped config file ``configs/paper.toml``.

Expected values are *published* (``auvcli/paper/published.csv``: equation, value, tolerance and
its reason); each test puts the reproduced value, the printed one and the error in its message.
The set of *published-inconsistency* verdicts is pinned as well (*analytic*: it follows from the
paper's own printed numbers, see auvcli/paper/consistency/), and every one of them must rest on
two independent computations that agree, so a bug of ours cannot be blamed on the paper.
"""

from __future__ import annotations

import math

import pytest

from auvcli.paper import published
from auvcli.paper.checks import paper_checks
from auvcli.paper.checks.record import KINDS, counts, counts_by_kind, summary_line
from auvcli.paper.checks.references import design_inputs, input_ids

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
def rep(shipped_reproduction):
    return shipped_reproduction


@pytest.fixture(scope="module")
def checks(shipped_checks):
    return shipped_checks


@pytest.fixture(scope="module")
def by_id(checks):
    return {c.id: c for c in checks}


def _msg(c) -> str:
    if c.comparison == "condition":
        return (f"{c.equation} {c.quantity} [{c.id}]: printed {c.published:g}, bound {c.reference:.6g}, margin "
                f"{c.reproduced:.3g}, status {c.status}")
    rel = "n/a" if c.rel_error is None else f"{c.rel_error:.3%}"
    return (f"{c.equation} {c.quantity} [{c.id}, {c.kind}]: reproduced {c.reproduced!r}, "
            f"{'published' if c.published is not None else 'reference'} {c.target!r}, abs err "
            f"{c.abs_error:.3g}, rel err {rel}, tolerance {c.tolerance:.3g}, status {c.status}")


CHECKED_IDS = list(published.ids("eq"))


@pytest.mark.parametrize("pid", CHECKED_IDS)
def test_every_printed_number_is_checked_and_not_failed(by_id, pid):
    """Published (each row of published.csv, its tolerance and tolerance_reason): checked, not a fail."""
    assert pid in by_id, f"printed number {pid} ({published.get(pid).equation}) has no check"
    c = by_id[pid]
    assert c.status != "fail", _msg(c)
    assert c.tolerance_reason, f"{pid}: published.csv gives no reason for its tolerance"


def test_design_inputs_are_config_vs_paper_checks(rep, by_id):
    """Published: the config's poles, eta, phi and Delta f bound are checked against the printed inputs, exactly."""
    ids = input_ids()
    assert ids == ["eq28.phi", "eq29.phi"], ids
    inputs = [c for c in by_id.values() if c.kind == "config-vs-paper"]
    assert {c.id for c in inputs} >= {*ids, "input.pole.1", "input.pole.2", "input.pole.3", "input.eta.0.75",
                                      "input.eta.1.5", "input.delta_f_bound"}, sorted(c.id for c in inputs)
    assert all(c.status == "pass" for c in inputs), [_msg(c) for c in inputs if c.status != "pass"]
    for x in design_inputs(rep):
        assert x["used"] == x["published"], x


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
    import numpy as np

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


@pytest.mark.parametrize("prefix", ["eq6.", "eq9.", "eq10.", "eq28.K.", "eq28.S.", "eq28.gain", "eq29.",
                                    "eq22.model."])
def test_model_reproduces_printed_values_within_tolerance(by_id, prefix):
    """Published: the model-vs-paper checks of eqs. 6, 9, 10, 22 (on the model), 28, 29 pass within tolerance."""
    cs = [c for i, c in by_id.items() if i.startswith(prefix) and c.kind == "model-vs-paper"]
    assert cs, prefix
    bad = [_msg(c) for c in cs if c.status != "pass"]
    assert not bad, "\n".join(bad)


def test_eq8_is_internal_not_a_reproduction(by_id):
    """Analytic: eq. 8 on the data file equals the full model's mass matrix / force Jacobian (rel 1e-6).

    Both come from the same data file, so these are formula-vs-model (internal) checks: labelled
    so, and not counted among the reproduction passes.
    """
    cs = [c for i, c in by_id.items() if i.startswith("eq8.")]
    assert len(cs) == 13
    bad = [_msg(c) for c in cs if c.status != "pass" or c.rel_error > 1e-6]
    assert not bad, "\n".join(bad)
    for c in cs:
        assert c.published is None and c.comparison == "analytic" and c.kind == "formula-vs-model", c.record()


def test_eq22_as_printed_is_a_paper_condition(by_id):
    """Published eta (28)/(29) vs the printed bound 0.002 x ||S printed||: equality at 0.75 m/s, 2x at 1.5 m/s."""
    lo, hi = by_id["eq22.eta.0.75"], by_id["eq22.eta.1.5"]
    for c, eta in ((lo, 0.002), (hi, 0.004)):
        assert c.comparison == "condition" and c.kind == "paper-vs-paper" and c.published == eta, _msg(c)
        assert math.isclose(c.reproduced, eta - c.reference, rel_tol=0, abs_tol=1e-15), _msg(c)
        assert c.abs_error is None and c.rel_error is None, _msg(c)  # no "rel err 50 %" for a bound
    # analytic: ||S(28)|| = 0.99996 (4 decimals), so the margin 8e-8 is inside the print band 1.7e-7
    assert abs(lo.reproduced) <= lo.tolerance and lo.status == "published-inconsistency", _msg(lo)
    assert "only equality" in lo.evidence, lo.evidence
    assert math.isclose(hi.reproduced, 0.002, rel_tol=1e-4) and hi.status == "pass", _msg(hi)


def test_eq22_on_the_model_holds_with_a_margin(rep, by_id):
    """Published (22) read as printed (strict), on the model along the shipped manoeuvre.

    Analytic bound of the disturbance part: ||M_vr^-1 (4 N, 10 N m)|| ~ 6.6e-4 (config comment);
    the model's nonlinearity adds < 2e-4, so max ||Delta f|| must lie in [6e-4, 1e-3] at both speeds.
    """
    e = rep.eq22
    assert e is not None
    for i, s in enumerate(e.speed):
        c = by_id[f"eq22.model.{float(s):g}"]
        assert 6e-4 < e.sup_delta_f[i] < 1e-3, _msg(c)
        assert e.sup_disturbance[i] <= e.sup_delta_f[i] + e.sup_nonlinear[i] + 1e-15
        assert c.status == "pass" and c.reproduced > 0 and c.kind == "model-vs-paper", _msg(c)


def test_inconsistency_set_is_exactly_the_expected_one_and_rests_on_two_computations(checks):
    """Analytic: the printed numbers that contradict the paper's own equations, and only those; each backed
    by a second, independent computation that agrees with ours to its stated agreement_tol."""
    got = {c.id for c in checks if c.status == "published-inconsistency"}
    assert got == EXPECTED_INCONSISTENT, (f"missing {sorted(EXPECTED_INCONSISTENT - got)}, "
                                          f"unexpected {sorted(got - EXPECTED_INCONSISTENT)}")
    for c in checks:
        if c.status == "published-inconsistency":
            assert c.kind in ("paper-vs-paper", "model-vs-paper"), _msg(c)
            assert c.independent is not None and c.agreement <= c.agreement_tol, _msg(c)


def test_counts_by_kind_separate_reproduction_from_internal_checks(checks):
    """Issue 12: counts per kind add up; only model-vs-paper passes are reproduction passes; none fails."""
    n = counts(checks)
    by = counts_by_kind(checks)
    assert set(by) == set(KINDS)
    assert sum(b["n"] for b in by.values()) == len(checks)
    assert sum(b["pass"] for b in by.values()) == n["pass"]
    assert n["fail"] == 0, "\n".join(_msg(c) for c in checks if c.status == "fail")
    # regression (pinned): 48 model-vs-paper checks, 23 paper-vs-paper, 14 internal, 9 inputs
    assert {k: b["n"] for k, b in by.items()} == {"model-vs-paper": 48, "paper-vs-paper": 23,
                                                   "formula-vs-model": 14, "config-vs-paper": 9}, by
    line = summary_line(checks)
    assert f"Reproduction (model vs paper): {by['model-vs-paper']['pass']} of 48 pass" in line, line


def test_eq28_matches_full_model_closer_than_eq23(by_id):
    """Published (28) vs (23): our full model reproduces (28) K to 0.2 %, (23) is 0.55 % away."""
    ours = by_id["eq28.K.v"]
    printed10 = by_id["eq28.K.v.from_eq10"]
    assert ours.rel_error < 0.002, _msg(ours)
    assert printed10.rel_error > 0.005, _msg(printed10)


def test_sea_water_config_fails_the_check(shipped_config_path, tmp_path, cli_runner):
    """Regression of the verdict logic on a config: rho = 1025 moves eq. 10 out of tolerance -> fail, exit 1."""
    text = shipped_config_path.read_text(encoding="utf-8")
    assert "water_density_kg_m3 = 1000.0" in text
    cfg = tmp_path / "sea.toml"
    cfg.write_text(text.replace("water_density_kg_m3 = 1000.0", "water_density_kg_m3 = 1025.0")
                   .replace('file = "vehicles/', f'file = "{shipped_config_path.parent.as_posix()}/vehicles/'),
                   encoding="utf-8")
    res = cli_runner("check", "--quick", "--config", str(cfg))
    assert res.code == 1, res.stdout[-2000:] + res.stderr
    assert "eq10.A.v.r" in res.stderr or "eq10.A.v.v" in res.stderr, res.stderr


def test_a_sign_error_in_our_gain_is_a_fail_not_an_inconsistency(rep, monkeypatch):
    """Analytic: K x 1.005 from our Ackermann disagrees with the characteristic-polynomial K -> fail (not blamed
    on the paper)."""
    import dataclasses

    law10 = rep.law_printed10
    bad = dataclasses.replace(rep, law_printed10=dataclasses.replace(law10, K=law10.K * 1.005))
    cs = {c.id: c for c in paper_checks(bad)}
    assert cs["eq23.K.v"].status == "fail", _msg(cs["eq23.K.v"])
    assert cs["eq28.K.v.from_eq10"].status == "fail", _msg(cs["eq28.K.v.from_eq10"])


def test_eq5_check_and_finding_share_one_evidence(rep):
    """Regression: the eq. 5 check and the eq. 5 finding read the reproduction's one Euler-rate evidence
    (:attr:`Reproduction.eq5_evidence`, computed once), equal to computing it afresh, and the finding records
    the same numbers the check judges."""
    from auvcli.paper.checks.model import eq5_checks
    from auvcli.paper.checks.references import EQ5_ANGLES, euler_rate_evidence
    from auvcli.paper.consistency.model import finding_eq5

    assert rep.eq5_evidence is rep.eq5_evidence  # cached on the reproduction
    assert rep.eq5_evidence == euler_rate_evidence(*EQ5_ANGLES)
    assert finding_eq5(rep).numbers["T_check"] == finding_eq5().numbers["T_check"] == rep.eq5_evidence
    shared, fresh = eq5_checks(rep), eq5_checks()
    assert [c.record() for c in shared] == [c.record() for c in fresh]
    assert shared[0].reproduced == max(rep.eq5_evidence["T_vs_fd"], rep.eq5_evidence["TJ_minus_I"])
