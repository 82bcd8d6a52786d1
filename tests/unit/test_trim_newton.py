"""The trim's batched Newton iteration against the reference ``scipy.optimize.least_squares`` (``method=``).

Tolerance (stated, not 1e-12 relative): the reference stops at its tolerances with a residual of
1e-11 .. 1e-16 (worse in one joint problem of many speeds), so it is itself only that close to the
trim. To first order its distance to the exact trim is ||J^+ r_ref|| <= ||r_ref|| / sigma_min(J)
(J the residual's Jacobian at the trim); the Newton result, converged to a residual of ~1e-17, must
lie within that distance of it (x 10, plus rounding). Where a bound holds the least-squares minimum
(no trim: a heavy vehicle at low speed) both give the reference's answer, and the same message.
"""

from __future__ import annotations

import importlib

import numpy as np
import pytest

from auvcli.errors import InfeasibleError
from auvcli.trim import RESIDUAL_TOL, trim
from auvcli.vehicle.dynamics import compile_model

T = importlib.import_module("auvcli.trim")  # the module (``auvcli.trim`` the name is the function)
SPEEDS = np.array([0.05, 0.1, 0.3, 0.75, 1.0, 1.5, 1.9, 2.5, 5.0])


def _variants(params):
    cg = params.cg
    return {
        "nominal": params,
        "cg starboard 1 cm": params.replace(cg=(cg[0], cg[1] + 0.01, cg[2])),
        "cg aft 2 cm": params.replace(cg=(cg[0] - 0.02, cg[1], cg[2])),
        "heavy 2 %": params.replace(weight=params.weight * 1.02),
        "light 1 %": params.replace(weight=params.weight * 0.99),
    }


def _unknowns(tp):
    """The 7 trim unknowns (rudder, stern plane, propeller, phi, theta, v, w) of a TrimPoint."""
    return np.column_stack([tp.inputs, tp.state[:, [9, 10, 1, 2]]])


def _sigma_min(model, speed, z):
    """Smallest singular value of the residual's Jacobian (8 x 7) at ``z``, central differences."""
    J = np.empty((8, 7))
    for j in range(7):
        h = 1e-6 * max(abs(z[j]), 1e-2)
        zp, zm = z.copy(), z.copy()
        zp[j] += h
        zm[j] -= h
        J[:, j] = (T._residual(model, np.array([speed]), zp[None])[0]
                   - T._residual(model, np.array([speed]), zm[None])[0]) / (2 * h)
    return np.linalg.svd(J, compute_uv=False)[-1]


@pytest.mark.parametrize("variant", ["nominal", "cg starboard 1 cm", "cg aft 2 cm", "heavy 2 %", "light 1 %"])
def test_newton_agrees_with_least_squares_within_the_references_error(params, variant):
    p = _variants(params)[variant]
    model = compile_model(p)
    ref = trim(p, SPEEDS, model=model, require_feasible=False, alone=True, method="least_squares")
    new = trim(p, SPEEDS, model=model, require_feasible=False, alone=True)
    zn, zr = _unknowns(new), _unknowns(ref)
    checked = 0
    for i, u in enumerate(SPEEDS):
        if not ref.residual_norm[i] < RESIDUAL_TOL:
            # no trim (a bound holds the minimum): the Newton path hands the call to the reference
            np.testing.assert_array_equal(zn[i], zr[i])  # analytic: the same solver, the same problem
            assert new.reason[i] == ref.reason[i] and "no trim found" in new.reason[i]
            continue
        # analytic: a trim is a root; the iteration reaches the rounding of the equations
        assert new.residual_norm[i] < 1e-15, (u, new.residual_norm[i])
        # analytic (first order, module docstring): |z_newton - z_ref| <= |r_ref| / sigma_min, x 10 margin
        bound = 10 * ref.residual_norm[i] / _sigma_min(model, u, zn[i]) + 1e-13 * np.maximum(np.abs(zr[i]), 1.0)
        assert np.all(np.abs(zn[i] - zr[i]) <= bound), (u, zn[i] - zr[i], bound)
        assert new.feasible[i] == ref.feasible[i] and new.reason[i] == ref.reason[i]
        checked += 1
    assert checked >= 5  # regression: most speeds of every variant have a trim


@pytest.mark.parametrize("variant", ["heavy 2 %", "light 1 %", "cg aft 2 cm"])
def test_a_call_with_a_speed_without_trim_is_the_references(params, variant):
    """analytic: one speed without a trim (a bound holds it) and the whole call is the reference's joint
    problem, values and messages (the exit-3 output of before the Newton iteration)."""
    p = _variants(params)[variant]
    new = trim(p, SPEEDS, require_feasible=False)
    ref = trim(p, SPEEDS, require_feasible=False, method="least_squares")
    assert any("no trim found" in r for r in new.reason)
    np.testing.assert_array_equal(new.inputs, ref.inputs)
    np.testing.assert_array_equal(new.state, ref.state)
    np.testing.assert_array_equal(new.residual_norm, ref.residual_norm)
    assert new.reason == ref.reason


def test_newton_is_the_analytic_trim_of_the_symmetric_vehicle(params):
    """analytic: the nominal vehicle is symmetric and neutrally buoyant: fins, attitude and v, w are zero
    and n = u0 / 0.012 (PROP_K); the iteration gets there to 2 ulp, the reference to ~1e-11 relative."""
    from auvcli.vehicle.dynamics import PROP_K

    sp = np.array([0.3, 0.75, 1.5, 1.8])
    tp = trim(params, sp)
    np.testing.assert_allclose(tp.inputs[:, 2], sp / PROP_K, rtol=4.5e-16, atol=0)
    assert np.abs(_unknowns(tp)[:, [0, 1, 3, 4, 5, 6]]).max() < 1e-30


def test_a_speed_trims_alike_in_any_batch(params):
    """analytic: each speed is its own problem in the batch: alone or in any company the same trim to 2 ulp
    (NumPy's batched arithmetic rounds differently with the batch; the unknowns that are zero in exact
    arithmetic are rounding noise < 1e-30). ``alone=True`` solves one speed at a time: the same bytes."""
    sp = np.array([1.5, 0.3, 0.75, 1.9, 0.75])
    tp = trim(params, sp, require_feasible=False)
    for i, u in enumerate(sp):
        one = trim(params, u, require_feasible=False)
        np.testing.assert_allclose(one.inputs[0], tp.inputs[i], rtol=4.5e-16, atol=1e-30)
        np.testing.assert_allclose(one.state[0], tp.state[i], rtol=4.5e-16, atol=1e-30)
    alone = trim(params, sp, require_feasible=False, alone=True)
    for i, u in enumerate(sp):
        one = trim(params, u, require_feasible=False)
        np.testing.assert_array_equal(one.inputs[0], alone.inputs[i])
        np.testing.assert_array_equal(one.state[0], alone.state[i])


def test_free_roll_stays_level(params):
    """analytic: without roll stiffness (cg at the origin) any roll angle trims; the iteration takes no step in
    a direction the residual does not see, so phi stays at the guess 0 (the reference's ~1e-20)."""
    q = params.replace(cg=(0.0, 0.0, 0.0), products_of_inertia=(0.0, 0.0, 0.0))
    tp = trim(q, [0.75, 1.5])
    assert np.abs(tp.state[:, 9]).max() < 1e-12


def test_infeasible_speeds_give_the_references_exit_3_message(params):
    """analytic: beyond the propeller limit the trim exists but needs more rpm; both solvers name the same rpm."""
    for speed in (1.9, 2.5):
        msgs = []
        for method in ("newton", "least_squares"):
            with pytest.raises(InfeasibleError) as info:
                trim(params, [0.75, speed], method=method)
            msgs.append(str(info.value))
        assert msgs[0] == msgs[1] and "rpm limit" in msgs[0]
    heavy = params.replace(weight=params.weight * 1.02)
    msgs = []
    for method in ("newton", "least_squares"):
        with pytest.raises(InfeasibleError) as info:
            trim(heavy, [0.1], method=method)
        msgs.append(str(info.value))
    assert msgs[0] == msgs[1] and "no trim found" in msgs[0]


def test_unknown_method_is_a_usage_error(params):
    from auvcli.errors import UsageError

    with pytest.raises(UsageError, match="method 'lm' not allowed"):
        trim(params, 0.75, method="lm")
