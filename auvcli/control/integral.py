"""The integral pole of an integral sliding mode, checked against the plane's surface with the integral held.

The ``ismc`` design (:func:`auvcli.control.laws.design_law`) places the plane's poles and the integral pole
p_I on the model augmented with z, the integral of the tracked error (psi or z), and takes the surface
sigma = S_p^T e + s_z z (:func:`auvcli.control.smc.design`). The channel *holds* z in the reaching phase
(|sigma| >= 3 phi) and while a fin is at its limit (:mod:`auvcli.simulate.blocks.laws`): then sigma is
S_p^T e plus a constant, and the motion the surface leaves free is the zero dynamics of the plane's
sigma_p = S_p^T x, the zeros of

    S_p^T (sI - A)^{-1} b,

i.e. the eigenvalues of the equivalent-control matrix A_eq = (I - b S_p^T / (S_p^T b)) A on the subspace
S_p^T x = 0 (:func:`held_zeros`; S_p^T b = S^T b_a != 0, so sigma_p has relative degree one). With z free
the zero dynamics are the requested poles; with z held they are not, and they can be unstable.

Why a plane's passengers are left out (derivation): on a yaw plane (v, r, psi) whose yaw moment does not
depend on sway (a_rv = 0: the REMUS 100, A[r, v] = 2e-21) the sway mode a_v = A[v, v] is unobservable from
r and psi. Designed on all of (v, r, psi, z), with G_r = b_r / (s - a_rr), G_psi = G_r / s, the numerators
of sigma (denominators s^2 (s - a_v)(s - a_rr) and s (s - a_v)(s - a_rr)) obey
N_a(s) = s N_p(s) + s_z b_r (s - a_v). With N_a(s) = (S^T b) prod_i (s - p_i) over the three non-zero poles
(p_I one of them), P = prod_i |p_i|:

    N_p(0) = N_a'(0) + N_a(0) / a_v = (S^T b) P (sum_i 1 / |p_i| - 1 / |a_v|),

and N_p is quadratic with leading coefficient S^T b, so the product of the held zeros is
P (sum_i 1 / |p_i| - 1 / |a_v|): one zero is real and positive when 1 / |a_v| > sum_i 1 / |p_i|, a sway
mode slower than the harmonic sum of the poles asked (a_v = -0.052 1/s, poles -0.41, -0.42, p_I = -0.17:
held zeros -1.21 and +0.21 1/s; the surface's heading weight opposes the rudder's yaw moment and with z held
the switching term turns the heading away). Such a plane is therefore designed on its feeding states only
(:mod:`auvcli.control.passenger`: K and S are 0 at v, the sway mode left where it is); a passenger's mode
is then a held zero of the surface (S_P = 0 leaves it free) that the law neither moves nor sees, so
:func:`held_margin` takes the held zeros on the states the law acts on. Counted, it would re-place p_I at
the passenger mode (the corrected REMUS 100: -0.0006 1/s, and the balance boundary layer
eta / |p_I| = 84.6, a law that never switches).

The rule (:func:`integral_pole`): keep the requested p_I when every held zero z_j satisfies

    max_j Re z_j <= p_I                                                       (held-surface condition)

(with the integral held the plane settles no slower than the integral asks); otherwise re-place p_I at
the fastest pole between 0 and the requested one that satisfies it (bisection: as p_I -> 0 the surface
tends to the ``smc`` one, whose zeros are the requested poles). The NPS AUV II's planes satisfy it at the
example mission's poles (yaw: -0.28 <= -0.17, depth: -0.38 <= -0.1), so their designs are unchanged, bit
for bit; so does the REMUS 100's yaw plane on (r, psi) (held zero -S_psi / S_r = -1.38 <= -0.40 paced).
"""

from __future__ import annotations

import numpy as np

from auvcli.errors import InfeasibleError

#: Bisection steps of the re-placement (relative precision 2^-48 of the requested pole).
STEPS = 48


def held_zeros(A: np.ndarray, b: np.ndarray, S_p: np.ndarray) -> np.ndarray:
    """Zeros of S_p^T (sI - A)^{-1} b: the plane's zero dynamics on sigma with the integral held.

    Parameters
    ----------
    A : ndarray, (N, n, n)
        The plane model (without the integral).
    b : ndarray, (N, n)
        Its input column.
    S_p : ndarray, (N, n)
        The plane part of the surface (S^T b != 0).

    Returns
    -------
    ndarray, (N, n - 1), complex
        The eigenvalues of A_eq = (I - b S_p^T / (S_p^T b)) A restricted to S_p^T x = 0.
    """
    A, b, S_p = (np.asarray(a, float) for a in (A, b, S_p))
    n = b.shape[-1]
    Aeq = (np.eye(n) - b[..., :, None] * S_p[..., None, :] / np.einsum("...i,...i->...", S_p, b)[..., None, None]) @ A
    W = np.swapaxes(np.linalg.svd(S_p[..., None, :])[2][..., 1:, :], -1, -2)  # basis of S_p^T x = 0 (A_eq maps into it)
    return np.linalg.eigvals(np.swapaxes(W, -1, -2) @ Aeq @ W)


def held_margin(law, n: int) -> float:
    """max Re(held zeros) - p_I over the operating points of an ``ismc`` design (<= 0: the condition holds).

    Parameters
    ----------
    law : SlidingModeLaw
        The design on the augmented model (its last pole the integral pole p_I).
    n : int
        States of the plane (without the integral); its passengers (``law.passengers``) are left out.
    """
    pas = getattr(law, "passengers", ())  # a passenger's mode is a held zero the law leaves as it is: not counted
    f = [i for i in range(n) if not pas or law.states[i] not in pas]
    z = held_zeros(law.A[:, f][:, :, f], law.b[:, f], law.S[:, f])
    return float(np.max(z.real) - float(law.poles[-1]))


def integral_pole(design_with, asked: float, n: int) -> tuple[float, object]:
    """The integral pole the ``ismc`` design uses and that design (module docstring: the rule).

    Parameters
    ----------
    design_with : callable
        p_I -> the design on the augmented model with the integral pole p_I (a DesignResult).
    asked : float
        The requested p_I (< 0).
    n : int
        States of the plane.

    Returns
    -------
    (float, DesignResult)
        ``asked`` and its design when the held-surface condition holds (the same object, untouched),
        else the re-placed pole and its design.

    Raises
    ------
    InfeasibleError
        (exit 3) If no integral pole in (0, |p_I|] satisfies the condition.
    """
    d = design_with(asked)
    if held_margin(d.law, n) <= 0.0:
        return asked, d
    lo, hi, best = 0.0, 1.0, None  # fractions of the asked pole: hi fails
    for _ in range(STEPS):
        mid = 0.5 * (lo + hi)
        dm = design_with(asked * mid)
        if held_margin(dm.law, n) <= 0.0:
            lo, best = mid, dm
        else:
            hi = mid
    if best is None:
        raise InfeasibleError(f"law ismc: no integral pole in (0, {-asked:g}] 1/s keeps the plane's surface with "
                              "the integral held minimum-phase and no slower than the pole (auvcli.control.integral)")
    return asked * lo, best
