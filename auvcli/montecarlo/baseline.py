"""The linear baseline of the yaw Monte Carlo: state feedback with a heading integrator, poles placed
on the nominal yaw model (:mod:`auvcli.montecarlo.run`, step 5)."""

from __future__ import annotations

import numpy as np


def baseline_gains(A: np.ndarray, b: np.ndarray, poles: tuple[float, ...]) -> tuple[np.ndarray, float]:
    """Gains (K_lin (3,), k_i) of the linear baseline placing the 4 poles of the augmented yaw model.

    Parameters
    ----------
    A, b : ndarray, (3, 3) and (3,)
        Yaw-plane model (v, r, psi; rudder).
    poles : 4 floats
        Closed-loop poles of ``[[A - b K, -b k_i], [e_psi, 0]]``, 1/s.
    """
    from scipy.signal import place_poles

    Aa = np.zeros((4, 4))
    Aa[:3, :3] = A
    Aa[3, 2] = 1.0
    ba = np.concatenate([b, [0.0]])[:, None]
    g = place_poles(Aa, ba, np.asarray(poles, float)).gain_matrix[0]
    return g[:3].copy(), float(g[3])
