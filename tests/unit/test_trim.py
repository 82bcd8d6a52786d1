"""Trim for straight, level flight (eq. 6): residual, vectorisation, feasibility, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvcli.errors import InfeasibleError, UsageError
from auvcli.trim import RESIDUAL_TOL, RPM_PER_RAD_S, trim
from auvcli.vehicle.dynamics import PROP_K


def test_trim_residual_is_zero(trim_paper, model):
    """Invariant: at the trim point nu_dot = 0, z_dot = 0, y_dot = 0 (re-evaluated here)."""
    assert trim_paper.feasible.all(), trim_paper.reason
    assert np.all(trim_paper.residual_norm < RESIDUAL_TOL), trim_paper.residual_norm
    d = model.derivative(trim_paper.state, trim_paper.inputs)
    res = np.abs(np.concatenate([d[:, :6], d[:, 7:9]], 1)).max()
    assert res < 1e-9, f"trim residual re-evaluated: {res:.2e}"
    # straight, level: no angular rates, heading and position zero, surge = commanded
    np.testing.assert_array_equal(trim_paper.state[:, 3:6], 0.0)
    np.testing.assert_array_equal(trim_paper.state[:, 0], trim_paper.speed)


def test_trim_propeller_is_speed_over_advance_coefficient(trim_paper):
    """Analytic: for this symmetric, neutrally buoyant vehicle the trim has zero fins and
    v = w = theta = phi = 0, so the thrust term r2 C_d0 (a|a| - u|u|), a = 0.012 n, balances
    alone: n = u0 / 0.012 (62.5 rad/s = 596.8 rpm at 0.75 m/s)."""
    n = trim_paper.inputs[:, 2]
    want = trim_paper.speed / PROP_K
    err = np.abs(n / want - 1).max()
    assert err < 1e-9, f"trim propeller {n} rad/s vs u0/0.012 = {want}: rel err {err:.2e}"
    np.testing.assert_allclose(trim_paper.propeller_rpm, n * RPM_PER_RAD_S)
    assert np.abs(trim_paper.inputs[:, :2]).max() < 1e-9, trim_paper.inputs
    assert np.abs(trim_paper.state[:, [1, 2, 9, 10]]).max() < 1e-9


def test_vector_of_speeds_equals_loop(params, model):
    speeds = np.array([0.3, 0.75, 1.1, 1.5, 1.8])
    tp = trim(params, speeds, model=model)
    assert len(tp) == 5 and tp.state.shape == (5, 12) and tp.inputs.shape == (5, 3)
    for i, s in enumerate(speeds):
        one = trim(params, s, model=model)
        assert len(one) == 1
        err = abs(one.inputs[0, 2] - tp.inputs[i, 2])
        assert err < 1e-9 * tp.inputs[i, 2], f"speed {s}: batch vs single propeller differ by {err:.2e}"
        np.testing.assert_allclose(one.state[0], tp.state[i], atol=1e-12)


def test_batched_params_one_vehicle_per_speed(params):
    """A parameter batch (e.g. Monte Carlo) with one vehicle per speed."""
    from auvcli.vehicle.params import VehicleParams

    vs = [params.replace(hull_drag_coefficient=c) for c in (0.00385, 0.0045)]
    tp = trim(VehicleParams.stack(vs), [1.0, 1.0])
    assert tp.feasible.all()
    # thrust balance is independent of C_d0 (both sides scale with it): same n
    np.testing.assert_allclose(tp.inputs[:, 2], 1.0 / PROP_K, rtol=1e-9)


def test_beyond_propeller_limit_is_refused(params, model):
    """1500 rpm = 157 rad/s supports u0 = 0.012 * 157 = 1.885 m/s; 2.5 m/s is beyond it."""
    vmax = PROP_K * params.propeller_limit
    with pytest.raises(InfeasibleError, match="rpm"):
        trim(params, 2.5, model=model)
    tp = trim(params, [1.5, 2.5], model=model, require_feasible=False)
    assert tp.feasible.tolist() == [True, False]
    assert "propeller" in tp.reason[1] and tp.reason[0] == ""
    assert tp.required_propeller[1] > params.propeller_limit
    assert math.isclose(tp.required_propeller[1], 2.5 / PROP_K, rel_tol=1e-6)
    # just inside the limit still trims
    assert trim(params, 0.999 * vmax, model=model).feasible.all()
    good = tp.select(tp.feasible)
    assert len(good) == 1 and good.speed[0] == 1.5


@pytest.mark.parametrize("bad", [0.0, -0.5, float("nan"), float("inf"), [0.75, -1.0]])
def test_bad_speeds_are_usage_errors(params, model, bad):
    with pytest.raises(UsageError, match="speed"):
        trim(params, bad, model=model)


def test_records_and_table(trim_paper):
    rec = trim_paper.record(1)
    for k in ("speed_mps", "rudder_rad", "stern_plane_rad", "propeller_rpm", "residual_norm"):
        assert k in rec, k
    assert rec["speed_mps"] == 1.5
    df = trim_paper.to_pandas()
    assert list(df["speed_mps"]) == [0.75, 1.5]
    assert df["feasible"].all()
