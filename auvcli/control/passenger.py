"""Passenger states: states of a plane model that the tracked state does not see, designed around, not on.

A plane model x' = A x + b u tracks one state (psi, z; an integral of one, ``int_*``). Write i <- j when
A[i, j] != 0 (j moves i). The *feeding* set F is the tracked state and every state from which a chain
i <- j <- ... reaches it; the others are the passengers P. By construction A[F, P] = 0 (a passenger that
moved a state of F would itself feed the tracked state), so with the states ordered (F, P)

    A = [[A_FF, 0], [A_PF, A_PP]],   b = [b_F; b_P],

the tracked state obeys the F rows alone: what the passengers do never reaches it. The REMUS 100's yaw
plane is one (A[r, v] = 0: no Munk moment, and the rudder's yaw moment does not depend on sway; A[psi, v] =
0): its sway v is a passenger of the heading, F = (r, psi). The NPS AUV II's is not (its Munk moment
N_v != 0), nor is any diving plane here (theta and q feed z).

Why not place every pole on the full plane: a feedback K = [K_F, K_P] with K_P != 0 is the only way to move
the passenger modes eig(A_PP), and it feeds them into the fin, so the heading then depends on a state that
physics keeps out of it. Its cost grows as the passenger mode a_P nears 0 (the corrected REMUS 100 at 1.5
m/s: a_v = A[v, v] = -0.0006 1/s): on [v, r, psi] the sliding variable's transfer function from the rudder
has the numerator constant -S_psi b_r a_v = (S^T b) prod_i |p_i| (the requested poles p_i are its zeros),
so S^T b -> 0 and the switching gain g = -eta / (S^T b) -> inf (27.6 rad there: chattering at the fin
limit), and the heading PID on [v, r, psi, int psi] needs k_v = 1.3e4 rad s/m.

The rule: when every passenger mode is stable (Re eig(A_PP) < 0 at every operating point), design on
(A_FF, b_F) and set K_P = 0 (S_P = 0 for a sliding surface). The closed loop is then block triangular,

    A - b K = [[A_FF - b_F K_F, 0], [A_PF - b_P K_F, A_PP]],

so its poles are those placed on F plus the passenger modes, left where they are, and a surface S = [S_F; 0]
with S_F^T (A_FF - b_F K_F) = 0 satisfies S^T (A - b K) = 0 on the full plane (the column P of S^T A_c is
S_F^T A_FP = 0): the law is the same law on the full states, with zeros at the passengers. F holds n_F of
the n states, so n_F of the n requested poles are placed: :func:`placed_poles` keeps the pole at 0 (the
sliding direction) and drops the n_P *fastest* others (conjugate pairs together), so the passenger modes
stand in for them. Dropping the fastest gives the smallest gains: every coefficient of prod (s - p_i)
grows with each |p_i|, and the gains on F are linear in the differences between these coefficients and
the open loop's (Ackermann), which are positive when the request is no slower than the plane (the pace,
:mod:`auvcli.control.pace`). A passenger mode that is unstable, or a drop that would split a conjugate
pair, keeps the full design.

The split rests on the structure, not on the passenger's value: the REMUS 100's A[r, v] is 0 at every
sway (its linearisation at v = 0.3 m/s too), while its a_v = -0.0006 1/s is the small-signal value at v = 0
only (the quadratic cross-flow drag gives a_v = -4.2 |v| 1/s in flight: -0.42 1/s at v = 0.1 m/s), so a
gain that hinges on a_v (the full design's g ~ 1 / a_v) is as fragile as that value.
Where no state is a passenger (the NPS AUV II, every diving plane) nothing changes, bit for bit.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

#: |A[i, j]| at or below this fraction of max |A| counts as 0 (a numerical linearisation's 1e-21).
STRUCTURAL_RTOL = 1e-12
#: Names of tracked states; an integral state ``int_<name>`` is tracked too.
TRACKED = ("psi", "z")


@dataclasses.dataclass(frozen=True)
class Split:
    """A plane's feeding states and passengers (module docstring).

    Attributes
    ----------
    feed : tuple of int
        Indices of the feeding states F, in the model's order.
    passengers : tuple of int
        Indices of the passenger states P.
    modes : ndarray, (N, n_P), complex
        The passenger modes eig(A_PP) per operating point (all with Re < 0).
    """

    feed: tuple[int, ...]
    passengers: tuple[int, ...]
    modes: np.ndarray


def tracked_of(states: Sequence[str]) -> tuple[int, ...]:
    """Indices of the tracked states (``psi``, ``z`` and ``int_*``) among ``states``."""
    return tuple(i for i, s in enumerate(states) if s in TRACKED or s.startswith("int_"))


def split(A: np.ndarray, tracked: Sequence[int]) -> Split | None:
    """The feeding / passenger split of plane models A (N, n, n) for the ``tracked`` states.

    Parameters
    ----------
    A : ndarray, (N, n, n)
        State matrices of the operating points (a state is a passenger only when it is one at every point).
    tracked : sequence of int
        Indices of the tracked states.

    Returns
    -------
    Split or None
        None when there is no passenger, no tracked state, or a passenger mode with Re >= 0 at some point
        (then the full design applies).
    """
    A = np.asarray(A, float)
    if not len(tracked):
        return None
    scale = np.max(np.abs(A), axis=(-2, -1), keepdims=True)
    moves = np.any(np.abs(A) > STRUCTURAL_RTOL * scale, axis=0)  # moves[i, j]: j moves i at some point
    feed = set(int(i) for i in tracked)
    grow = True
    while grow:  # the states that reach a tracked one through a chain of non-zero entries
        new = {j for i in feed for j in np.flatnonzero(moves[i])} - feed
        grow = bool(new)
        feed |= new
    n = A.shape[-1]
    pas = tuple(j for j in range(n) if j not in feed)
    if not pas:
        return None
    modes = np.linalg.eigvals(A[:, pas][:, :, pas])
    if np.any(modes.real >= 0):
        return None
    return Split(tuple(sorted(feed)), pas, modes)


def placed_poles(poles: Sequence[complex], n_passengers: int) -> np.ndarray | None:
    """The requested poles without the ``n_passengers`` fastest non-zero ones (module docstring).

    Parameters
    ----------
    poles : sequence of complex
        The requested poles (the plane's n).
    n_passengers : int
        n_P.

    Returns
    -------
    ndarray or None
        The n - n_P poles to place on the feeding states, in the requested order (real when the request is
        real); None when dropping the fastest would split a conjugate pair.
    """
    p = np.asarray(poles)
    nz = [i for i in range(p.size) if abs(complex(p[i])) > 1e-12]
    order = sorted(nz, key=lambda i: (-abs(complex(p[i])), complex(p[i]).imag))
    drop = set(order[:n_passengers])
    kept = p[[i for i in range(p.size) if i not in drop]]
    kc = np.asarray(kept, complex)
    if len(drop) < n_passengers or not np.allclose(np.sort_complex(kc), np.sort_complex(kc.conj())):
        return None
    return kept


def embed(K_F: np.ndarray, feed: Sequence[int], n: int) -> np.ndarray:
    """Rows (N, n_F) on the feeding states as rows (N, n) on every state, 0 at the passengers."""
    out = np.zeros((K_F.shape[0], n))
    out[:, list(feed)] = K_F
    return out
