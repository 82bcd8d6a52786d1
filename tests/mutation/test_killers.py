"""Fast tests that pin the engine's integrator and inline control law to independent definitions.

They run in CI with the rest of the suite and are named killers of the engine-law mutants of
tests/mutation/test_mutants.py and of the RK4 source mutants of tests/mutation/test_source_mutants.py
(the slower DOP853 comparisons in tests/unit/test_simulate_accuracy.py catch the same bugs in minutes,
these in milliseconds). The RK4 step tested is the one :func:`auvcli.simulate.loop.run` calls
(``auvcli.simulate.loop.rk4_step``), not a re-export of it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest


def test_rk4_step_is_the_fourth_order_taylor_map():
    """Analytic: one classical RK4 step of x' = A x (autonomous, linear) is exactly
    (I + hA + (hA)^2/2 + (hA)^3/6 + (hA)^4/24) x; any other coefficient changes the result at O(h^3) or below."""
    from auvcli.simulate.loop import rk4_step

    rng = np.random.default_rng(7)
    A = rng.normal(size=(4, 4))
    x0 = rng.normal(size=(3, 4))  # a batch of 3 states
    h = 0.3
    x = x0.copy()
    rk4_step(lambda y, a, t: y @ A.T, x, np.empty_like(x), None, None, None, 0.0, h, h / 2)
    hA = h * A
    P = np.eye(4) + hA + hA @ hA / 2 + hA @ hA @ hA / 6 + hA @ hA @ hA @ hA / 24
    np.testing.assert_allclose(x, x0 @ P.T, rtol=1e-13, atol=1e-14)


def test_rk4_step_uses_the_stage_inputs_and_times():
    """Analytic: for x' = a(t) (input-driven, state-independent) RK4 is Simpson's rule: h (a0 + 4 ah + a1) / 6,
    and the stage times passed to f are t, t + h/2, t + h/2, t + h."""
    from auvcli.simulate.loop import rk4_step

    seen = []

    def f(y, a, t):
        seen.append(t)
        return np.full_like(y, a)

    x = np.zeros((1, 2))
    rk4_step(f, x, np.empty_like(x), 1.0, 2.0, 5.0, 10.0, 0.4, 0.2)
    np.testing.assert_allclose(x, 0.4 * (1.0 + 4 * 2.0 + 5.0) / 6.0, rtol=1e-15)
    assert seen == [10.0, 10.2, 10.2, 10.4], seen


@pytest.mark.parametrize("switching", ["tanh", "sign"])
def test_engine_controller_equals_the_law(params, model, trim_paper, yaw_numeric, switching):
    """Analytic: the engine's inline law gives, at every traced state, the rudder of SlidingModeLaw.rudder
    (an independent implementation) on x_err = (v - v_trim, r, wrap(psi - psi_d)): delta_trim + rudder(x_err)."""
    from _yaw import fly, yaw_runs

    from auvcli.control import smc
    from auvcli.paper.published import paper_design_spec
    from auvcli.simulate import CourseProfile

    law = smc.design(yaw_numeric, paper_design_spec())
    psi_d = math.radians(3.0)
    b = yaw_runs(params, trim_paper, law, [switching] * 2, course=CourseProfile((0.0,), (psi_d,)))
    res = fly(b, duration=2.0, dt=0.05, trace=True, model=model, rudder_saturation=False)
    tr = res.trace
    for i in range(2):
        x = tr.state[:, i, :]
        err = np.column_stack([x[:, 1] - trim_paper.state[i, 1], x[:, 5],
                               (x[:, 11] - tr.heading_command[:, i] + math.pi) % (2 * math.pi) - math.pi])
        want = trim_paper.inputs[i, 0] + law.index(i).rudder(err[:, None, :], switching)[:, 0]
        np.testing.assert_allclose(tr.rudder_command[:, i], want, rtol=1e-9, atol=1e-12)
    assert np.abs(tr.rudder_command).max() > 1e-3, "the law must act (test would be vacuous)"
