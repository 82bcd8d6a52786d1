"""Rigid-body kinematics: body-to-NED rotation and Euler-angle rates (zyx convention).

Source: Fossen (2021), *Handbook of Marine Craft Hydrodynamics and Motion Control*, ch. 2,
eqs. 2.18 and 2.29. Angles are in rad; all functions take a leading batch axis.

Note
----
The paper's eq. 5 prints a ``J_2`` that is the *inverse* mapping (Euler rates -> body rates,
``[p q r] = J_2 [phi_dot theta_dot psi_dot]``), not the body-to-Euler-rate mapping it claims.
The correct ``T(phi, theta)`` is implemented here; the report flags eq. 5.
"""

from __future__ import annotations

import numpy as np

#: |cos(theta)| is clipped to this value in :func:`euler_rate_matrix` (theta -> +-90 deg).
COS_THETA_MIN = 1e-9


def rotation_matrix(phi: np.ndarray, theta: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """R_zyx(phi, theta, psi): body-frame vectors to NED, shape ``(..., 3, 3)``."""
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    return np.stack(
        [
            np.stack([cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st], -1),
            np.stack([sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf], -1),
            np.stack([-st, ct * sf, ct * cf], -1),
        ],
        -2,
    )


def euler_rate_matrix(phi: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """T_zyx(phi, theta): body rates [p q r] to Euler-angle rates, shape ``(..., 3, 3)``.

    Singular at theta = +-90 deg; there cos(theta) is clipped to ``COS_THETA_MIN`` (keeping
    its sign), so the result stays finite but meaningless there. The yaw-plane manoeuvres of
    this project stay near theta = 0; a run that reached the singularity would show up as a
    non-finite or wildly growing state, which the simulation engine reports.
    """
    cf, sf = np.cos(phi), np.sin(phi)
    ct = _safe_cos(theta)
    st = np.sin(theta)
    tt = st / ct
    one, zero = np.ones_like(cf * ct), np.zeros_like(cf * ct)
    return np.stack(
        [
            np.stack([one, sf * tt, cf * tt], -1),
            np.stack([zero, cf, -sf], -1),
            np.stack([zero, sf / ct, cf / ct], -1),
        ],
        -2,
    )


def paper_eq5_j2(phi: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """The ``J_2`` matrix exactly as printed in the paper's eq. 5 (for the consistency check)."""
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    one, zero = np.ones_like(cf * ct), np.zeros_like(cf * ct)
    return np.stack(
        [
            np.stack([one, zero, -st], -1),
            np.stack([zero, cf, sf * ct], -1),
            np.stack([zero, -sf, cf * ct], -1),
        ],
        -2,
    )


def _safe_cos(theta: np.ndarray) -> np.ndarray:
    ct = np.cos(theta)
    return np.where(np.abs(ct) < COS_THETA_MIN, np.where(ct < 0, -COS_THETA_MIN, COS_THETA_MIN), ct)
