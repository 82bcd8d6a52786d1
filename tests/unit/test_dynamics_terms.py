"""The 6-DOF derivative's force groups against their own equations, on both executors of the one source.

:mod:`auvcli.vehicle.dynamics_terms` is run as plain NumPy on arrays by ``Model.derivative`` (what the
NumPy loop, the trim and the linearisation call: ``numpy-loop``) and inlined in numba on scalars by
``derivative_rows`` (what the compiled loop flies, here through ``CompiledDerivative``:
``compiled-loop``). The two share the source, so an equality test between them cannot see an error in
an equation; each test below computes the expected value independently (*analytic*: a derivation
written here, from the parameters, not from the package's coefficients or matrices) and checks each
executor against it, so a wrong term fails on both.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from auvcli.paper.evidence import rotation_zyx
from auvcli.vehicle.dynamics import compile_model, kinetic_energy
from auvcli.vehicle.plant import numba_available

PATHS = ("numpy-loop", "compiled-loop")


def _executor(path: str):
    """dx/dt (N, 12) of ``model`` at states (N, 12), inputs (N, 3), currents (N, 3) or None."""
    if path == "numpy-loop":
        return lambda model, x, u, cur=None: model.derivative(x, u, cur)
    if not numba_available():
        pytest.skip("numba not installed")
    from auvcli.vehicle.dynamics_numba import CompiledDerivative

    return lambda model, x, u, cur=None: CompiledDerivative(model)(x, u, cur)


def _skew(a: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def _inertia(params) -> np.ndarray:
    """The rotational block of M_RB from the data: I with -I_xy, -I_yz, -I_xz off the diagonal."""
    Ix, Iy, Iz = params.inertia
    Ixy, Iyz, Ixz = params.products_of_inertia
    return np.array([[Ix, -Ixy, -Ixz], [-Ixy, Iy, -Iyz], [-Ixz, -Iyz, Iz]])


def _offset_params(params):
    """The vehicle with W != B and r_G, r_B off every axis, so every hydrostatic term is non-zero."""
    return params.replace(weight=53400.0, buoyancy=53150.0, cg=(0.021, -0.013, 0.061), cb=(-0.011, 0.007, -0.018))


def _states(rng, n: int) -> tuple[np.ndarray, np.ndarray]:
    x = rng.normal(scale=0.3, size=(n, 12))
    x[:, 0] = rng.uniform(0.3, 2.0, n)
    x[:, 9:12] = rng.uniform(-0.8, 0.8, (n, 3))
    u = np.column_stack([rng.uniform(-0.3, 0.3, n), rng.uniform(-0.3, 0.3, n), rng.uniform(0.0, 150.0, n)])
    return x, u


@pytest.mark.parametrize("path", PATHS)
def test_rigid_body_is_minus_C_RB_nu_of_fossen_3_63(params, path):
    """Analytic: with hydrodynamics, hydrostatics and controls off, M_RB nu_dot = -C_RB(nu) nu, C_RB in the
    velocity-independent form of Fossen (2021, eq. 3.63), built here from m, r_G and the inertia:
    C_RB = [[m S(nu2), -m S(nu2) S(r_G)], [m S(r_G) S(nu2), -S(I nu2)]] (I the rotational block of M_RB)
    and M_RB = [[m I3, -m S(r_G)], [m S(r_G), I]] (eq. 3.44). Tolerance 1e-12 of the largest term (round-off)."""
    p = params.replace(cg=(0.021, -0.013, 0.061))  # r_G off every axis: each coupling term counts
    model = compile_model(p, hydrodynamics=False, hydrostatics=False, controls=False)
    m, rg, inertia = float(p.mass), np.asarray(p.cg, float), _inertia(p)
    S_rg = _skew(rg)
    M_RB = np.block([[m * np.eye(3), -m * S_rg], [m * S_rg, inertia]])
    x, u = _states(np.random.default_rng(21), 24)
    f = _executor(path)(model, x, u)
    worst, scale = 0.0, 0.0
    for k in range(len(x)):
        nu = x[k, :6]
        S_w = _skew(nu[3:])
        C_RB = np.block([[m * S_w, -m * S_w @ S_rg], [m * S_rg @ S_w, -_skew(inertia @ nu[3:])]])
        want = -C_RB @ nu
        worst = max(worst, float(np.abs(M_RB @ f[k, :6] - want).max()))
        scale = max(scale, float(np.abs(want).max()))
    assert scale > 1.0, "the states must produce Coriolis/centripetal forces (test is not vacuous)"
    assert worst < 1e-12 * scale, f"{path}: M_RB nu_dot vs -C_RB(nu) nu: max error {worst:.3g} (scale {scale:.3g})"


@pytest.mark.parametrize("path", PATHS)
def test_hydrostatics_is_minus_g_eta_of_weight_and_buoyancy(params, path):
    """Analytic: at rest with only hydrostatics on, M nu_dot = -g(eta), g(eta) = -[f_G + f_B; r_G x f_G + r_B x f_B]
    with the weight f_G = R^T [0 0 W] and the buoyancy f_B = -R^T [0 0 B] in the body frame (Fossen 2021,
    eq. 4.6; R from the elementary rotations). W != B and r_G, r_B off every axis; tolerance 1e-12 of W."""
    p = _offset_params(params)
    model = compile_model(p, hydrodynamics=False, controls=False)
    rng = np.random.default_rng(22)
    n = 20
    x = np.zeros((n, 12))
    x[:, 6:9] = rng.normal(size=(n, 3))
    x[:, 9:12] = rng.uniform(-1.2, 1.2, (n, 3))
    u = np.column_stack([rng.uniform(-0.3, 0.3, n), rng.uniform(-0.3, 0.3, n), rng.uniform(0.0, 150.0, n)])
    f = _executor(path)(model, x, u)
    W, B = float(p.weight), float(p.buoyancy)
    rg, rb = np.asarray(p.cg, float), np.asarray(p.cb, float)
    worst = 0.0
    for k in range(n):
        R = rotation_zyx(*x[k, 9:12])
        fg = R.T @ np.array([0.0, 0.0, W])
        fb = -R.T @ np.array([0.0, 0.0, B])
        g = -np.concatenate([fg + fb, np.cross(rg, fg) + np.cross(rb, fb)])
        worst = max(worst, float(np.abs(model.M @ f[k, :6] + g).max()))
    assert worst < 1e-12 * W, f"{path}: M nu_dot vs -g(eta): max error {worst:.3g} N"


def _crossflow_expected(p, nu: np.ndarray, stations: int) -> np.ndarray:
    """The strip sums of the reference page (stations x_k on [-L/2, L/2], dx = L / (stations - 1)),
    written out here: (X, Y, Z, K, M, N) of the cross-flow drag."""
    L, rho = float(p.length), float(p.water_density)
    v, w, q, r = nu[1], nu[2], nu[4], nu[5]
    dx = L / (stations - 1)
    tau = np.zeros(6)
    for k in range(stations):
        xk = -L / 2 + k * dx
        vx, wx = v + xk * r, w - xk * q
        ucf = math.hypot(vx, wx)
        D = float(p.crossflow_drag_y) * float(p.section_height) * vx**2 + float(p.crossflow_drag_z) * float(
            p.section_width) * wx**2
        tau[1] -= rho / 2 * D * vx / ucf * dx
        tau[2] -= rho / 2 * D * wx / ucf * dx
        tau[4] += rho / 2 * D * wx / ucf * xk * dx
        tau[5] -= rho / 2 * D * vx / ucf * xk * dx
    return tau


def _integrand(p, nu: np.ndarray, comp: int):
    """The cross-flow integrand of force/moment ``comp`` (1 Y, 2 Z, 4 M, 5 N) along the hull, x in m."""
    rho, v, w, q, r = float(p.water_density), nu[1], nu[2], nu[4], nu[5]
    cy = float(p.crossflow_drag_y) * float(p.section_height)
    cz = float(p.crossflow_drag_z) * float(p.section_width)

    def f(xx: float) -> float:
        vx, wx = v + xx * r, w - xx * q
        g = rho / 2 * (cy * vx**2 + cz * wx**2) / math.hypot(vx, wx)
        return {1: -g * vx, 2: -g * wx, 4: g * wx * xx, 5: -g * vx * xx}[comp]

    return f


def _crossflow_of(model_on, model_off, path, x, u) -> np.ndarray:
    """The cross-flow forces of the executor: M (f_on - f_off) with every other hydrodynamic derivative 0."""
    run = _executor(path)
    return (model_on.M @ (run(model_on, x, u) - run(model_off, x, u))[:, :6, None])[..., 0]


@pytest.mark.parametrize("path", PATHS)
def test_crossflow_is_the_strip_sum_and_converges_to_the_integral(params, path):
    """Analytic: with every other hydrodynamic derivative zero (so M_A = 0 and the hydrodynamics switch adds
    only the strip drag), the switch adds the reference page's strip sum over 11 stations, computed here
    (tolerance 1e-12 of the largest force); with 2001 stations it is the integral over the hull (adaptive
    quadrature, scipy quad) plus the half end weights of the equal-weight sum, dx (f(-L/2) + f(L/2)) / 2,
    to the trapezoid rule's O(dx^2) (~1e-6 here): tolerance 1e-5 relative."""
    zero = params.replace(derivatives={k: 0.0 for k in params.derivatives})
    x, u = _states(np.random.default_rng(23), 12)
    for stations, tol in ((params.crossflow_stations, None), (2001, 1e-5)):
        p = zero.replace(crossflow_stations=stations)
        on = compile_model(p, hydrostatics=False, controls=False)
        off = compile_model(p, hydrodynamics=False, hydrostatics=False, controls=False)
        np.testing.assert_array_equal(on.M, off.M)  # M_A = 0: the difference is the drag alone
        got = _crossflow_of(on, off, path, x, u)
        if tol is None:
            want = np.array([_crossflow_expected(p, x[k, :6], stations) for k in range(len(x))])
            scale = np.abs(want).max()
            assert scale > 1.0, "the states must see cross-flow drag"
            err = np.abs(got - want).max()
            assert err < 1e-12 * scale, f"{path}: strip sum, max error {err:.3g} N (scale {scale:.3g})"
            continue
        for k in range(len(x)):
            for comp in (1, 2, 4, 5):
                f = _integrand(p, x[k, :6], comp)
                # the equal-weight sum is the trapezoid rule plus half a weight at each end
                L, dx = float(p.length), float(p.length) / (stations - 1)
                want = quad(f, -L / 2, L / 2, epsabs=0.0, epsrel=1e-11, limit=400)[0] + dx / 2 * (f(-L / 2) + f(L / 2))
                assert abs(got[k, comp] - want) <= tol * max(abs(want), 1e-3 * np.abs(got[k]).max()), (
                    f"{path}: state {k}, tau[{comp}] {got[k, comp]:.9g} vs the integral {want:.9g}")
            assert abs(got[k, 0]) < 1e-9 and abs(got[k, 3]) < 1e-9, "cross-flow drag has no surge or roll part"


@pytest.mark.parametrize("path", PATHS)
def test_unforced_undamped_model_conserves_kinetic_energy(params, path):
    """Analytic: with hydrodynamics, hydrostatics and controls off, nu^T C_RB(nu) nu = 0, so
    d/dt (1/2 nu^T M_RB nu) = nu^T M_RB nu_dot = 0 at every state (tolerance 1e-12 of |nu| |M_RB nu|
    |omega|) and along a tumbling motion (DOP853 at rtol = atol = 1e-12 over 30 s: drift < 1e-9)."""
    model = compile_model(params.replace(cg=(0.021, -0.013, 0.061)), hydrodynamics=False, hydrostatics=False,
                          controls=False)
    run = _executor(path)
    x, u = _states(np.random.default_rng(24), 32)
    f = run(model, x, u)
    nu = x[:, :6]
    Mnu = nu @ model.M_RB.T
    power = np.einsum("ni,ni->n", f[:, :6] @ model.M_RB.T, nu)
    bound = 1e-12 * np.linalg.norm(nu, axis=1) * np.linalg.norm(Mnu, axis=1) * np.linalg.norm(nu[:, 3:], axis=1)
    assert np.all(np.abs(power) <= bound), f"{path}: power of the rigid-body terms {np.abs(power).max():.3g} W"
    x0 = np.zeros(12)
    x0[:6] = [0.5, -0.3, 0.2, 0.4, -0.7, 0.9]
    sol = solve_ivp(lambda t, y: run(model, y[None], np.zeros((1, 3)))[0], (0.0, 30.0), x0, method="DOP853",
                    rtol=1e-12, atol=1e-12, t_eval=np.linspace(0, 30, 61))
    assert sol.success, sol.message
    E = kinetic_energy(model, sol.y.T)
    assert np.abs(E - E[0]).max() / E[0] < 1e-9, f"{path}: energy drift {np.abs(E - E[0]).max() / E[0]:.3g}"
    assert np.ptp(sol.y[4]) > 0.5, "the motion must be a genuine tumble (q changes a lot)"


def test_one_vehicle_and_the_batch_run_the_same_source_bit_for_bit(model):
    """Analytic: one vehicle (int rows, NumPy scalars) and a batch (Ellipsis rows, arrays) evaluate the same
    operations in the same order, so each batch row equals its single-vehicle call exactly."""
    x, u = _states(np.random.default_rng(25), 8)
    cur = np.random.default_rng(26).normal(scale=0.3, size=(8, 3))
    batch = model.derivative(x, u, cur)
    for k in range(len(x)):
        np.testing.assert_array_equal(model.derivative(x[k], u[k], cur[k]), batch[k])
        np.testing.assert_array_equal(model.derivative(x[k:k + 1], u[k], cur[k:k + 1]), batch[k:k + 1])
        np.testing.assert_array_equal(model.generalized_forces(x[k], u[k], cur[k]),
                                      model.generalized_forces(x, u, cur)[k])
