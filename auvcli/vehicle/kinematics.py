"""Rigid-body kinematics: body-to-NED rotation and Euler-angle rates (zyx convention).

Source: Fossen (2021), *Handbook of Marine Craft Hydrodynamics and Motion Control*, ch. 2,
eqs. 2.18 and 2.29. Angles are in rad; all functions take a leading batch axis.

The one place of the kinematics: :func:`ned_from_body` (R v), :func:`body_from_ned` (R^T v) and
:func:`euler_rates` (T omega) are plain arithmetic on the sines and cosines of the angles, so the
same source runs on NumPy arrays (the NumPy derivative, the channels' water-relative velocity) and
inlined in numba kernels on scalars (:mod:`auvcli.vehicle.dynamics_numba`, the compiled loop);
the matrices below are for the checks.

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


def euler_trig(X, xr) -> tuple:
    """``(cf, sf, ct, st, cp, sp)``: cos and sin of phi, theta, psi of the state ``X[xr]`` (12 columns).

    ``X[xr, 9:12]`` are the angles; ``xr`` an int row (scalars) or ``Ellipsis`` (arrays).
    """
    return (np.cos(X[xr, 9]), np.sin(X[xr, 9]), np.cos(X[xr, 10]), np.sin(X[xr, 10]), np.cos(X[xr, 11]),
            np.sin(X[xr, 11]))


def ned_from_body(cf, sf, ct, st, cp, sp, u, v, w) -> tuple:
    """R_zyx v: the NED components of the body-frame vector (u, v, w) (Fossen 2021, eq. 2.18).

    Parameters
    ----------
    cf, sf, ct, st, cp, sp : float or ndarray
        cos and sin of phi, theta, psi.
    u, v, w : float or ndarray
        Body-frame components.

    Returns
    -------
    tuple of 3 float or ndarray
        North, east, down components.
    """
    return (cp * ct * u + (-sp * cf + cp * st * sf) * v + (sp * sf + cp * cf * st) * w,
            sp * ct * u + (cp * cf + sf * st * sp) * v + (-cp * sf + st * sp * cf) * w,
            -st * u + ct * sf * v + ct * cf * w)


def body_from_ned(cf, sf, ct, st, cp, sp, n, e, d) -> tuple:
    """R_zyx^T v: the body-frame components of the NED vector (n, e, d) (rows of R^T = columns of R).

    Parameters
    ----------
    cf, sf, ct, st, cp, sp : float or ndarray
        cos and sin of phi, theta, psi.
    n, e, d : float or ndarray
        North, east, down components.

    Returns
    -------
    tuple of 3 float or ndarray
        Surge, sway, heave components.
    """
    return (cp * ct * n + sp * ct * e - st * d,
            (-sp * cf + cp * st * sf) * n + (cp * cf + sf * st * sp) * e + ct * sf * d,
            (sp * sf + cp * cf * st) * n + (-cp * sf + st * sp * cf) * e + ct * cf * d)


def euler_rates(cf, sf, cts, st, p, q, r) -> tuple:
    """T_zyx omega: Euler-angle rates from the body rates (Fossen 2021, eq. 2.29).

    Parameters
    ----------
    cf, sf : float or ndarray
        cos and sin of phi.
    cts, st : float or ndarray
        cos of theta clipped away from 0 (see :func:`euler_rate_matrix`) and sin of theta.
    p, q, r : float or ndarray
        Body rates.

    Returns
    -------
    tuple of 3 float or ndarray
        phi_dot, theta_dot, psi_dot.
    """
    return p + (sf * q + cf * r) * st / cts, cf * q - sf * r, (sf * q + cf * r) / cts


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
    return safe_cos(np.cos(theta))


def safe_cos(ct: float | np.ndarray) -> float | np.ndarray:
    """``ct`` = cos(theta) with |ct| clipped to at least :data:`COS_THETA_MIN`, keeping its sign.

    Branch-free (arrays and, inlined in the numba kernels, scalars: one source).
    """
    return np.copysign(np.maximum(np.abs(ct), COS_THETA_MIN), ct)
