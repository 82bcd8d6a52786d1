"""Diving-plane linear models (beyond the paper): numeric block, analytic, reduced (Healey-Lienard).

States w, q, theta, z (reduced: q, theta, z), input stern plane. The numeric model is the
diving block of the 12-state finite-difference linearisation at trim; the analytic ones are
built from the hydrodynamic derivatives (auvcli.linearize.dive.analytic_dive / _reduced).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from auvcli.control.smc import design
from auvcli.control.spec import DesignSpec, EtaRule
from auvcli.linearize import DIVE_INPUTS, DIVE_REDUCED_STATES, DIVE_STATES, LinearModel, numeric
from auvcli.linearize.dive import (
    analytic_dive,
    analytic_dive_reduced,
    dive_coefficients,
    dive_model_comparison,
    inertial_coupling,
)
from auvcli.trim import trim
from auvcli.vehicle.dynamics import STATE_NAMES, compile_model
from auvcli.vehicle.params import VehicleParams

#: The speed envelope of the issue (0.5-1.8 m/s; the propeller limit is near 1.9 m/s).
ENVELOPE = np.array([0.5, 0.75, 1.0, 1.25, 1.5, 1.8])
DIVE_IDX = [STATE_NAMES.index(s) for s in DIVE_STATES]


@pytest.fixture(scope="module")
def comparison(params, model):
    """Numeric, analytic and reduced models over the envelope, with the comparison."""
    return dive_model_comparison(params, ENVELOPE, model=model)


@pytest.fixture(scope="module")
def dive_numeric(linear_full):
    """Numeric (w, q, theta, z) block at the paper speeds 0.75 and 1.5 m/s."""
    return linear_full.dive()


# --- structure ------------------------------------------------------------------------------

def test_dive_block_is_the_subsystem_of_the_full_model(linear_full, dive_numeric):
    assert dive_numeric.states == DIVE_STATES and dive_numeric.inputs == DIVE_INPUTS
    np.testing.assert_array_equal(dive_numeric.A, linear_full.A[:, DIVE_IDX][:, :, DIVE_IDX])
    np.testing.assert_array_equal(dive_numeric.B, linear_full.B[:, DIVE_IDX][:, :, [1]])
    red = linear_full.dive_reduced()
    assert red.states == DIVE_REDUCED_STATES
    np.testing.assert_array_equal(red.A, dive_numeric.A[:, 1:, 1:])   # the w row and column dropped
    np.testing.assert_array_equal(red.B, dive_numeric.B[:, 1:])


def test_kinematic_rows(dive_numeric, params, paper_speeds):
    """Analytic: z_dot = -u sin(theta) + v cos(theta) sin(phi) + w cos(theta) cos(phi) linearised
    at theta = phi = 0 gives d/dw = 1, d/dtheta = -u0 (and 0 on q, z); theta_dot = cos(phi) q
    - sin(phi) r gives d/dq = 1; depth enters no force, so the z column is 0. Numeric rows
    (central differences of the NED kinematics: exact for the linear terms up to rounding) and
    analytic rows, both; the reduced model keeps z_dot = -u0 theta (w = 0)."""
    an = analytic_dive(params, paper_speeds)
    red_an = analytic_dive_reduced(params, paper_speeds)
    for lm, tol in ((dive_numeric, 1e-9), (an, 0.0)):
        for i, u0 in enumerate(paper_speeds):
            A = lm.A[i]
            np.testing.assert_allclose(A[3], [1.0, 0.0, -u0, 0.0], rtol=0, atol=tol)
            np.testing.assert_allclose(A[2], [0.0, 1.0, 0.0, 0.0], rtol=0, atol=tol)
            np.testing.assert_array_equal(A[:, 3], 0.0)
            np.testing.assert_array_equal(lm.B[i, 2:], 0.0)
    for lm in (red_an, dive_numeric.dive_reduced()):
        for i, u0 in enumerate(paper_speeds):
            np.testing.assert_allclose(lm.A[i, 2], [0.0, -u0, 0.0], atol=1e-9)
            np.testing.assert_allclose(lm.A[i, 1], [1.0, 0.0, 0.0], atol=1e-9)


def test_analytic_scaling_and_restoring_moment(params):
    """Analytic: every hydrodynamic entry of the (w, q) rows carries one factor u0 and the
    stern-plane terms u0^2, except the theta column, which is hydrostatic and speed-free:
    M_theta = -(z_G W - z_B B) = -0.061 m * 53 400 N = -3257 N m/rad (restoring: G below B)."""
    u0 = np.array([0.5, 1.0, 2.0])
    lm = analytic_dive(params, u0)
    for i, s in enumerate(u0):
        np.testing.assert_allclose(lm.A[i, :2, :2], s * lm.A[1, :2, :2], rtol=1e-13)
        np.testing.assert_allclose(lm.A[i, :2, 2], lm.A[1, :2, 2], rtol=1e-13)
        np.testing.assert_allclose(lm.B[i, :2], s**2 * lm.B[1, :2], rtol=1e-13)
    c = dive_coefficients(params, 1.0)
    assert c["Mtheta"] == pytest.approx(-0.061 * 53400.0, rel=1e-12)  # analytic, from the data
    assert lm.A[1, 1, 2] < 0, "pitch stiffness must be restoring"


# --- numeric vs analytic --------------------------------------------------------------------

def test_numeric_and_analytic_agree_to_kappa_squared(comparison, model):
    """Numeric (6-DOF) vs analytic (w, q, theta, z) over 0.5-1.8 m/s.

    Why they differ: at straight, level trim every force derivative that couples the diving
    plane to u, v, p, r is zero (cross-flow drag |w| w is quadratic, the propeller terms carry
    epsilon = 0 at the trim rpm, X_wq w q etc. are products, X_theta = -(W - B) = 0), so the
    only coupling is inertial: m z_G (surge-pitch) and the products of inertia. The dive rows of
    the numeric A use the dive block of M^-1 = inverse of the Schur complement, so the q row is
    scaled by 1 / (1 - kappa^2), kappa = m z_G / sqrt(M_uu M_qq) = 0.019: the relative
    difference is kappa^2 = 3.7e-4 to first order. Bound (analytic): between 0.8 and 1.2 kappa^2
    -- so the difference is both small and really this coupling."""
    kappa = float(inertial_coupling(model))
    M = np.asarray(model.M)
    assert kappa == pytest.approx(M[0, 4] / np.sqrt(M[0, 0] * M[4, 4]), rel=1e-12)  # m z_G dominates
    mr = comparison.max_rel()
    worst = np.maximum(mr["A_analytic"], mr["B_analytic"])
    assert np.all(worst < 1.2 * kappa**2), f"max rel diff {worst} vs kappa^2 {kappa**2:.3e}"
    assert np.all(worst > 0.8 * kappa**2), f"max rel diff {worst}: the coupling should be visible"
    # structural zeros are the same
    nz = comparison.numeric.A != 0
    np.testing.assert_array_equal(comparison.analytic.A != 0, nz)


def test_removing_the_inertial_couplings_makes_them_agree(params):
    """Analytic: with z_G = 0 but z_B = -0.061 m (the same metacentric height, so the same
    restoring M_theta) and no products of inertia, the mass matrix is block-diagonal between
    (w, q) and (u, v, p, r), and numeric and analytic dive models are the same up to the
    finite-difference error. Central differences are exact on the linear terms; the only
    residue is the O(h) error at the |w| w kink of the cross-flow drag (h = 6e-6): in A[w, w]
    rho/2 C_dz b dx * 11 h / (m - Z_wdot) = 2.4e-7 1/s, in A[q, q] rho/2 C_dz b dx * h
    sum |x_k|^3 / (I_y - M_qdot) = 6.9e-7 1/s, i.e. < 3e-6 relative at 0.5 m/s (the entries
    scale with u0, the residue does not). Bounds: 1e-6 1/s absolute and 5e-6 relative in A,
    100 times below the coupled difference; b has no kink: 1e-12."""
    q = params.replace(cg=(0.0, 0.0, 0.0), cb=(0.0, 0.0, -0.061), products_of_inertia=(0.0, 0.0, 0.0))
    cq = dive_model_comparison(q, [0.5, 0.75, 1.5, 1.8])
    assert float(inertial_coupling(compile_model(q))) == 0.0
    mr = cq.max_rel()
    assert mr["A_analytic"].max() < 5e-6, f"decoupled numeric vs analytic A: max rel diff {mr['A_analytic']}"
    assert mr["B_analytic"].max() < 1e-12, f"decoupled numeric vs analytic b: max rel diff {mr['B_analytic']}"
    errA = np.abs(cq.numeric.A - cq.analytic.A).max()
    assert errA < 1e-6, f"decoupled numeric vs analytic A: max abs diff {errA:.2e} 1/s"
    np.testing.assert_allclose(cq.analytic.A[:, 1, 2], analytic_dive(params, cq.speed).A[:, 1, 2],
                               rtol=0.01)  # same restoring stiffness (within the w-q coupling)


def test_healey_lienard_reduced_vs_the_analytic_block(params, paper_speeds):
    """The Healey-Lienard model drops w and w_dot; the (q, theta, z) block of the 4-state model
    keeps the heave-pitch inertial coupling m x_G + Z_qdot, m x_G + M_wdot.

    Analytic: with Z_qdot = M_wdot = 0 (x_G = 0 here) the two are identical. With the real data
    the stern-plane entry differs by the predicted factor (derivation: b_q of the 2x2 solve over
    M_ds / M_qq'): (1 - M_qw Z_ds / (M_ww M_ds)) / (1 - mu^2), mu^2 = M_wq M_qw / (M_ww M_qq)."""
    q = params.replace(derivatives={"Zqdot": 0.0, "Mwdot": 0.0})
    np.testing.assert_allclose(analytic_dive_reduced(q, paper_speeds).A,
                               analytic_dive(q, paper_speeds).dive_reduced().A, rtol=1e-13, atol=1e-16)
    np.testing.assert_allclose(analytic_dive_reduced(q, paper_speeds).B,
                               analytic_dive(q, paper_speeds).dive_reduced().B, rtol=1e-13)
    full, red = analytic_dive(params, paper_speeds), analytic_dive_reduced(params, paper_speeds)
    c = dive_coefficients(params, paper_speeds)
    m = params.mass
    Mww, Mqq = m - c["Zwdot"], params.inertia[1] - c["Mqdot"]
    Mwq, Mqw = -c["Zqdot"], -c["Mwdot"]
    ratio = (1 - Mqw * c["Zds"] / (Mww * c["Mds"])) / (1 - Mwq * Mqw / (Mww * Mqq))
    np.testing.assert_allclose(full.B[:, 1, 0] / red.B[:, 0, 0], ratio, rtol=1e-12)
    assert np.all(np.abs(ratio - 1) > 0.01), "the heave-pitch coupling is a few per cent here"


def test_reduced_vs_numeric_difference_is_the_heave_pitch_coupling(comparison):
    """Regression (pinned, 0.5-1.8 m/s): Healey-Lienard vs the numeric model with w dropped
    differ by 1.5 % in A and 3.3 % in b, speed-independent (both sides scale the same way);
    the reason is the test above (w_dot kept in the numeric q row through M^-1)."""
    mr = comparison.max_rel()
    np.testing.assert_allclose(mr["A_reduced"], 0.01502, rtol=0.01)
    np.testing.assert_allclose(mr["B_reduced"], 0.03329, rtol=0.01)


# --- batching ---------------------------------------------------------------------------------

def test_batch_over_speeds_equals_single_speeds(params, model, comparison):
    for fn in (analytic_dive, analytic_dive_reduced):
        batch = fn(params, ENVELOPE)
        for i, s in enumerate(ENVELOPE):
            one = fn(params, s)
            np.testing.assert_allclose(batch.A[i], one.A[0], rtol=1e-13, atol=1e-16)
            np.testing.assert_allclose(batch.B[i], one.B[0], rtol=1e-13)
    for i, s in enumerate(ENVELOPE):
        one = numeric(params, trim(params, s, model=model), model=model).dive()
        err = np.abs(one.A[0] - comparison.numeric.A[i]).max()
        assert err < 1e-10, f"{s} m/s: numeric dive batch vs single differ by {err:.2e}"
        np.testing.assert_allclose(one.B[0], comparison.numeric.B[i], rtol=1e-10, atol=1e-14)


def test_analytic_dive_parameter_batch(params):
    vs = [params.replace(water_density=r, derivatives={"Mqdot": mq})
          for r, mq in ((1000.0, -0.017), (1025.0, -0.02))]
    batch = analytic_dive(VehicleParams.stack(vs), [0.75, 1.5])
    for i, (v, s) in enumerate(zip(vs, (0.75, 1.5), strict=True)):
        np.testing.assert_allclose(batch.A[i], analytic_dive(v, s).A[0], rtol=1e-13, atol=1e-16)
        np.testing.assert_allclose(batch.B[i], analytic_dive(v, s).B[0], rtol=1e-13)


# --- open-loop poles and controllability -------------------------------------------------------

def test_open_loop_poles_over_the_envelope(comparison):
    """Each model has exactly one zero pole (z is a pure integrator of w - u0 theta) and every
    other pole in the open left half-plane: the pitch mode is restoring, not a near-zero
    theta pole, because G is below B (M_theta < 0)."""
    for name in ("numeric", "analytic", "reduced_numeric", "reduced_analytic"):
        ev = getattr(comparison, f"eig_{name}")
        small = np.abs(ev) < 1e-9
        assert np.all(small.sum(axis=1) == 1), (name, ev)
        assert np.all(ev[~small].real < -0.04), (name, ev)


def test_pitch_mode_regression(comparison):
    """Regression (pinned at 0.75 m/s): full model heave mode -0.0917, coupled pitch mode
    -0.2307 +- 0.2132j; the reduced model's pitch mode -0.2017 +- 0.1614j. Neglecting w moves
    the pitch mode by ~15 % and removes the heave mode."""
    i = list(ENVELOPE).index(0.75)
    ev = comparison.eig_numeric[i]
    np.testing.assert_allclose(sorted(ev.real), [-0.23066, -0.23066, -0.09174, 0.0], atol=2e-4)
    np.testing.assert_allclose(np.abs(ev.imag).max(), 0.21315, atol=2e-4)
    er = comparison.eig_reduced_numeric[i]
    np.testing.assert_allclose(sorted(er.real), [-0.20173, -0.20173, 0.0], atol=2e-4)
    np.testing.assert_allclose(np.abs(er.imag).max(), 0.16139, atol=2e-4)


def test_no_metacentric_height_gives_a_near_zero_theta_pole(params):
    """Analytic: with z_G W = z_B B the hydrostatic pitch stiffness vanishes, the theta column
    of the (w, q) rows is zero and the reduced model has a double pole at 0 (theta and z both
    integrators) -- the contrast to the restoring pitch mode of the real data."""
    q = params.replace(cg=(0.0, 0.0, 0.0))
    red = analytic_dive_reduced(q, 0.75)
    ev = np.linalg.eigvals(red.A[0])
    assert np.sum(np.abs(ev) < 1e-12) == 2, ev
    np.testing.assert_array_equal(analytic_dive(q, 0.75).A[0, :2, 2], 0.0)


def test_controllable_over_the_envelope(comparison):
    """(A, b) is controllable for all four models at every speed of 0.5-1.8 m/s: full rank and
    a scale-free PBH margin of at least 5e-3 (regression: the smallest is 6.4e-3, at 0.5 m/s,
    where the fin authority ~ u0^2 is weakest)."""
    for k, r in comparison.ctrb_rank.items():
        n = 4 if k in ("numeric", "analytic") else 3
        assert np.all(r == n), (k, r)
        assert np.all(comparison.pbh_margin[k] > 5e-3), (k, comparison.pbh_margin[k])
    pm = comparison.pbh_margin["numeric"]
    assert np.argmin(pm) == 0, "the weakest speed is the slowest"


def test_comparison_result_object(comparison):
    df = comparison.to_pandas()
    assert list(df["speed_mps"]) == list(ENVELOPE) and len(df) == len(ENVELOPE)
    assert "max_rel_A_analytic" in df.columns and "pbh_margin_reduced_analytic" in df.columns
    rec = comparison.record(1)
    json.dumps(rec)
    assert rec["speed_mps"] == 0.75 and "m z_G" in rec["explanation"]
    assert len(rec["eigenvalues"]["numeric"]) == 4 and len(rec["eigenvalues"]["reduced_analytic"]) == 3


# --- design readiness with the existing smc.design --------------------------------------------

def dive_poles(u0: float, n: int = 3) -> tuple[float, ...]:
    """Recommended depth poles: {0, -0.2, -0.3} at 0.75 m/s, scaled with u0 (4 states: add
    -0.15, near the open-loop heave mode). Scaling with u0 keeps lambda / u0 -- the pitch per
    metre of depth error on the sliding surface and the depth path in space -- the same."""
    s = u0 / 0.75
    base = (0.0, -0.2, -0.3) if n == 3 else (0.0, -0.15, -0.2, -0.3)
    return tuple(p * s for p in base)


def _spec(poles) -> DesignSpec:
    return DesignSpec(poles=tuple(poles), eta=EtaRule("constant", 0.01), phi=0.1,
                      plane="dive" if len(poles) == 4 else "dive-reduced")


def _at(lm: LinearModel, i: int) -> LinearModel:
    return LinearModel(lm.A[i:i + 1], lm.B[i:i + 1], lm.states, lm.inputs, lm.speed[i:i + 1], lm.method)


@pytest.mark.parametrize("speed", [0.75, 1.5])
def test_smc_design_on_the_reduced_model(linear_full, speed):
    """smc.design on the numeric (q, theta, z) model: (a) the closed-loop poles are the placed
    ones; (b) S is the unit left null vector of A - bK with smc's sign convention S[0] > 0
    (here S_q > 0); analytic: on the reduced model S_theta / S_q = -(l1 + l2) and
    S_z / S_q = -l1 l2 / u0; (c) S^T b != 0 (|S^T b| > 0.5 |b|: the stern plane acts on q)."""
    i = [0.75, 1.5].index(speed)
    red = linear_full.dive_reduced()
    poles = dive_poles(speed)
    law = design(_at(red, i), _spec(poles))
    np.testing.assert_allclose(np.sort(law.closed_loop_eigenvalues()[0].real), np.sort(poles), atol=1e-9)
    np.testing.assert_allclose(law.closed_loop_eigenvalues()[0].imag, 0.0, atol=1e-9)
    S = law.S[0]
    assert abs(np.linalg.norm(S) - 1) < 1e-12 and S[0] > 0
    np.testing.assert_allclose(S @ law.Ac[0], 0.0, atol=1e-12)
    l1, l2 = poles[1], poles[2]
    np.testing.assert_allclose(S[1] / S[0], -(l1 + l2), rtol=1e-9)
    np.testing.assert_allclose(S[2] / S[0], -l1 * l2 / speed, rtol=1e-9)
    b = red.B[i, :, 0]
    assert abs(law.S_dot_b[0]) > 0.5 * np.linalg.norm(b)
    assert law.K[0, 2] == 0.0 or abs(law.K[0, 2]) < 1e-12  # the zero pole is z's own integrator


@pytest.mark.parametrize("speed", [0.75, 1.5])
def test_smc_design_on_the_full_dive_model(dive_numeric, speed):
    """The one design function on the 4-state (w, q, theta, z) model: placed poles, unit left
    null vector (analytic: S^T A_c = 0), S^T b != 0."""
    i = [0.75, 1.5].index(speed)
    poles = dive_poles(speed, 4)
    law = design(_at(dive_numeric, i), _spec(poles))
    np.testing.assert_allclose(np.sort(law.closed_loop_eigenvalues()[0].real), np.sort(poles), atol=1e-9)
    S = law.S[0]
    assert abs(np.linalg.norm(S) - 1) < 1e-12 and S[0] > 0
    np.testing.assert_allclose(S @ law.Ac[0], 0.0, atol=1e-12)
    assert abs(law.S_dot_b[0]) > 1e-3


def test_four_state_placement_is_possible(dive_numeric):
    """What the 4-state design will give once the design function takes n states: Ackermann
    on (w, q, theta, z) places {0, -0.15, -0.2, -0.3} (x u0/0.75), the left null vector exists
    and S^T b != 0 (python-control directly; no design function of ours)."""
    import control

    for i, u0 in enumerate((0.75, 1.5)):
        A, b = dive_numeric.A[i], dive_numeric.B[i]
        poles = dive_poles(u0, 4)
        K = np.asarray(control.acker(A, b, poles)).ravel()
        Ac = A - b @ K[None]
        np.testing.assert_allclose(np.sort(np.linalg.eigvals(Ac).real), np.sort(poles), atol=1e-8)
        w, V = np.linalg.eig(Ac.T)
        S = np.real(V[:, np.argmin(np.abs(w))])
        S = S / np.linalg.norm(S)
        np.testing.assert_allclose(S @ Ac, 0.0, atol=1e-10)
        assert abs(S @ b[:, 0]) > 0.5 * np.linalg.norm(b)


# --- CLI ----------------------------------------------------------------------------------------

@pytest.mark.parametrize(("plane", "states"), [("dive", list(DIVE_STATES)),
                                              ("dive-reduced", list(DIVE_REDUCED_STATES))])
@pytest.mark.parametrize("method", ["numeric", "analytic"])
def test_cli_linearize_dive_json(cli, dive_numeric, params, plane, states, method):
    res = cli("linearize", "--speed", "0.75", "--plane", plane, "--method", method, "--json")
    assert res.code == 0, res.stderr
    d = json.loads(res.stdout)
    assert d["states"] == states and d["inputs"] == ["stern_plane"]
    units = {"w": "m/s", "q": "rad/s", "theta": "rad", "z": "m"}
    assert d["state_units"] == [units[s] for s in states] and d["input_units"] == ["rad"]
    A, B = np.array(d["A"]), np.array(d["B"])
    assert A.shape == (len(states),) * 2 and B.shape == (len(states), 1)
    if method == "numeric" and plane == "dive":
        np.testing.assert_allclose(A, dive_numeric.A[0], rtol=1e-12, atol=1e-15)
    if method == "analytic" and plane == "dive-reduced":
        np.testing.assert_allclose(A, analytic_dive_reduced(params, 0.75).A[0], rtol=1e-12)


def test_cli_linearize_dive_text(cli):
    res = cli("linearize", "--speed", "1.5", "--plane", "dive")
    assert res.code == 0, res.stderr
    for needle in ("theta [rad]", "z [m]", "stern_plane [rad]", "A =", "B ="):
        assert needle in res.stdout, res.stdout


def test_cli_bad_plane_exit_2(cli, one_line_error):
    one_line_error(cli("linearize", "--speed", "0.75", "--plane", "diving"), 2, "--plane", "dive-reduced", "yaw")


@pytest.mark.parametrize(("speed", "slowest"), [(0.75, -0.0635), (1.5, -0.2899)])
def test_reduced_design_on_the_full_dive_model(linear_full, dive_numeric, speed, slowest):
    """The reduced-model gain (K_w = 0) applied to the numeric (w, q, theta, z) model: still one
    zero pole (z) and the rest stable, but the neglected heave leaves a slower real mode than
    the placed ones (regression, pinned: -0.0635 1/s at 0.75 m/s against the placed -0.2;
    -0.290 at 1.5 m/s against -0.4). This is what a 4-state design would fix."""
    i = [0.75, 1.5].index(speed)
    red = linear_full.dive_reduced()
    law = design(_at(red, i), _spec(dive_poles(speed)))
    K4 = np.r_[0.0, law.K[0]]
    ev = np.linalg.eigvals(dive_numeric.A[i] - dive_numeric.B[i] @ K4[None])
    small = np.abs(ev) < 1e-9
    assert small.sum() == 1 and np.all(ev[~small].real < 0), ev
    assert ev[~small].real.max() == pytest.approx(slowest, abs=5e-4)
