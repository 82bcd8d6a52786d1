"""The branch-free sin / cos of auvcli.vehicle.sincos against NumPy's (the C library's) over a range."""

from __future__ import annotations

import numpy as np
import pytest

numba = pytest.importorskip("numba")


@pytest.fixture(scope="module")
def sincos_many():
    from auvcli.vehicle.dynamics_numba import numpy_with_sincos

    npx = numpy_with_sincos()  # as the SoA rows inline it (the scalar rows call it: the same operations)

    @numba.njit
    def run(x, s, c):
        for i in range(x.shape[0]):
            s[i] = npx.sin(x[i])
            c[i] = npx.cos(x[i])

    def f(x):
        s = np.empty_like(x)
        c = np.empty_like(x)
        run(x, s, c)
        return s, c
    return f


def _ulp_err(got, ref):
    return float(np.max(np.abs(got - ref) / np.spacing(np.abs(ref))))


@pytest.mark.parametrize("half_range", [np.pi / 4, 4.0, 1e3, 1e5])
def test_within_one_ulp_of_numpy(sincos_many, half_range):
    # published: fdlibm's kernels (FreeBSD k_sin.c / k_cos.c, polynomial error < 2^-58) after a 3-part
    # Cody-Waite reduction are within 1 ulp of the correctly rounded value; np.sin / np.cos (glibc) are
    # correctly rounded in practice, so the two differ by at most 1 ulp (the bound the module documents).
    x = np.random.default_rng(0).uniform(-half_range, half_range, 200_000)
    s, c = sincos_many(x)
    assert _ulp_err(s, np.sin(x)) <= 1.0
    assert _ulp_err(c, np.cos(x)) <= 1.0


def test_quadrants_and_special_values(sincos_many):
    # analytic: sin(k pi/2) and cos(k pi/2) cycle 0, 1, 0, -1 (to the rounding of k pi/2); odd / even
    # symmetry is exact (the reduction is odd in x); NaN and inf give NaN as np.sin.
    k = np.arange(-8, 9, dtype=float)
    s, c = sincos_many(k * (np.pi / 2))
    np.testing.assert_allclose(s, np.round(np.sin(k * np.pi / 2)), atol=1e-15)
    np.testing.assert_allclose(c, np.round(np.cos(k * np.pi / 2)), atol=1e-15)
    x = np.random.default_rng(1).uniform(0, 10, 1000)
    sp, cp = sincos_many(x)
    sn, cn = sincos_many(-x)
    assert np.array_equal(sp, -sn) and np.array_equal(cp, cn)
    sb, cb = sincos_many(np.array([np.nan, np.inf, -np.inf]))
    assert np.isnan(sb).all() and np.isnan(cb).all()
