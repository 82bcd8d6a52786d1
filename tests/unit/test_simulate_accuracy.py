"""RK4 against scipy's DOP853 (rtol 1e-10) and its convergence order.

The engine holds the controller over each step (zero-order hold, as a sampled controller
would), so the reference integrates the same hybrid system: DOP853 over each interval
[t_k, t_k+1] with the rudder computed once at t_k by an independent implementation of the
law (:meth:`SlidingModeLaw.rudder`). With the smooth tanh law and no saturation the only
difference left is RK4's truncation error.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from _yaw import fly, yaw_runs
from scipy.integrate import solve_ivp

from auvcli.control import smc
from auvcli.paper.published import paper_design_spec
from auvcli.simulate import CourseProfile, DisturbanceProfile

DIST = DisturbanceProfile("sinusoid", 4.0, 10.0, period_s=6.0, phase_rad=0.4)
RTOL, ATOL = 1e-10, 1e-12


@pytest.fixture(scope="module")
def law(yaw_numeric, trim_paper):
    return smc.design(yaw_numeric, paper_design_spec())


def _dist_acc(model, t):
    w = 2 * math.pi / DIST.period_s
    f = np.array([DIST.sway_force_N, DIST.yaw_moment_Nm]) * math.sin(w * t + DIST.phase_rad)
    return model.M_inv[:, [1, 5]] @ f


def _reference_held(model, law, trim_paper, i, psi_d, dt, n, lag_tau=None):
    """DOP853, interval by interval, rudder (tanh law) held over each interval."""
    x = trim_paper.state[i].copy()
    u = trim_paper.inputs[i].copy()
    one = law.index(i)
    out = [x.copy()]
    act = u[0]
    for k in range(n):
        xe = np.array([x[1] - trim_paper.state[i, 1], x[5], (x[11] - psi_d + math.pi) % (2 * math.pi) - math.pi])
        cmd = u[0] + float(one.rudder(xe[None], "tanh")[0])
        assert abs(cmd) < model.params.fin_limit  # no saturation in this comparison

        def f(t, y, cmd=cmd):
            uu = u.copy()
            uu[0] = y[12] if lag_tau else cmd
            d = model.derivative(y[:12], uu)
            d[:6] += _dist_acc(model, t)
            lag_rate = (cmd - y[12]) / lag_tau if lag_tau else 0.0
            return np.concatenate([d, [lag_rate]])

        sol = solve_ivp(f, (k * dt, (k + 1) * dt), np.concatenate([x, [act]]), method="DOP853",
                        rtol=RTOL, atol=ATOL)
        x, act = sol.y[:12, -1].copy(), sol.y[12, -1]
        out.append(x.copy())
    return np.array(out)


@pytest.mark.parametrize("lag", [False, True], ids=["no-lag", "actuator-lag"])
def test_rk4_matches_dop853_closed_loop_tanh(params, model, trim_paper, law, lag):
    # analytic: RK4 truncation error only. Measured max state error over 8 s at dt = 0.05 s: ~1e-10
    # without lag (tolerance 1e-8); with the lag on (the reference carries the rudder as a 13th state,
    # the engine uses the exact exponential at the stage times) the 0.1 s lag transient dominates:
    # 1.5e-6 / 1.0e-7 / 6.7e-9 at dt = 0.1 / 0.05 / 0.025 s (4th order), tolerance 5e-7.
    dt, n, i = 0.05, 160, 0
    psi_d = math.radians(10.0)
    b = yaw_runs(params, trim_paper, law, ["tanh"], index=[i], course=CourseProfile((0.0,), (psi_d,)),
                    disturbance=DIST)
    res = fly(b, duration=n * dt, dt=dt, trace=True, model=model, actuator_lag=lag)
    assert res.metrics["saturation_fraction"][0] == 0.0
    ref = _reference_held(model, law, trim_paper, i, psi_d, dt, n,
                          lag_tau=model.params.actuator_time_constant if lag else None)
    err = float(np.max(np.abs(res.trace.state[:, 0, :] - ref)))
    tol = 5e-7 if lag else 1e-8
    assert err < tol, f"RK4 vs DOP853 (lag={lag}): max abs state error {err:.3e} (tolerance {tol:g})"
    moved = float(np.max(np.abs(res.trace.state[:, 0, 11])))
    assert moved > 0.01, f"the heading barely moved ({moved:.3g} rad): comparison would be vacuous"


def test_rk4_fourth_order_convergence(params, model, trim_paper, law):
    # analytic: classical RK4 has global error O(dt^4): halving dt divides it by ~16. Open loop (rudder
    # held at 0.1 rad, so the hold plays no role) with the time-varying disturbance evaluated at the
    # stage times; reference DOP853 rtol 1e-12 over 20 s (good to ~3e-10, so dt >= 0.2 s keeps the
    # RK4 error well above it). Measured errors 6.3e-6 / 3.8e-7 / 2.4e-8 at dt = 0.8 / 0.4 / 0.2 s,
    # ratios 16.4 and 16.1 (asserted 12..20).
    i = 1
    b = yaw_runs(params, trim_paper, law, ["linear"], index=[i], course=CourseProfile((), ()),
                    disturbance=DIST)

    open_loop = dataclasses.replace(b.law, K=np.zeros((1, 3)), switching_gain=np.zeros(1))
    u_trim = b.trim.inputs.copy()
    u_trim[0, 0] = 0.1
    b = dataclasses.replace(b, law=open_loop, trim=dataclasses.replace(b.trim, inputs=u_trim))
    T = 20.0

    def f(t, y):
        uu = u_trim[0].copy()
        d = model.derivative(y, uu)
        d[:6] += _dist_acc(model, t)
        return d

    ref = solve_ivp(f, (0.0, T), trim_paper.state[i], method="DOP853", rtol=1e-12, atol=1e-13).y[:, -1]
    errs = []
    for dt in (0.8, 0.4, 0.2):
        res = fly(b, duration=T, dt=dt, trace=True, model=model, trace_every=round(T / dt))
        errs.append(float(np.max(np.abs(res.trace.state[-1, 0, :] - ref))))
    ratios = [errs[0] / errs[1], errs[1] / errs[2]]
    assert abs(ref[11]) > 0.1, "the open-loop turn is too small to test"
    for r in ratios:
        assert 12.0 < r < 20.0, f"RK4 error ratios on halving dt: {ratios} (errors {errs}); expected ~16"
