"""The actuator block against its own equations, on both execution paths that run (issue 23 item 7).

The actuator (:mod:`auvcli.simulate.blocks.actuator`) holds the clipped command c over each step and
moves the actual position by a_dot = clip((c - a) / tau, -r, r). For a command held from t = 0 the
solution is one piecewise curve over the whole run (derived below, :func:`exact`); the engine
integrates it step by step from a_k. These tests fly the actuator inside a closed loop (a constant
rudder command copied into the slot by a :class:`FeedForward` channel, the 6-DOF plant) through
:func:`auvcli.simulate.loop.run` with ``compiled=False`` (the NumPy loop) and ``compiled=True`` (the
numba loop), and check

* the applied input at every sample t_k against the closed form (the switch from the rate-limited
  ramp into the lag falls strictly inside a step, before or after its half stage, in either
  direction), and
* every RK4 step against one classical RK4 step of the plant's NumPy reference derivative fed with
  the closed form at the stage times t_k, t_k + h/2, t_k + h: this is what checks the half-step
  stage input, which no sample shows.

Expected values are *analytic* (the closed form); the plant enters only as the reference derivative
of one step (``Model.derivative``, checked against its own equations in test_dynamics.py).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvcli.simulate.blocks import Actuator, ConstantReference, FeedForward, Recorder, SixDofPlant
from auvcli.simulate.loop import ClosedLoop, run
from auvcli.trim import trim

H = 0.1  # step, s
N_STEPS = 40  # 4 s
SPEED = 1.5
R, TAU = 0.1, 0.5  # rate limit rad/s, lag s: r tau = 0.05 rad

# (d = c - a_0, rate, tau, upper) per run; a_0 is the trim rudder. Where the switch falls (analytic,
# s1 = (|d| - r tau) / r for the rate+lag runs, |d| / r for the rate-only run):
CASES = (
    (0.2137, R, TAU, math.inf),  # s1 = 1.637 s: inside [1.6, 1.7], before the half stage 1.65
    (-0.218, R, TAU, math.inf),  # s1 = 1.680 s: after the half stage, turning the other way
    (0.03, R, TAU, math.inf),  # |d| < r tau: the rate limit never binds, a pure lag from t = 0
    (0.1537, R, 0.0, math.inf),  # rate only: the ramp reaches c at 1.537 s, then holds
    (0.1, math.inf, 0.3, math.inf),  # lag only
    (0.3, R, 0.2, 0.1),  # saturated at 0.1 rad: the same law towards the clipped command
)


def exact(t: np.ndarray, a0: float, c: float, r: float, tau: float) -> np.ndarray:
    """Analytic position at time t of a_dot = clip((c - a) / tau, -r, r), a(0) = a0, c held.

    Derivation: with e = c - a, e_dot = -clip(e / tau, -r, r). While |e| > r tau the clip binds and
    |e| falls at the rate r: a = a0 + sign(d) r t until |e| = r tau, i.e. until
    s1 = (|d| - r tau) / r. From then e_dot = -e / tau (the slope is continuous: r = (r tau) / tau),
    so e = sign(d) r tau exp(-(t - s1) / tau). If |d| <= r tau the lag holds from t = 0:
    e = d exp(-t / tau). tau = 0 (no lag): the ramp a0 + sign(d) min(r t, |d|). r = inf: the lag.
    """
    t = np.asarray(t, float)
    d = c - a0
    D, sg = abs(d), math.copysign(1.0, d)
    if tau == 0.0:
        return a0 + sg * np.minimum(r * t, D) if math.isfinite(r) else np.full_like(t, c)
    if not math.isfinite(r) or D <= r * tau:
        return c - d * np.exp(-t / tau)
    s1 = (D - r * tau) / r
    return np.where(t <= s1, a0 + sg * r * t, c - sg * r * tau * np.exp(-(t - s1) / tau))


def test_the_closed_form_solves_the_rate_limited_lag():
    """Analytic self-check of :func:`exact`: its central difference equals clip((c - a) / tau, -r, r)
    (to O(dt^2) = 1e-9) away from the switch, and it is continuous (with its slope) at the switch."""
    a0, dt = 0.01, 1e-5
    for d, r, tau, _upper in CASES[:5]:
        c = a0 + d
        t = np.linspace(0.01, 3.9, 3000)
        slope = (exact(t + dt, a0, c, r, tau) - exact(t - dt, a0, c, r, tau)) / (2 * dt)
        a = exact(t, a0, c, r, tau)
        ode = np.clip((c - a) / tau, -r, r) if tau > 0 else np.where(np.abs(c - a) > 1e-12, r * np.sign(c - a), 0.0)
        s1 = (abs(d) - r * tau) / r if tau > 0 and math.isfinite(r) else abs(d) / r
        away = np.abs(t - s1) > 2 * dt
        np.testing.assert_allclose(slope[away], ode[away], atol=1e-8)
    s1 = (0.2137 - R * TAU) / R
    left, right = exact(s1 - 1e-9, a0, a0 + 0.2137, R, TAU), exact(s1 + 1e-9, a0, a0 + 0.2137, R, TAU)
    assert abs(left - right) < 1e-9


#: Batches that take each branch of the block: mixed (the per-element exact solution), lag only (the NumPy
#: block's batch-wide lag path, the compiled loop's precomputed exponentials) and rate only.
BATCHES = {"mixed": CASES, "lag-only": (CASES[4], (0.3, math.inf, 0.2, 0.1)),
           "rate-only": (CASES[3], (0.3, R, 0.0, 0.1))}


@pytest.fixture(scope="module")
def tp(params, model):
    return trim(params, np.full(len(CASES), SPEED), model=model)


def _loop(model, tp, cases, backend: str):
    B = len(cases)
    a0 = np.asarray(tp.inputs[:B, 0], float)
    d, r, tau, upper = (np.array(col, float) for col in zip(*cases, strict=True))
    act = Actuator.ideal(B).with_slot(0, rate=r, tau=tau, upper=upper)
    loop = ClosedLoop(SixDofPlant(model, backend=backend), (ConstantReference("rudder_cmd", a0 + d),),
                      (FeedForward(0, "rudder_cmd"),), act, (Recorder(1),), np.array(tp.inputs[:B], float),
                      tuple(f"case {i}" for i in range(B)))
    return loop, a0 + d


def _expected(tp, t, cases):
    a0 = np.asarray(tp.inputs[:, 0], float)
    return np.stack([exact(t, a0[i], min(a0[i] + d, up), r, tau) for i, (d, r, tau, up) in enumerate(cases)], -1)


def _rk4(model, x, u0, uh, u1, h):
    """One classical RK4 step of the NumPy reference derivative (independent of the engine's rk4_step)."""
    f = model.derivative
    k1 = f(x, u0)
    k2 = f(x + 0.5 * h * k1, uh)
    k3 = f(x + 0.5 * h * k2, uh)
    k4 = f(x + h * k3, u1)
    return x + h * (k1 + 2 * k2 + 2 * k3 + k4) / 6.0


@pytest.mark.parametrize("batch", list(BATCHES))
@pytest.mark.parametrize("compiled", [False, True], ids=["numpy-loop", "compiled-loop"])
def test_actuator_follows_the_closed_form_in_the_loop_that_runs(model, tp, compiled, batch):
    """Analytic (:func:`exact`): the applied rudder at every sample (1e-12) and every RK4 step's stage
    inputs (x_{k+1} = RK4 of the reference derivative with the closed form at t_k, t_k + h/2, t_k + h;
    rtol 1e-10: the numba and NumPy derivatives agree to rounding) on the path that runs."""
    cases = BATCHES[batch]
    B = len(cases)
    loop, cmd = _loop(model, tp, cases, "numba" if compiled else "numpy")
    x0 = np.array(tp.state[:B], float)
    res = run(loop, x0, dt=H, n_steps=N_STEPS, compiled=compiled)
    assert ("compiled" in res.backend) == compiled, res.backend  # the path asked for ran
    tr = res.outputs["trace"]
    t = np.arange(N_STEPS + 1) * H
    np.testing.assert_allclose(tr["t"], t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(tr["cmd"][:, :, 0], np.broadcast_to(cmd, (N_STEPS + 1, B)), atol=0)
    want = _expected(tp, t, cases)
    np.testing.assert_allclose(tr["act"][:, :, 0], want, rtol=0, atol=1e-12)
    # the held slots stay at trim
    np.testing.assert_array_equal(tr["act"][:, :, 1:], np.broadcast_to(tp.inputs[:B, 1:], (N_STEPS + 1, B, 2)))
    a0 = tp.inputs[:, 0]
    if batch == "mixed":
        # the switch inside the step of case 0 (s1 = 1.637 s) and case 1 (1.68 s): neither a pure ramp nor a pure lag
        k = 17  # t = 1.7 s
        for i in (0, 1):
            sg = math.copysign(1.0, CASES[i][0])
            ramp = a0[i] + sg * R * t[k]
            lag = a0[i] + CASES[i][0] * (1 - math.exp(-t[k] / TAU))
            assert abs(tr["act"][k, i, 0] - ramp) > 1e-5 and abs(tr["act"][k, i, 0] - lag) > 1e-3
    # saturation (the last run of each batch): the rudder moves towards the fin limit, never the command
    assert np.all(tr["act"][:, -1, 0] <= 0.1 + 1e-15) and tr["act"][-1, -1, 0] > 0.1 - 1e-3
    # every step: the stage inputs are the closed form at t, t + h/2, t + h
    X = tr["x"]
    for kk in range(N_STEPS):
        tk = kk * H
        us = [np.array(tp.inputs[:B], float) for _ in range(3)]
        for u, s in zip(us, (tk, tk + 0.5 * H, tk + H), strict=True):
            u[:, 0] = _expected(tp, np.array(s), cases)
        np.testing.assert_allclose(X[kk + 1], _rk4(model, X[kk], *us, H), rtol=1e-10, atol=1e-12,
                                   err_msg=f"step {kk} (t = {tk:.1f} s)")


def test_stage_inputs_and_saturation_flags_of_the_block(tp):
    """Analytic: the block's own stages from a_k = a0 at s = 0, h/2, h equal the closed form; a command
    beyond the limit is clipped (flag set), one inside it is not."""
    from auvcli.simulate.loop import LoopContext

    B = len(CASES)
    a0 = np.asarray(tp.inputs[:, 0], float)
    d, r, tau, upper = (np.array(col, float) for col in zip(*CASES, strict=True))
    act = Actuator.ideal(B).with_slot(0, rate=r, tau=tau, upper=upper)
    ctx = LoopContext(B, 1.7, 1, tuple("x" * 12), None)  # h = 1.7 s: case 0 and 1 switch within this one step
    from auvcli.simulate.adapter import Adapted, Board

    blk = Adapted(act, "actuator", Board.alone(ctx, u_hold=np.array(tp.inputs, float)))  # as the NumPy loop runs it
    cmd = np.array(tp.inputs, float)
    cmd[:, 0] = a0 + d
    u0, uh, u1, sat = blk.stages(cmd, None)
    np.testing.assert_allclose(u0[:, 0], a0, atol=0)
    np.testing.assert_allclose(uh[:, 0], _expected(tp, np.array(0.85), CASES), atol=1e-15)
    np.testing.assert_allclose(u1[:, 0], _expected(tp, np.array(1.7), CASES), atol=1e-15)
    assert sat[:, 0].tolist() == [False] * 5 + [True] and not sat[:, 1:].any()
