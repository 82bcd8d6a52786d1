"""The 6-DOF model: invariants (symmetry, energy, batching, currents) and singular-point guards."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from auvcli.vehicle.dynamics import INPUT_NAMES, STATE_NAMES, compile_model, kinetic_energy, mass_matrices
from auvcli.vehicle.kinematics import rotation_matrix
from auvcli.vehicle.params import VehicleParams

IX = {n: i for i, n in enumerate(STATE_NAMES)}

#: Port-starboard mirror: these states / inputs change sign (v, p, r, y, phi, psi; rudder).
MIRROR_X = np.ones(12)
MIRROR_X[[IX[n] for n in ("v", "p", "r", "y", "phi", "psi")]] = -1.0
MIRROR_U = np.array([-1.0, 1.0, 1.0])


def _random_states(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Moderate random manoeuvring states and inputs (forward speed 0.3-2 m/s)."""
    x = rng.normal(scale=0.3, size=(n, 12))
    x[:, 0] = rng.uniform(0.3, 2.0, n)
    x[:, 9:12] = rng.uniform(-0.6, 0.6, (n, 3))
    u = np.column_stack([rng.uniform(-0.3, 0.3, n), rng.uniform(-0.3, 0.3, n),
                         rng.uniform(0.0, 150.0, n)])
    return x, u


def test_names_and_shapes(model):
    assert STATE_NAMES == ("u", "v", "w", "p", "q", "r", "x", "y", "z", "phi", "theta", "psi")
    assert len(INPUT_NAMES) == 3
    x, u = _random_states(np.random.default_rng(0), 6)
    assert model.derivative(x, u).shape == (6, 12)
    assert model.derivative(x.reshape(2, 3, 12), u.reshape(2, 3, 3)).shape == (2, 3, 12)
    assert model.derivative(x[0], u[0]).shape == (12,)
    # optional bow planes (5 inputs) with zero deflection change nothing
    u5 = np.concatenate([u, np.zeros((6, 2))], -1)
    np.testing.assert_array_equal(model.derivative(x, u5), model.derivative(x, u))


def test_mass_matrix_symmetric_positive_definite(model):
    """Analytic: M = M_RB + M_A of a physical vehicle is symmetric positive definite."""
    M = model.M
    assert np.abs(M - M.T).max() < 1e-9 * np.abs(M).max(), "M must be symmetric"
    assert np.linalg.eigvalsh(M).min() > 0
    np.testing.assert_allclose(model.M_inv @ M, np.eye(6), atol=1e-12)


def test_mass_matrices_are_the_rigid_body_and_added_mass_the_model_uses(params):
    """Analytic: M_RB (Fossen 2021, eq. 3.44) has m on its translational diagonal and the inertia tensor
    below; M_A's surge term is -rho/2 L^3 X_udot (the r3 scaling); without hydrodynamics M_A = 0; and
    M_RB + M_A is the compiled model's M (the vehicle file's mass check and the model build the same M)."""
    MRB, MA = mass_matrices(params)
    np.testing.assert_array_equal(np.diag(MRB)[:3], [params.mass] * 3)
    np.testing.assert_array_equal(np.diag(MRB)[3:], params.inertia)
    assert MA[0, 0] == -0.5 * params.water_density * params.length**3 * params.derivatives["Xudot"]
    assert not mass_matrices(params, hydrodynamics=False)[1].any()
    m = compile_model(params)
    np.testing.assert_array_equal(MRB + MA, m.M)
    np.testing.assert_array_equal(MA, m.M_A)


def test_kinematics_position_rate_is_rotated_body_velocity(model):
    """Analytic: [x y z]_dot = R_zyx(phi, theta, psi) [u v w] (Fossen 2021, eq. 2.18)."""
    x, u = _random_states(np.random.default_rng(3), 20)
    xd = model.derivative(x, u)
    R = rotation_matrix(x[:, 9], x[:, 10], x[:, 11])
    np.testing.assert_allclose(xd[:, 6:9], np.einsum("nij,nj->ni", R, x[:, :3]), atol=1e-14)
    # heading 90 deg, surge 1 m/s -> moving east at 1 m/s
    s = np.zeros(12)
    s[0], s[IX["psi"]] = 1.0, math.pi / 2
    d = model.derivative(s, np.array([0.0, 0.0, 1.0 / 0.012]))
    assert abs(d[IX["x"]]) < 1e-15 and abs(d[IX["y"]] - 1.0) < 1e-15, d[6:9]


def test_kinematic_rows_match_rotation_and_euler_rate_map_at_random_states(model):
    """Analytic: the model's six kinematic rows at random states against R and T built independently here.

    [x y z]_dot = R(phi, theta, psi) [u v w] with R = Rz(psi) Ry(theta) Rx(phi) from the elementary
    rotations (not the package's closed form); [phi theta psi]_dot = T [p q r] with T = J^-1, J
    from the defining identity R^T dR/dTheta_k = [J e_k]x by central differences (accurate to
    ~1e-9; tolerance 1e-7). A flipped sign in any kinematic row of the model fails this test.
    """
    from auvcli.paper.evidence import euler_rate_from_rotation, rotation_zyx

    x, u = _random_states(np.random.default_rng(12), 25)
    xd = model.derivative(x, u)
    for k in range(len(x)):
        phi, th, psi = x[k, 9:12]
        R = rotation_zyx(phi, th, psi)
        T = euler_rate_from_rotation(phi, th, psi)
        np.testing.assert_allclose(xd[k, 6:9], R @ x[k, :3], atol=1e-12,
                                   err_msg=f"position rows at state {k}: {x[k].tolist()}")
        np.testing.assert_allclose(xd[k, 9:12], T @ x[k, 3:6], atol=1e-7,
                                   err_msg=f"Euler-angle rows at state {k}: {x[k].tolist()}")
    # the random states exercise every term (non-trivial angles and rates), so the check is not vacuous
    assert np.abs(x[:, 9:11]).max() > 0.3 and np.abs(x[:, 3:6]).min() < np.abs(x[:, 3:6]).max()


def test_neutral_vehicle_at_rest_stays_at_rest(model):
    """Analytic: W = B, level attitude, zero velocity and inputs -> no acceleration."""
    d = model.derivative(np.zeros(12), np.zeros(3))
    assert np.abs(d).max() < 1e-14, d


def test_batch_equals_loop_states_and_params(params):
    """A parameter batch (B vehicles) x a state batch (S, B) equals the loop of single calls."""
    rng = np.random.default_rng(7)
    vehicles = [params.replace(water_density=rho, derivatives={"Yv": yv, "Nr": nr},
                               cg=(0.0, 0.0, zg))
                for rho, yv, nr, zg in ((1000.0, -0.1, -0.016, 0.061), (1025.0, -0.12, -0.014, 0.05),
                                        (980.0, -0.09, -0.018, 0.07))]
    batch = VehicleParams.stack(vehicles)
    mb = compile_model(batch)
    S, B = 4, len(vehicles)
    x, u = _random_states(rng, S * B)
    x, u = x.reshape(S, B, 12), u.reshape(S, B, 3)
    cur = rng.normal(scale=0.2, size=(S, B, 3))
    got = mb.derivative(x, u, current_ned=cur)
    assert got.shape == (S, B, 12)
    for j, v in enumerate(vehicles):
        mj = compile_model(v)
        for i in range(S):
            want = mj.derivative(x[i, j], u[i, j], current_ned=cur[i, j])
            err = np.abs(got[i, j] - want).max() / np.abs(want).max()
            assert err < 1e-13, f"batch vs loop, state {i}, vehicle {j}: rel err {err:.2e}"


def test_mirror_symmetry_without_xy_yz_products_of_inertia(params):
    """Analytic: with I_xy = I_yz = 0 (and y_G = y_B = 0) the hull is port-starboard symmetric,
    so f(P x, P_u u) = P f(x, u) with v, p, r, y, phi, psi and the rudder negated."""
    assert params.cg[1] == 0.0 and params.cb[1] == 0.0, "test assumes y_G = y_B = 0"
    m = compile_model(params.without_products_of_inertia(("xy", "yz")))
    x, u = _random_states(np.random.default_rng(11), 64)
    f = m.derivative(x, u)
    g = m.derivative(x * MIRROR_X, u * MIRROR_U)
    err = np.abs(g - MIRROR_X * f).max() / np.abs(f).max()
    assert err < 1e-14, f"mirror symmetry broken without I_xy, I_yz: rel err {err:.2e}"
    # with an ocean current, its east component mirrors too
    c = np.random.default_rng(12).normal(scale=0.3, size=(64, 3))
    cm = c * np.array([1.0, -1.0, 1.0])
    f = m.derivative(x, u, current_ned=c)
    g = m.derivative(x * MIRROR_X, u * MIRROR_U, current_ned=cm)
    err = np.abs(g - MIRROR_X * f).max() / np.abs(f).max()
    assert err < 1e-14, f"mirror symmetry with current: rel err {err:.2e}"


def test_mirror_symmetry_slightly_broken_by_the_data(model):
    """The data's I_xy = I_yz = -13.58 kg m^2 break the symmetry, but only slightly
    (regression: ~1e-3 of the largest derivative on these states; bounded by 1e-2)."""
    x, u = _random_states(np.random.default_rng(11), 64)
    f = model.derivative(x, u)
    g = model.derivative(x * MIRROR_X, u * MIRROR_U)
    err = np.abs(g - MIRROR_X * f).max() / np.abs(f).max()
    assert 1e-6 < err < 1e-2, f"asymmetry from I_xy, I_yz: rel {err:.2e} (expected small, non-zero)"


def test_rigid_body_kinetic_energy_conserved(params):
    """Analytic: with hydrodynamics, hydrostatics and controls off, C_RB is skew-symmetric and
    the rigid-body kinetic energy 1/2 nu^T M_RB nu is a constant of motion (torque-free
    tumbling). DOP853 at rtol = atol = 1e-12 over 30 s."""
    m0 = compile_model(params, hydrodynamics=False, hydrostatics=False, controls=False)
    x0 = np.zeros(12)
    x0[:6] = [0.5, -0.3, 0.2, 0.4, -0.7, 0.9]          # tumbling about all three axes
    sol = solve_ivp(lambda t, y: m0.derivative(y, np.zeros(3)), (0.0, 30.0), x0,
                    method="DOP853", rtol=1e-12, atol=1e-12, t_eval=np.linspace(0, 30, 121))
    assert sol.success, sol.message
    E = kinetic_energy(m0, sol.y.T)
    drift = np.abs(E - E[0]).max() / E[0]
    assert drift < 1e-9, f"rigid-body kinetic energy drift {drift:.2e}"
    # the motion is a genuine tumble (the rates change a lot), so the test is not vacuous
    assert np.ptp(sol.y[IX["q"]]) > 0.5 and np.ptp(sol.y[IX["r"]]) > 0.5
    # and with hydrodynamics on, the same motion loses energy (damping): the check can fail
    m1 = compile_model(params, hydrostatics=False, controls=False)
    sol1 = solve_ivp(lambda t, y: m1.derivative(y, np.zeros(3)), (0.0, 10.0), x0,
                     method="DOP853", rtol=1e-9, atol=1e-9)
    E1 = kinetic_energy(m1, sol1.y[:, [0, -1]].T, rigid_only=False)
    assert E1[-1] < 0.9 * E1[0], f"damped energy {E1[-1]:.3g} vs initial {E1[0]:.3g}"


# --- singular-point guards --------------------------------------------------------------

def test_zero_surge_speed_is_finite_and_continuous(model):
    """u -> 0 in the propeller term: finite at u = 0 (with and without propeller), and the
    derivative is continuous there (u = 1e-9 vs 0 differ by O(1e-9 * scale))."""
    x = np.zeros((3, 12))
    x[:, 0] = [0.0, 1e-9, -1e-9]
    for n in (0.0, 62.5, 157.0):
        uin = np.tile([0.1, -0.1, n], (3, 1))
        d = model.derivative(x, uin)
        assert np.all(np.isfinite(d)), f"non-finite at u -> 0, n = {n}: {d}"
        jump = np.abs(d[1] - d[0]).max()
        assert jump < 1e-6, f"jump {jump:.2e} between u = 1e-9 and u = 0 at n = {n}"


def test_zero_crossflow_is_finite(model):
    """Zero cross-flow: v = w = q = r = 0 everywhere, and a local zero at one strip station
    (v + x_k r = 0 exactly). Both finite; the drag force vanishes at the uniform zero."""
    xs = np.asarray(model.XS)
    x = np.zeros((2, 12))
    x[:, 0] = 1.0
    x[1, IX["r"]] = 0.2
    x[1, IX["v"]] = -xs[3] * 0.2                  # station 3 sees no cross-flow
    d = model.derivative(x, np.array([0.0, 0.0, 1.0 / 0.012]))
    assert np.all(np.isfinite(d)), d
    # uniform zero cross-flow at trim thrust: straight flight, no acceleration
    assert np.abs(d[0, :6]).max() < 1e-12, d[0, :6]
    # derivative of the drag w.r.t. v at zero cross-flow is finite (|v| v is C^1)
    h = 1e-7
    xp, xm = x[0].copy(), x[0].copy()
    xp[1], xm[1] = h, -h
    slope = (model.derivative(xp, np.zeros(3)) - model.derivative(xm, np.zeros(3))) / (2 * h)
    assert np.all(np.isfinite(slope))


@pytest.mark.parametrize("theta", [math.pi / 2, -math.pi / 2, math.pi / 2 - 1e-13, math.pi / 2 + 1e-13])
def test_pitch_near_ninety_degrees_is_finite(model, theta):
    """theta -> +-90 deg: the Euler-rate matrix is singular; cos(theta) is clipped, so the
    derivative stays finite (the angles are meaningless there, the forces are not)."""
    x = np.zeros(12)
    x[0], x[IX["q"]], x[IX["r"]], x[IX["theta"]] = 1.0, 0.1, 0.1, theta
    d = model.derivative(x, np.array([0.05, 0.05, 80.0]))
    assert np.all(np.isfinite(d)), d
    # the body-frame accelerations do not depend on the clipping
    x2 = x.copy()
    x2[IX["theta"]] = math.copysign(math.pi / 2 - 1e-6, theta)
    d2 = model.derivative(x2, np.array([0.05, 0.05, 80.0]))
    assert np.abs(d[:6] - d2[:6]).max() < 1e-4 * max(1.0, np.abs(d2[:6]).max())


# --- ocean current ----------------------------------------------------------------------

def test_drifting_with_the_current_feels_no_hydrodynamic_force(params):
    """Analytic: a vehicle moving with a uniform, irrotational current (nu_r = 0, omega = 0)
    feels no hydrodynamic, fin or cross-flow force; only rigid-body and hydrostatic terms
    remain, and those do not depend on the current. Checked on generalized_forces."""
    rng = np.random.default_rng(5)
    n = 16
    cur = rng.normal(scale=0.4, size=(n, 3))
    att = rng.uniform(-0.5, 0.5, (n, 3))
    R = rotation_matrix(att[:, 0], att[:, 1], att[:, 2])
    x = np.zeros((n, 12))
    x[:, :3] = np.einsum("nji,nj->ni", R, cur)       # body velocity = R^T v_c
    x[:, 9:12] = att
    u = np.column_stack([rng.uniform(-0.3, 0.3, n), rng.uniform(-0.3, 0.3, n), np.zeros(n)])
    full = compile_model(params)
    dry = compile_model(params, hydrodynamics=False)
    tau_full = full.generalized_forces(x, u, current_ned=cur)
    tau_dry = dry.generalized_forces(x, u, current_ned=cur)
    scale = np.abs(full.generalized_forces(x, u)).max()  # same motion in still water
    err = np.abs(tau_full - tau_dry).max()
    assert err < 1e-12 * scale, f"hydrodynamic force while drifting: {err:.2e} N (still-water scale {scale:.2e})"
    assert scale > 10.0, "in still water the same motion must feel a force (test is not vacuous)"
    # and with the body frame motion, the whole derivative equals the no-current one at rest
    d = full.derivative(x, u, current_ned=cur)
    d_rest = full.derivative(np.concatenate([np.zeros((n, 3)), x[:, 3:]], -1), u)
    np.testing.assert_allclose(d[:, :6], d_rest[:, :6], atol=1e-12)
    np.testing.assert_allclose(d[:, 6:9], cur, atol=1e-14)  # it drifts with the current


def test_velocity_damping_diagonal_is_negative_at_trim(params, model, trim_paper):
    """Analytic: at trim each body velocity perturbed alone decays (hull damping), so the diagonal
    d(nu_i)_dot/d(nu_i) of the 12-state linearisation is < 0 for u, v, w, p, q, r at both paper speeds.
    A sign error in any of the six dynamic rows of x_dot flips its diagonal entry."""
    from auvcli.linearize import numeric

    A = numeric(params, trim_paper, model=model).A
    diag = np.diagonal(A[:, :6, :6], axis1=-2, axis2=-1)
    assert np.all(diag < 0), f"velocity damping diagonal at trim: {diag.tolist()}"


def test_velocity_rows_regression_at_a_manoeuvring_state(model):
    """Regression (pinned at the state below, NPS AUV II at rho = 1000): nu_dot with every rate, angle and
    fin nonzero, so each hydrodynamic derivative group contributes; rtol 1e-9 (round-off only)."""
    x = np.array([1.2, 0.15, -0.08, 0.05, -0.04, 0.09, 0.0, 0.0, 5.0, 0.1, -0.05, 0.3])
    u = np.array([0.08, -0.05, 110.0])
    pinned = np.array([0.01386167184178589, -0.07778428617577482, 0.02656843550705697,
                       -0.1347953390528668, 0.02277498167310161, -0.04149945210631926])
    np.testing.assert_allclose(model.derivative(x, u)[:6], pinned, rtol=1e-9, atol=0)
