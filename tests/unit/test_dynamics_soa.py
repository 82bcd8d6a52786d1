"""The structure-of-arrays rows (auvcli.vehicle.dynamics_soa) against the scalar ones, for every registered model.

Both inline the same term functions (auvcli.vehicle.dynamics_terms) without fastmath; they differ only in
sin / cos (auvcli.vehicle.sincos, <= 1 ulp, vs the C library's). Expected values are *analytic*: the same
IEEE operations in the same order, so the rates agree to the propagation of a 1-ulp change of the trig
(bound measured on 1e4 states: 1.8e-15 absolute, 3e-16 of each rate's scale; asserted at 1e-13 of it).
"""

from __future__ import annotations

import numpy as np
import pytest

from auvcli.vehicle.dynamics import compile_model

numba = pytest.importorskip("numba")


def _states(rng, n, n_in=3):
    x = np.zeros((n, 12))
    x[:, 0] = rng.uniform(0.2, 2.0, n)
    x[:, 1:6] = rng.uniform(-0.3, 0.3, (n, 5))
    x[:, 6:9] = rng.uniform(-10, 10, (n, 3))
    x[:, 9:11] = rng.uniform(-0.5, 0.5, (n, 2))
    x[:, 11] = rng.uniform(-np.pi, np.pi, n)
    u = np.concatenate([rng.uniform(-0.35, 0.35, (n, 2)), rng.uniform(-100, 160, (n, 1)),
                        rng.uniform(-0.3, 0.3, (n, n_in - 3))], 1)
    return x, u


@pytest.fixture(scope="module")
def batched_model(params):
    from auvcli.config.sections.montecarlo import MonteCarloSection
    from auvcli.montecarlo.sampling import draw

    return compile_model(draw(params, MonteCarloSection(current_speed_max=0.3), n=64, seed=5).params)


@pytest.mark.parametrize("case", ["single-params", "batched-params", "shared-current", "no-current", "one-input",
                                  "five-inputs"])
def test_soa_equals_scalar_kernel(params, batched_model, case):
    from auvcli.vehicle.dynamics_numba import CompiledDerivative

    n = 64 if case == "batched-params" else 10_000
    rng = np.random.default_rng(11)
    x, u = _states(rng, n, 5 if case == "five-inputs" else 3)
    cur = {"no-current": None, "shared-current": np.array([0.2, -0.1, 0.05])}.get(case, rng.uniform(-0.4, 0.4, (n, 3)))
    if case == "one-input":
        u = u[0]
    m = batched_model if case == "batched-params" else compile_model(params)
    ref = CompiledDerivative(m)(x, u, cur)
    got = CompiledDerivative(m, soa=True)(x, u, cur)
    # analytic: both kernels run the same IEEE operations in the same order with the same sin / cos
    # (auvcli.vehicle.sincos, no fastmath): bit for bit, so a loop's bits do not depend on which one its batch takes
    np.testing.assert_array_equal(got, ref)
    assert np.abs(ref[:, :6]).max() > 1e-3, "test states must produce non-trivial accelerations"


@pytest.mark.parametrize("batched", [False, True], ids=["single-params", "batched-params"])
def test_soa_equals_scalar_rows_of_the_remus100(batched):
    # analytic: the REMUS 100's terms bound to the same two row templates (one mechanism for every registered
    # model): the same IEEE operations in the same order and the same sin / cos, so bit for bit
    from auvcli.config.scenario import load_config
    from auvcli.vehicle import models

    p = load_config(None).with_vehicle("remus100").vehicle.load()
    n = 256
    if batched:
        p = p.replace(cg=(0.0, 0.0, np.linspace(0.01, 0.05, n)))
    m = models.compile_model(p)
    rng = np.random.default_rng(13)
    x, u = _states(rng, n)
    cur = rng.uniform(-0.4, 0.4, (n, 3))
    ref = models.for_model(m).compiled(m)(x, u, cur)
    np.testing.assert_array_equal(models.for_model(m).compiled(m, soa=True)(x, u, cur), ref)
    # analytic: and the NumPy equations to rounding (the trig within 1 ulp)
    want = m.derivative(x, u, cur)
    np.testing.assert_allclose(ref, want, rtol=0, atol=1e-12 * np.abs(want).max())


def test_soa_equals_numpy_reference_and_out(params):
    # analytic: Model.derivative (NumPy, the reference) runs the same terms on arrays; out given in C order
    # is filled (a copy), out overlapping the states is not written through the noalias kernel.
    from auvcli.vehicle.dynamics_numba import CompiledDerivative

    rng = np.random.default_rng(12)
    x, u = _states(rng, 500)
    m = compile_model(params)
    ref = m.derivative(x, u)
    out = np.empty((500, 12))
    got = CompiledDerivative(m, soa=True)(x, u, None, out=out)
    assert got is out
    assert float(np.max(np.abs(got - ref) / np.abs(ref).max(axis=0))) < 1e-13
    xf = np.asfortranarray(x)
    res = CompiledDerivative(m, soa=True)(xf, u, None, out=xf)
    assert res is xf and float(np.max(np.abs(res - ref) / np.abs(ref).max(axis=0))) < 1e-13


def test_bad_batches_raise(params):
    from auvcli.vehicle.dynamics_numba import CompiledDerivative

    k = CompiledDerivative(compile_model(params), soa=True)
    with pytest.raises(ValueError, match="input batch"):
        k(np.zeros((4, 12)), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="shape"):
        k(np.zeros((4, 11)), np.zeros(3))
