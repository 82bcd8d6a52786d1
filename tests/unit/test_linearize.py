"""Linearisation (eqs. 7-10): the generic Jacobian, numeric vs analytic yaw models, batching."""

from __future__ import annotations

import control
import numpy as np
import pytest

from auvcli.linearize import YAW_STATES, analytic_yaw, eq8_coefficients, jacobians, numeric
from auvcli.trim import trim
from auvcli.vehicle.dynamics import STATE_NAMES, compile_model
from auvcli.vehicle.params import VehicleParams

YAW_IDX = [STATE_NAMES.index(s) for s in YAW_STATES]


# --- the generic central-difference Jacobian ---------------------------------------------

def _linear_system(rng, n=5, m=2, batch=()):
    A = rng.normal(size=batch + (n, n))
    B = rng.normal(size=batch + (n, m))
    c = rng.normal(size=batch + (n,))

    def f(x, u):
        return np.einsum("...ij,...j->...i", A, x) + np.einsum("...ij,...j->...i", B, u) + c

    return A, B, f


def test_jacobians_of_a_linear_system_unbatched():
    """Analytic: the Jacobians of f = A x + B u + c are A and B (central differences are
    exact for a linear map up to rounding), and the shapes are (n, n), (n, m) for one point."""
    rng = np.random.default_rng(0)
    A, B, f = _linear_system(rng)
    x0, u0 = rng.normal(size=5), rng.normal(size=2)
    Ja, Jb = jacobians(f, x0, u0)
    assert Ja.shape == (5, 5) and Jb.shape == (5, 2), (Ja.shape, Jb.shape)
    assert np.abs(Ja - A).max() < 1e-9 and np.abs(Jb - B).max() < 1e-9


def test_jacobians_of_a_linear_system_batched():
    """Batch of operating points (N,) and a (2, 3) grid with per-point matrices, as the
    parameter batches of a Monte Carlo run are laid out (batch on the trailing axes)."""
    rng = np.random.default_rng(1)
    A, B, f = _linear_system(rng)
    x0, u0 = rng.normal(size=(4, 5)), rng.normal(size=(4, 2))
    Ja, Jb = jacobians(f, x0, u0, state_scale=np.full(5, 3.0), input_scale=np.full(2, 0.1))
    assert Ja.shape == (4, 5, 5) and Jb.shape == (4, 5, 2)
    assert np.abs(Ja - A).max() < 1e-8 and np.abs(Jb - B).max() < 1e-8
    A, B, f = _linear_system(rng, batch=(2, 3))
    x0, u0 = rng.normal(size=(2, 3, 5)), rng.normal(size=(2, 3, 2))
    Ja, Jb = jacobians(f, x0, u0)
    assert Ja.shape == (2, 3, 5, 5)
    assert np.abs(Ja - A).max() < 1e-8 and np.abs(Jb - B).max() < 1e-8


def test_jacobians_exact_for_a_quadratic():
    """Analytic: central differences have no truncation error on quadratics: d(x_i^2)/dx_i = 2 x_i."""
    x0 = np.array([0.5, -2.0, 3.0])
    Ja, Jb = jacobians(lambda x, u: x * x + u[..., :1] * x, x0, np.array([2.0]))
    np.testing.assert_allclose(Ja, np.diag(2 * x0 + 2.0), rtol=1e-9)
    np.testing.assert_allclose(Jb[:, 0], x0, rtol=1e-9)


# --- the numeric model of the vehicle ----------------------------------------------------

def test_numeric_structure_at_trim(linear_full):
    """Analytic structure of the 12-state A at straight, level trim (no current):
    position and heading do not enter the forces (columns x, y, z, psi of the nu rows are
    exactly zero) and psi_dot = r at phi = theta = 0."""
    A, B = linear_full.A, linear_full.B
    assert A.shape == (2, 12, 12) and B.shape == (2, 12, 3)
    cols = [STATE_NAMES.index(s) for s in ("x", "y", "z", "psi")]
    assert np.all(A[:, :6][:, :, cols] == 0.0)
    ipsi, ir = STATE_NAMES.index("psi"), STATE_NAMES.index("r")
    np.testing.assert_array_equal(A[:, ipsi, ir], 1.0)
    # yaw() is the (v, r, psi; rudder) block of the full model
    yaw = linear_full.yaw()
    np.testing.assert_array_equal(yaw.A, A[:, YAW_IDX][:, :, YAW_IDX])
    np.testing.assert_array_equal(yaw.B, B[:, YAW_IDX][:, :, [0]])


def test_numeric_equals_analytic_when_the_couplings_are_removed(params, paper_speeds):
    """Analytic: eqs. 7-8 drop every coupling between the yaw plane and the other degrees of
    freedom. Removing them from the data (z_G = 0, all products of inertia 0, and the
    added-mass cross terms Y_pdot, K_vdot, N_pdot, K_rdot = 0) makes the yaw block of the
    full numeric model equal to the analytic one. Tolerance 5e-6 absolute: the only residue
    is the O(h) finite-difference error at the |v|v kink of the cross-flow drag, about
    rho/2 C_dy h dx * h_step * sum |x_k|^3 / I_z' = 1.4e-6 1/s in A[r, r]."""
    q = params.replace(cg=(0.0, 0.0, 0.0), products_of_inertia=(0.0, 0.0, 0.0),
                       derivatives={"Ypdot": 0.0, "Kvdot": 0.0, "Npdot": 0.0, "Krdot": 0.0})
    num = numeric(q, trim(q, paper_speeds)).yaw()
    an = analytic_yaw(q, paper_speeds)
    errA, errB = np.abs(num.A - an.A).max(), np.abs(num.B - an.B).max()
    assert errA < 5e-6, f"decoupled numeric vs analytic A: max abs diff {errA:.2e}"
    assert errB < 1e-12, f"decoupled numeric vs analytic b: max abs diff {errB:.2e}"


def _coupling_coefficient(model) -> float:
    """kappa = max |M_io| / sqrt(M_ii M_oo) over i in {v, r}, o in {u, w, p, q}."""
    M = np.asarray(model.M)
    d = np.sqrt(np.diag(M))
    C = np.abs(M) / np.outer(d, d)
    return float(C[np.ix_([1, 5], [0, 2, 3, 4])].max())


def test_numeric_and_analytic_agree_to_the_neglected_couplings(model, yaw_numeric, yaw_analytic):
    """Numeric (full 6-DOF) vs analytic (eqs. 7-8) yaw models with the real data.

    Bound used: every non-zero entry agrees to a relative kappa, the largest normalised
    inertial coupling |M_io| / sqrt(M_ii M_oo) between a yaw-plane degree of freedom (v, r)
    and one the analytic model drops (u, w, p, q); here v-p through z_G, Y_pdot and K_vdot,
    kappa = 0.061. Why: with those couplings zero the two models are equal (test above);
    a coupling enters each yaw entry at first order as kappa times a mass-normalised ratio of
    roll to sway/yaw force derivatives (0.25 for A[v, v], the worst entry: 1.1 %), and the
    mass-matrix Schur-complement correction is O(kappa^2) = 0.4 %. The difference must also
    be non-zero (> 1e-3 somewhere), so the couplings are really in the full model."""
    kappa = _coupling_coefficient(model)
    assert 0.01 < kappa < 0.2, kappa
    nz = yaw_analytic.A != 0
    relA = np.abs(yaw_numeric.A - yaw_analytic.A)[nz] / np.abs(yaw_analytic.A[nz])
    nzb = yaw_analytic.B != 0
    relB = np.abs(yaw_numeric.B - yaw_analytic.B)[nzb] / np.abs(yaw_analytic.B[nzb])
    assert relA.max() < kappa, f"A: max rel diff {relA.max():.3%} > kappa {kappa:.3%}"
    assert relB.max() < kappa, f"b: max rel diff {relB.max():.3%} > kappa {kappa:.3%}"
    assert max(relA.max(), relB.max()) > 1e-3, "the neglected couplings should be visible"
    # structural zeros agree exactly
    np.testing.assert_array_equal(yaw_numeric.A[~nz], 0.0)
    np.testing.assert_array_equal(yaw_numeric.B[~nzb], 0.0)


def test_analytic_scaling_with_speed(params):
    """Analytic (eqs. 7-8): every velocity term carries one factor u0 and the rudder term u0^2,
    so A (v, r rows) scales with u0, b with u0^2, and the kinematic row psi_dot = r is fixed."""
    u0 = np.array([0.5, 1.0, 2.0, 3.0])
    lm = analytic_yaw(params, u0)
    A1, b1 = lm.A[1], lm.B[1]
    for i, s in enumerate(u0):
        np.testing.assert_allclose(lm.A[i, :2], s * A1[:2], rtol=1e-13, err_msg=f"A at {s} m/s")
        np.testing.assert_allclose(lm.B[i, :2], s**2 * b1[:2], rtol=1e-13, err_msg=f"b at {s} m/s")
        np.testing.assert_array_equal(lm.A[i, 2], [0.0, 1.0, 0.0])
        assert lm.B[i, 2, 0] == 0.0
    c = eq8_coefficients(params, 2.0)
    c1 = eq8_coefficients(params, 1.0)
    assert np.isclose(c["Ydr"], 4 * c1["Ydr"]) and np.isclose(c["Yv"], c1["Yv"])


def test_analytic_batched_params(params):
    """Analytic model over a parameter batch equals the loop of single evaluations."""
    vs = [params.replace(water_density=r, derivatives={"Nr": nr})
          for r, nr in ((1000.0, -0.016), (1025.0, -0.02), (990.0, -0.012))]
    batch = analytic_yaw(VehicleParams.stack(vs), [0.75, 1.0, 1.5])
    for i, (v, s) in enumerate(zip(vs, (0.75, 1.0, 1.5), strict=True)):
        one = analytic_yaw(v, s)
        np.testing.assert_allclose(batch.A[i], one.A[0], rtol=1e-13)
        np.testing.assert_allclose(batch.B[i], one.B[0], rtol=1e-13)


def test_numeric_batch_equals_loop(params, model, trim_paper, linear_full):
    """Numeric linearisation: both speeds in one call equal one call per speed; and a
    parameter batch (one vehicle per trim point) equals the loop over vehicles."""
    for i in range(len(trim_paper)):
        one = numeric(params, trim_paper.select([i]), model=model)
        err = np.abs(one.A[0] - linear_full.A[i]).max()
        assert err < 1e-10, f"speed {trim_paper.speed[i]}: batch vs loop A differ by {err:.2e}"
        np.testing.assert_allclose(one.B[0], linear_full.B[i], rtol=1e-10, atol=1e-12)
    vs = [params.replace(water_density=r) for r in (1000.0, 1025.0)]
    pb = VehicleParams.stack(vs)
    tpb = trim(pb, [0.75, 0.75])
    lb = numeric(pb, tpb)
    for j, v in enumerate(vs):
        one = numeric(v, trim(v, 0.75), model=compile_model(v))
        err = np.abs(lb.A[j] - one.A[0]).max()
        assert err < 1e-10, f"vehicle {j}: parameter batch vs loop A differ by {err:.2e}"
    assert abs(lb.A[1, 1, 1] / lb.A[0, 1, 1] - 1) > 1e-3, "rho must change the model"


def test_labelled_state_space(yaw_numeric, linear_full):
    sys = yaw_numeric.to_ss(0)
    assert isinstance(sys, control.StateSpace)
    assert sys.state_labels == ["v", "r", "psi"] and sys.input_labels == ["rudder"]
    np.testing.assert_array_equal(sys.A, yaw_numeric.A[0])
    full = linear_full.to_ss(1)
    assert full.state_labels == list(STATE_NAMES) and len(full.input_labels) == 3
    rec = yaw_numeric.record(1)
    assert rec["speed_mps"] == 1.5 and rec["states"] == ["v", "r", "psi"]
    assert np.array(rec["A"]).shape == (3, 3) and np.array(rec["B"]).shape == (3, 1)
    A_df, B_df = yaw_numeric.frames(0)
    assert list(A_df.index) == ["v", "r", "psi"] and list(B_df.columns) == ["rudder"]


@pytest.mark.parametrize("speed", [0.75, 1.5])
def test_numeric_model_is_stable_in_yaw_rate(yaw_numeric, speed):
    """Regression/physics: the (v, r) block of the open-loop yaw model is stable at both
    paper speeds and psi is a pure integrator (one eigenvalue exactly 0)."""
    i = [0.75, 1.5].index(speed)
    ev = np.linalg.eigvals(yaw_numeric.A[i])
    assert np.sum(np.abs(ev) < 1e-12) == 1
    assert np.all(ev[np.abs(ev) >= 1e-12].real < 0), ev
