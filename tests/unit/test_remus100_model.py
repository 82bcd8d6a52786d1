"""REMUS 100 model (auvcli.vehicle.remus100) against its published equations and against physics.

Expected values are labelled *published* (equation or figure, with the tolerance) or *analytic*
(derivation). The second computation is tests/unit/_remus100_reference.py (matrix form, written
from the MSS/Fossen formulas, reading the vehicle file itself).
"""

from __future__ import annotations

import math

import _remus100_reference as ref  # tests/unit is on sys.path (pytest rootdir-relative import)
import numpy as np
import pytest

from auvcli.config.remus_file import load_remus100
from auvcli.vehicle.remus100 import compile_model, kinetic_energy

RPM = math.pi / 30.0


@pytest.fixture(scope="module")
def params():
    return load_remus100(ref.FILE)


@pytest.fixture(scope="module")
def model(params):
    return compile_model(params)


@pytest.fixture(scope="module")
def reference():
    return ref.Reference(ref.data())


def _mss(u: np.ndarray) -> np.ndarray:
    """auvcli's inputs in remus100.m's convention: the documented map delta_r,MSS = -delta_r (models.py input_map)."""
    return np.asarray(u, float) * np.array([-1.0, 1.0, 1.0])


def _random_states(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    x = np.zeros((n, 12))
    x[:, 0] = rng.uniform(-0.5, 2.5, n)                    # u, astern included (braking branch)
    x[:, 1:3] = rng.normal(0.0, 0.3, (n, 2))
    x[:, 3:6] = rng.normal(0.0, 0.3, (n, 3))
    x[:, 6:9] = rng.normal(0.0, 10.0, (n, 3))
    x[:, 9:11] = rng.uniform(-0.6, 0.6, (n, 2))
    x[:, 11] = rng.uniform(-math.pi, math.pi, n)
    u = np.c_[rng.uniform(-0.35, 0.35, (n, 2)), rng.uniform(-600, 1525, n) * RPM]
    cur = rng.normal(0.0, 0.4, (n, 3))
    return x, u, cur


def test_mass_matrix_symmetric_positive_definite(model):
    # analytic: M = M^T > 0 for a rigid body in an ideal fluid (Fossen 2021, sec. 6.3, Property 6.1)
    M = model.M
    assert np.array_equal(M, M.T)
    assert np.linalg.eigvalsh(M).min() > 0.1  # the least, the roll inertia 0.165 kg m^2 less coupling
    np.testing.assert_allclose(model.M_inv @ M, np.eye(6), atol=1e-12)


def test_mass_is_published_31_9_kg(model, reference):
    # published: "the mass of the vehicle is 31.9 kg" (remus100.m header), within 0.1 kg
    assert model.M_RB[0, 0] == pytest.approx(31.9, abs=0.1)
    # analytic: the second computation's spheroid.m / imlay61.m matrices, to round-off
    np.testing.assert_allclose(model.M_RB, reference.MRB, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(model.M_A, reference.MA, rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("with_current", [False, True])
def test_xdot_matches_second_computation(model, reference, with_current):
    # analytic: the same published equations computed twice (terms vs matrices), to round-off
    x, u, cur = _random_states(40, seed=7)
    got = model.derivative(x, u, cur if with_current else None)
    for i in range(len(x)):
        want = reference.xdot(x[i], _mss(u[i]), cur[i] if with_current else (0.0, 0.0, 0.0))
        np.testing.assert_allclose(got[i], want, rtol=1e-10, atol=1e-10 * (1 + np.abs(want).max()))


@pytest.mark.parametrize("flags", [dict(damping=False), dict(hydrostatics=False), dict(controls=False)])
def test_force_groups_off_match_second_computation(params, reference, flags):
    # analytic: each switched-off group removes exactly its term
    model = compile_model(params, **flags)
    x, u, cur = _random_states(10, seed=3)
    got = model.derivative(x, u, cur)
    for i in range(len(x)):
        want = reference.xdot(x[i], _mss(u[i]), cur[i], **flags)
        np.testing.assert_allclose(got[i], want, rtol=1e-10, atol=1e-10 * (1 + np.abs(want).max()))


def test_current_is_relative_velocity(model):
    # analytic: a vehicle drifting with a constant current (nu_r = 0, no rotation) feels no force
    # and keeps drifting: nu_dot = 0 and the position rate is the current
    cur = np.array([0.3, -0.2, 0.05])
    x = np.zeros(12)
    x[9:12] = [0.0, 0.0, 0.7]
    c, s = math.cos(0.7), math.sin(0.7)
    x[:3] = [c * cur[0] + s * cur[1], -s * cur[0] + c * cur[1], cur[2]]   # R_z(psi)^T v_c
    xd = compile_model(model.params, hydrostatics=False).derivative(x, [0.0, 0.0, 0.0], cur)
    np.testing.assert_allclose(xd[:6], 0.0, atol=1e-15)
    np.testing.assert_allclose(xd[6:9], cur, atol=1e-15)


def _rk4(f, x, dt, n):
    out = [x]
    for _ in range(n):
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(x)
    return np.array(out)


X0 = np.array([1.5, 0.2, -0.1, 0.3, 0.2, -0.15, 0.0, 0.0, 5.0, 0.1, -0.05, 0.3])


def test_energy_conserved_unforced_undamped(params):
    # analytic: with D, lift/drag, cross-flow, g and tau off, M nu_dot = -C(nu) nu with C skew
    # (C_RB of spheroid.m, C_A = m2c with symmetric pairs zeroed), so 1/2 nu^T M nu is constant;
    # RK4 at dt = 0.01 s over 30 s keeps it to 1e-8 relative (its truncation error, ~dt^4)
    model = compile_model(params, damping=False, hydrostatics=False, controls=False)
    xs = _rk4(lambda x: model.derivative(x, [0.0, 0.0, 0.0]), X0, 0.01, 3000)
    E = kinetic_energy(model, xs)
    assert np.ptp(E) / E[0] < 1e-8
    assert np.ptp(xs[:, 3]) > 0.1  # the motion is not trivial: roll rate changes


def test_energy_with_restoring_conserved(params):
    # analytic: with g(eta) on (W = B, r_B = 0) the potential W z_G (1 - cos phi cos theta) joins
    # the kinetic energy; the sum is constant. RK4 at dt = 0.01 s over 30 s: 5e-8 relative (measured
    # 1.4e-8; 4.3e-7 at dt = 0.02 s and 5.5e-10 at 0.005 s, the ~dt^4 of its truncation error)
    model = compile_model(params, damping=False, controls=False)
    xs = _rk4(lambda x: model.derivative(x, [0.0, 0.0, 0.0]), X0, 0.01, 3000)
    W, zg = model.M_RB[0, 0] * params.gravity, params.cg[2]
    E = kinetic_energy(model, xs) + W * zg * (1.0 - np.cos(xs[:, 9]) * np.cos(xs[:, 10]))
    assert np.ptp(E) / E[0] < 5e-8
    assert np.ptp(W * zg * np.cos(xs[:, 9])) > 1e-3  # potential energy is exchanged


def test_damping_dissipates(params):
    # analytic: D > 0, drag opposes U_r, lift is normal to it, cross-flow opposes the local flow:
    # the power nu^T tau of the damping group is <= 0 at every state (no current)
    model = compile_model(params, hydrostatics=False, controls=False)
    x, u, _ = _random_states(200, seed=11)
    tau = model.generalized_forces(x, u)
    coriolis = compile_model(params, damping=False, hydrostatics=False, controls=False).generalized_forces(x, u)
    power = np.einsum("ij,ij->i", x[:, :6], tau - coriolis)
    assert power.max() <= 1e-12 and power.min() < -1e-3


def test_batch_of_parameters(params):
    # analytic: a parameter batch evaluates each vehicle as if alone
    batch = params.replace(cg=(0.0, 0.0, np.array([0.02, 0.03, 0.05])),
                           crossflow_drag_coefficient=np.array([0.8, 1.0, 1.2]))
    mb = compile_model(batch)
    assert mb.batch_shape == (3,) and mb.M.shape == (3, 6, 6)
    x, u, cur = _random_states(3, seed=5)
    got = mb.derivative(x, u, cur)
    for i in range(3):
        one = compile_model(params.replace(cg=(0.0, 0.0, float(batch.cg[2][i])),
                                           crossflow_drag_coefficient=float(batch.crossflow_drag_coefficient[i])))
        np.testing.assert_allclose(got[i], one.derivative(x[i], u[i], cur[i]), rtol=1e-14, atol=1e-14)


def test_numba_equals_numpy(model, params):
    # analytic: the same term functions on two executors; equal to 1e-12 (relative to the largest term)
    pytest.importorskip("numba")
    from auvcli.vehicle.dynamics_numba import CompiledDerivative

    x, u, cur = _random_states(64, seed=13)
    for m in (model, compile_model(params.replace(cg=(0.0, 0.0, np.linspace(0.01, 0.05, 64))))):
        k = CompiledDerivative(m)
        for uu, cc in ((u, cur), (u[0], None), (u, cur[0])):
            want = m.derivative(x, uu, cc)
            got = k(x, uu, cc)
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.abs(want).max())


def test_numba_row_addressing_as_nps_kernel(params):
    # analytic: its derivative_rows reads/writes the rows the NPS AUV II's would (offsets, strides,
    # 5-column inputs with the bow planes ignored): one row template for every model
    pytest.importorskip("numba")
    from auvcli.vehicle import models

    m = compile_model(params.replace(cg=(0.0, 0.0, np.linspace(0.01, 0.05, 8))))
    entry = models.for_model(m)
    C, XS, Minv, MA = entry.pack(m)
    x, u, cur = _random_states(8, seed=17)
    X = np.zeros((20, 12))
    X[4:12] = x
    U5 = np.zeros((16, 5))
    U5[8:16, :3] = u
    U5[8:16, 3:] = 0.3
    CW = np.zeros((12, 3))
    CW[3:11] = cur
    out = np.full((30, 12), np.nan)
    entry.rows().derivative_rows(X, (4, 1), U5, (8, 1, 5), CW, (3, 1), (C, 2, 1, XS, XS.shape[1], Minv, MA),
                              (True, True, True, True), out, 10, 6)
    # vehicle r (0..5) uses coefficient row 2 + r
    sub = compile_model(params.replace(cg=(0.0, 0.0, np.linspace(0.01, 0.05, 8)[2:8])))
    want = sub.derivative(x[:6], u[:6], cur[:6])
    np.testing.assert_allclose(out[10:16], want, rtol=0, atol=1e-12 * np.abs(want).max())
    assert np.isnan(out[:10]).all() and np.isnan(out[16:]).all()


def test_water_density_scales_added_mass_only(params, model):
    # analytic: the rigid-body mass comes from the hull's own density; M_A (rho V k) scales with rho
    m2 = compile_model(params.replace(water_density=1000.0))
    np.testing.assert_array_equal(m2.M_RB, model.M_RB)
    np.testing.assert_allclose(m2.M_A, model.M_A * 1000.0 / 1026.0, rtol=1e-14)


def test_states_broadcast_over_parameter_batch(params):
    # analytic: states (..., *P, 12) against parameters P give each vehicle its own result
    mb = compile_model(params.replace(cg=(0.0, 0.0, np.array([0.02, 0.04]))))
    x, u, cur = _random_states(6, seed=19)
    got = mb.derivative(x.reshape(3, 2, 12), u.reshape(3, 2, 3), cur.reshape(3, 2, 3))
    assert got.shape == (3, 2, 12)
    for j in range(2):
        one = compile_model(params.replace(cg=(0.0, 0.0, [0.02, 0.04][j])))
        np.testing.assert_allclose(got[:, j], one.derivative(x.reshape(3, 2, 12)[:, j], u.reshape(3, 2, 3)[:, j],
                                                             cur.reshape(3, 2, 3)[:, j]), rtol=1e-14, atol=1e-14)


def test_off_centre_heavy_vehicle_matches_second_computation(params):
    # analytic: with r_G and r_B off the z axis and W != B every term of g(eta) and of C_RB(nu_2) is
    # non-zero (the shipped vehicle zeroes most of them); the two computations still agree to round-off
    cg, cb, ratio = (0.012, -0.006, 0.025), (0.004, 0.003, 0.001), 0.97
    model = compile_model(params.replace(cg=cg, cb=cb, buoyancy_ratio=ratio))
    d = ref.data()
    d["hull"].update(cg_m=list(cg), cb_m=list(cb), buoyancy_ratio=ratio)
    other = ref.Reference(d)
    x, u, cur = _random_states(20, seed=23)
    got = model.derivative(x, u, cur)
    for i in range(len(x)):
        want = other.xdot(x[i], _mss(u[i]), cur[i])
        np.testing.assert_allclose(got[i], want, rtol=1e-10, atol=1e-10 * (1 + np.abs(want).max()))
