"""auvcli.control.placement.acker: Ackermann's formula with python-control's arithmetic."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from auvcli.control.placement import acker, ctrb


def _systems(n_sys: int = 40, seed: int = 7):
    rng = np.random.default_rng(seed)
    for k in range(n_sys):
        n = 2 + k % 4  # 2 .. 5 states
        A = rng.normal(size=(n, n)) * rng.uniform(0.05, 3.0)
        b = rng.normal(size=n)
        re = -rng.uniform(0.05, 2.0, size=n)
        poles = np.sort(re).astype(complex)
        if n >= 3 and k % 2:  # a conjugate pair
            poles[:2] = complex(re[0], 0.3), complex(re[0], -0.3)
        if k % 5 == 0:
            poles[-1] = 0.0  # the sliding-mode design places one pole at 0 (eq. 23)
        yield A, b, poles


def test_acker_is_python_controls_acker_bit_for_bit():
    """analytic: the same operations as control.statefbk.place_acker, so the same bits; over random
    2-5 state systems with real, complex-pair and zero poles."""
    control = pytest.importorskip("control")
    for A, b, poles in _systems():
        ours = acker(A, b, poles)
        ref = np.asarray(control.acker(A, b[:, None], poles), dtype=float).ravel()
        assert ours.shape == (A.shape[0],)
        assert np.array_equal(ours, ref), (A, b, poles)
        np.testing.assert_array_equal(ctrb(A, b), control.ctrb(A, b[:, None]))
    # the memory layouts the design passes (the linearisation's stacked A has strides (8, 16, 48):
    # each A[i] is Fortran-ordered). BLAS rounds differently on different layouts, so the bits
    # depend on the layout in python-control too; acker copies A as its _ssmatrix does and gives
    # python-control's bits for the same input, whatever the layout
    rng = np.random.default_rng(3)
    for n in (3, 4):
        As, bs = rng.normal(size=(20, n, n)), rng.normal(size=(20, n))
        strided = np.ascontiguousarray(As.transpose(2, 1, 0)).transpose(2, 1, 0)
        poles = [0.0, *(-0.4 - 0.01 * k for k in range(n - 1))]
        for i in range(20):
            for view in (strided[i], np.asfortranarray(As[i]), As[i]):
                ref = np.asarray(control.acker(view, bs[i][:, None], poles), dtype=float).ravel()
                assert np.array_equal(acker(view, bs[i], poles), ref), (n, i, view.strides)


def test_acker_places_the_poles():
    """analytic: eig(A - b K) are the requested poles (independent of python-control)."""
    for A, b, poles in _systems(seed=11):
        K = acker(A, b, poles)
        # the same characteristic polynomial (no pairing of the eigenvalues needed)
        got = np.poly(np.linalg.eigvals(A - np.outer(b, K)))
        want = np.real(np.poly(poles))
        np.testing.assert_allclose(np.real(got), want, rtol=1e-7, atol=1e-9 * (1.0 + np.abs(want).max()))


def test_acker_refuses_an_uncontrollable_pair():
    """analytic: b in an invariant subspace of A (here an eigenvector) is not controllable."""
    A = np.diag([-1.0, -2.0, -3.0])
    with pytest.raises(ValueError, match="not reachable"):
        acker(A, np.array([1.0, 0.0, 0.0]), [-1.0, -1.5, -2.0])
    with pytest.raises(ValueError, match="square"):
        acker(np.ones((2, 3)), np.ones(2), [-1.0, -2.0])


def test_the_designs_gains_are_python_controls():
    """analytic: the sliding-mode design (auvcli.control.smc.design, views into its stacked
    operating points) gives bit for bit control.acker's K at both speeds of the shipped paper
    config, so the reports did not change when python-control left the design path."""
    control = pytest.importorskip("control")
    from auvcli.config.scenario import load_config
    from auvcli.config.sections.design import design_spec
    from auvcli.control.smc import validate_poles
    from auvcli.paper.checks.reproduction import reproduce

    cfg = load_config(Path(__file__).resolve().parents[2] / "configs" / "paper.toml")
    spec = design_spec(cfg)
    law = reproduce(cfg.vehicle.load(), spec=spec).law
    p = validate_poles(spec.poles, law.A.shape[-1])
    for i in range(law.A.shape[0]):
        ref = np.asarray(control.acker(law.A[i], law.b[i][:, None], p), dtype=float).ravel() + 0.0
        assert np.array_equal(law.K[i], ref), i
