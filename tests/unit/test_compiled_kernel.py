"""The compiled (numba) backend against the NumPy one: derivative executors, closed loop, batch = loop.

The 6-DOF derivative has one source (:mod:`auvcli.vehicle.dynamics_terms`), run as NumPy on arrays and
inlined in numba on scalars, so the derivative test here checks the two *executors* (packing, row
addressing, broadcasting, parameter batches), not the equations: those are checked against their own
derivations in test_dynamics_terms.py. Every expected value here is *analytic* (the same operations in the
same order: they agree to round-off) or a backend-selection rule.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from _yaw import fly, yaw_runs

from auvcli.config.sections.montecarlo import MonteCarloSection
from auvcli.control import smc
from auvcli.errors import UsageError
from auvcli.montecarlo.sampling import draw
from auvcli.paper.published import paper_design_spec
from auvcli.simulate import CourseProfile, DisturbanceProfile
from auvcli.vehicle.dynamics import compile_model
from auvcli.vehicle.plant import AUTO_MIN_BATCH, numba_available, plant_derivative, resolve_backend

pytestmark = pytest.mark.skipif(not numba_available(), reason="numba not installed")


@pytest.fixture(scope="module")
def samples(params):
    return draw(params, MonteCarloSection(current_speed_max=0.3), n=12, seed=7)


@pytest.fixture(scope="module")
def law(yaw_numeric, trim_paper):
    return smc.design(yaw_numeric, paper_design_spec())


def _random_states(rng, n):
    x = np.zeros((n, 12))
    x[:, 0] = rng.uniform(0.2, 2.0, n)
    x[:, 1:3] = rng.uniform(-0.3, 0.3, (n, 2))
    x[:, 3:6] = rng.uniform(-0.3, 0.3, (n, 3))
    x[:, 6:9] = rng.uniform(-10, 10, (n, 3))
    x[:, 9:11] = rng.uniform(-0.5, 0.5, (n, 2))
    x[:, 11] = rng.uniform(-math.pi, math.pi, n)
    u = np.stack([rng.uniform(-0.35, 0.35, n), rng.uniform(-0.35, 0.35, n), rng.uniform(-100, 160, n)], -1)
    return x, u


@pytest.mark.parametrize("batched", [False, True], ids=["single-params", "batched-params"])
@pytest.mark.parametrize("with_current", [False, True], ids=["no-current", "current"])
def test_compiled_derivative_equals_numpy(params, samples, batched, with_current):
    # analytic: one source, two executors (numba on scalar rows, NumPy on arrays): the same operations in the
    # same order, so they agree up to the trig of NumPy vs libm (measured bit-identical on 1e4 states); this is the
    # one derivative-level equality test kept (the equations: test_dynamics_terms.py).
    from auvcli.vehicle.dynamics_numba import CompiledDerivative

    n = len(samples)
    rng = np.random.default_rng(3)
    x, u = _random_states(rng, n)
    cur = rng.uniform(-0.4, 0.4, (n, 3)) if with_current else None
    m = compile_model(samples.params if batched else params)
    ref = m.derivative(x, u, cur)
    got = CompiledDerivative(m)(x, u, cur)
    scale = np.maximum(np.abs(ref), 1e-12 * np.abs(ref).max())
    err = float(np.max(np.abs(got - ref) / scale))
    assert err < 1e-12, f"compiled vs NumPy derivative: max rel err {err:.3g}"
    assert np.abs(ref[:, :6]).max() > 1e-3, "test states must produce non-trivial accelerations"


def test_plant_with_disturbance_equals_numpy(params, samples):
    # analytic: the compiled disturbance loop adds f0 m0 + f1 m1 in the NumPy order.
    n = len(samples)
    m = compile_model(samples.params)
    Mc = m.M_inv[..., :, [1, 5]]
    rng = np.random.default_rng(4)
    x, u = _random_states(rng, n)
    fd = rng.uniform(-10, 10, (n, 2))
    a = plant_derivative(m, n, "numpy", Mc)(x, u, samples.current_ned, fd)
    b = plant_derivative(m, n, "numba", Mc)(x, u, samples.current_ned, fd)
    err = float(np.max(np.abs(a - b)) / np.abs(a).max())
    assert err < 1e-13, f"plant rhs numba vs numpy: rel err {err:.3g}"


def _mc_batch(samples, trim_paper, law, switching):
    n = len(samples)
    sw = [switching[i % len(switching)] for i in range(n)]
    ki = np.array([0.03 if s == "linear" else 0.0 for s in sw])
    return yaw_runs(samples.params, trim_paper, law, sw, index=np.arange(n) % 2,
                       course=CourseProfile.from_degrees([(1.0, 20.0)]),
                       disturbance=DisturbanceProfile("sinusoid", 4.0, 10.0, period_s=5.0),
                       current_ned=samples.current_ned, initial_heading=samples.heading_error0, ki=ki)


@pytest.fixture(scope="module")
def closed_loops(samples, trim_paper, law):
    batch = _mc_batch(samples, trim_paper, law, ("tanh", "sign", "linear"))
    kw = dict(duration=6.0, dt=0.05, trace=True, actuator_lag=True)
    return {b: fly(batch, backend=b, **kw) for b in ("numpy", "numba")}


def test_closed_loop_numba_equals_numpy(closed_loops):
    # analytic: identical equations and operation order; 1e-10 allows for round-off growth
    # over 120 steps (the sign law switches on sigma's sign, a tie would diverge: none here).
    a, b = closed_loops["numpy"].trace.state, closed_loops["numba"].trace.state
    err = float(np.max(np.abs(a - b)))
    assert err < 1e-10, f"closed loop numba vs numpy: max |dx| {err:.3g}"
    assert np.ptp(a[:, :, 11]) > math.radians(5), "the runs must actually turn"
    for k, v in closed_loops["numpy"].metrics.items():
        w = closed_loops["numba"].metrics[k]
        assert np.allclose(v, w, rtol=1e-9, atol=1e-12, equal_nan=True), f"metric {k}: {v} vs {w}"


def test_numba_batch_equals_loop(samples, trim_paper, law, closed_loops):
    # analytic: runs do not interact, so the batch equals single runs (each with its own params).
    batch = _mc_batch(samples, trim_paper, law, ("tanh", "sign", "linear"))
    full = closed_loops["numba"].trace.state
    worst = 0.0
    for i in (0, 4, 11):
        sub = yaw_runs(samples.params.select([i]), trim_paper, law, [batch.switching[i]],
                          index=[i % 2], course=CourseProfile.from_degrees([(1.0, 20.0)]),
                          disturbance=DisturbanceProfile("sinusoid", 4.0, 10.0, period_s=5.0),
                          current_ned=samples.current_ned[[i]], initial_heading=samples.heading_error0[[i]],
                          ki=batch.ki[[i]])
        one = fly(sub, duration=6.0, dt=0.05, trace=True, actuator_lag=True, backend="numba")
        worst = max(worst, float(np.max(np.abs(one.trace.state[:, 0] - full[:, i]))))
    assert worst < 1e-12, f"numba batch vs single runs: max |dx| {worst:.3g}"


def test_backend_selection():
    # regression of the documented rule: auto = numba from AUTO_MIN_BATCH runs on.
    assert resolve_backend("auto", AUTO_MIN_BATCH - 1) == "numpy"
    assert resolve_backend("auto", AUTO_MIN_BATCH) == "numba"
    assert resolve_backend("numpy", 10**6) == "numpy"
    with pytest.raises(UsageError, match="backend: value 'cuda' not allowed"):
        resolve_backend("cuda", 10)


def test_result_independent_of_thread_count(samples, trim_paper, law):
    # analytic: one vehicle per prange iteration and no reduction, so 1 or 2 threads give the same bits.
    import numba

    from auvcli.vehicle.plant import numba_threads

    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("one thread only")
    batch = _mc_batch(samples, trim_paper, law, ("tanh",))
    one = fly(batch, duration=1.0, backend="numba", trace=True)
    with numba_threads(2):
        two = fly(batch, duration=1.0, backend="numba", trace=True)
    assert np.array_equal(one.trace.state, two.trace.state), "thread count changed the result"


def test_parallel_chunks_equal_serial_kernel(params):
    # analytic: the parallel wrapper gives each thread a contiguous chunk done by the serial
    # kernel, so 1 and 2 threads give the same bits (the serial kernel against NumPy: above).
    import numba

    from auvcli.vehicle.dynamics import compile_model
    from auvcli.vehicle.dynamics_numba import PARALLEL_MIN_BATCH, CompiledDerivative

    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("one thread only")
    n = PARALLEL_MIN_BATCH + 37  # uneven split between threads
    s = draw(params, MonteCarloSection(current_speed_max=0.3), n=n, seed=3)
    model = compile_model(s.params)
    rng = np.random.default_rng(5)
    x = rng.normal(size=(n, 12)) * 0.2
    x[:, 0] += 0.9
    u = rng.normal(size=(n, 3)) * 0.1
    u[:, 2] = 70.0
    f = CompiledDerivative(model)
    old = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = f(x, u, s.current_ned).copy()
        numba.set_num_threads(2)
        two = f(x, u, s.current_ned).copy()
    finally:
        numba.set_num_threads(old)
    assert np.array_equal(one, two), f"threads changed the result: max |diff| {np.abs(one - two).max():.3g}"
    assert np.abs(one[:, :6]).max() > 1e-3, "the states must produce non-trivial accelerations"
