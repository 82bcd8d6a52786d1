"""PID-type baseline autopilots by pole placement: heading (rudder), pitch (stern plane), depth outer loop.

The baseline the sliding-mode autopilots are compared with on a mission (issue 15). Each inner
loop is linear state feedback plus an integrator of the tracked state's error, placed with
Ackermann's formula (:func:`auvcli.control.placement.acker`, python-control's ``acker``
arithmetic) on the integrator-augmented linear model

    d/dt [x; xi] = [[A, 0], [c^T, 0]] [x; xi] + [b; 0] u,    u = -K x - k_i xi,   xi' = c^T x

(x the error from trim / reference, c selects the tracked state), so the closed-loop matrix
[[A - b K, -b k_i], [c^T, 0]] has exactly the requested poles. States the tracked one does not see (the
REMUS 100's sway: :mod:`auvcli.control.passenger`) get gain 0 and keep their own modes, which stand in for
the fastest requested poles; the others are placed on the remaining states. On the yaw model [v, r, psi]
this is a PID on the heading error (P = K_psi, D through the yaw rate K_r, I = k_i) with a
sway feedback K_v that pole placement on the 3-state model needs; on the diving model [q,
theta] (the reduced Healey-Lienard form with z dropped, :meth:`LinearModel.dive_reduced`) a PID
on the pitch error (P = K_theta, D = K_q, I = k_i).

Depth outer loop: theta_d = clip(k_z (z - z_d), -theta_max, theta_max) with z down. With the
pitch loop ideal (theta = theta_d) and w ~ 0, z' = -U sin(theta) ~ -U theta, so the linear
outer pole is at -U k_z; :func:`depth_outer_loop` sets k_z = omega_z / U with omega_z the
slowest inner pole's real part divided by ``separation`` (a time-scale separation, 5 by
default).

The gains plug into the engine's linear state-feedback channel
(``auvcli.simulate.blocks.control.state_feedback(states, K, u_trim, trim, ki)``, whose law
is u = u_trim - K e - k_i z with z' = the tracked state's error — the same convention).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from auvcli.control import passenger
from auvcli.errors import InfeasibleError, UsageError


@dataclasses.dataclass(frozen=True)
class IntegralStateFeedback:
    """u = -K x - k_i xi, xi' = x[tracked], placed on S linear models.

    Attributes
    ----------
    states : tuple of str
        Names of the model's states (x).
    tracked : str
        State whose error is integrated (and which follows the reference).
    K : ndarray, (S, n)
        State gains.
    ki : ndarray, (S,)
        Integral gain.
    poles : ndarray, (n + 1,)
        The placed closed-loop poles (complex).
    A_cl : ndarray, (S, n + 1, n + 1)
        Closed-loop matrix of the augmented model.
    speed : ndarray, (S,)
        Trim speed of each model, m/s (NaN when unknown).
    passengers : tuple of str
        States the tracked one does not see (gain 0, their modes left as they are;
        :mod:`auvcli.control.passenger`).
    """

    states: tuple[str, ...]
    tracked: str
    K: np.ndarray
    ki: np.ndarray
    poles: np.ndarray
    A_cl: np.ndarray
    speed: np.ndarray
    passengers: tuple[str, ...] = ()

    def pid(self, i: int = 0) -> dict[str, float]:
        """The gains of model ``i`` by name: ``k_<state>`` for every state and ``k_i``.

        Parameters
        ----------
        i : int

        Returns
        -------
        dict of str -> float
        """
        out = {f"k_{s}": float(k) for s, k in zip(self.states, self.K[i], strict=True)}
        out["k_i"] = float(self.ki[i])
        return out

    def closed_loop_poles(self) -> np.ndarray:
        """Eigenvalues of every closed-loop matrix, (S, n + 1), sorted by real then imaginary part."""
        ev = np.linalg.eigvals(self.A_cl)
        return np.sort_complex(ev)


def place_with_integrator(A: np.ndarray, b: np.ndarray, poles: Sequence[complex], tracked: int | str,
                          states: Sequence[str] | None = None, speed: np.ndarray | float | None = None,
                          ) -> IntegralStateFeedback:
    """State feedback + integral action placing the n + 1 augmented poles (batched over models).

    Parameters
    ----------
    A : ndarray, (S, n, n) or (n, n)
    b : ndarray, (S, n) or (n,) or (S, n, 1)
    poles : sequence of complex, length n + 1
        Closed-loop poles (left half plane; complex ones in conjugate pairs).
    tracked : int or str
        Index (or name, with ``states``) of the state whose error is integrated.
    states : sequence of str, optional
        State names (default ``x0, x1, ...``).
    speed : float or ndarray (S,), optional
        Trim speeds (for messages and the result).

    Returns
    -------
    IntegralStateFeedback

    Raises
    ------
    UsageError
        Wrong number of poles, a pole not in the open left half plane, or unpaired complex poles.
    InfeasibleError
        The augmented model is not controllable at some speed.
    """
    A = np.asarray(A, float)
    b = np.asarray(b, float)
    if A.ndim == 2:
        A = A[None]
    if b.ndim == 3:
        b = b[..., 0]
    if b.ndim == 1:
        b = b[None]
    S, n, _ = A.shape
    names = tuple(states) if states is not None else tuple(f"x{j}" for j in range(n))
    j = names.index(tracked) if isinstance(tracked, str) else int(tracked)
    p = np.asarray(poles, dtype=complex).ravel()
    if p.size != n + 1:
        raise UsageError(f"poles: expected {n + 1} (the {n} states plus the integrator), got {p.size}")
    if np.any(p.real >= 0):
        raise UsageError(f"poles: every pole must have a negative real part, got {p.tolist()}")
    if not np.allclose(np.sort_complex(p), np.sort_complex(p.conj())):
        raise UsageError(f"poles: complex poles must come in conjugate pairs, got {p.tolist()}")
    sp = np.full(S, np.nan) if speed is None else np.broadcast_to(np.asarray(speed, float), (S,)).copy()
    Aa = np.zeros((S, n + 1, n + 1))
    Aa[:, :n, :n] = A
    Aa[:, n, j] = 1.0
    ba = np.concatenate([b, np.zeros((S, 1))], axis=1)
    from auvcli.control.placement import acker, ctrb  # python-control's arithmetic without its ~2 s import

    cut = passenger.split(Aa, (n,))  # states the integral (hence the tracked state) does not see
    kept = None if cut is None else passenger.placed_poles(p, len(cut.passengers))
    f = list(range(n + 1)) if kept is None else list(cut.feed)
    Af, bf, pf = Aa[:, f][:, :, f], ba[:, f], (p if kept is None else kept)
    Ka = np.empty((S, len(f)))
    for i in range(S):  # one tiny placement per operating point (not a hot path)
        rank = np.linalg.matrix_rank(ctrb(Af[i], bf[i]))
        if rank < len(f):
            raise InfeasibleError(f"PID placement at {sp[i]:g} m/s impossible: the integrator-augmented model "
                                  f"is not controllable (rank {rank} < {len(f)})")
        Ka[i] = acker(Af[i], bf[i], pf)
    if kept is not None:  # passengers: gain 0 there (auvcli.control.passenger), their modes left as they are
        Ka = passenger.embed(Ka, f, n + 1)
    A_cl = Aa - ba[:, :, None] * Ka[:, None, :]
    pas = () if kept is None else tuple(names[i] for i in cut.passengers)
    return IntegralStateFeedback(names, names[j], Ka[:, :n].copy(), Ka[:, n].copy(), p, A_cl, sp, pas)


def heading_pid(lm, poles: Sequence[complex]) -> IntegralStateFeedback:
    """Heading autopilot (rudder) on the yaw model [v, r, psi] of a :class:`auvcli.linearize.LinearModel`.

    Parameters
    ----------
    lm : LinearModel
        A model holding the yaw states (a full model or its :meth:`yaw` subsystem).
    poles : sequence of complex, length 4
        Poles of [v, r, psi, integral of the heading error].

    Returns
    -------
    IntegralStateFeedback
    """
    yaw = lm.yaw() if tuple(lm.states) != ("v", "r", "psi") else lm
    return place_with_integrator(yaw.A, yaw.B[..., 0], poles, "psi", yaw.states, yaw.speed)


def pitch_pid(lm, poles: Sequence[complex]) -> IntegralStateFeedback:
    """Pitch autopilot (stern plane) on the reduced diving model [q, theta] (z and w dropped).

    Parameters
    ----------
    lm : LinearModel
        A full, diving ([w, q, theta, z]) or reduced diving ([q, theta, z]) model.
    poles : sequence of complex, length 3
        Poles of [q, theta, integral of the pitch error].

    Returns
    -------
    IntegralStateFeedback
    """
    red = lm if tuple(lm.states) == ("q", "theta", "z") else lm.dive_reduced()
    qt = red.subsystem(("q", "theta"), red.inputs)
    return place_with_integrator(qt.A, qt.B[..., 0], poles, "theta", qt.states, qt.speed)


@dataclasses.dataclass(frozen=True)
class DepthOuterLoop:
    """theta_d = clip(k_z (z - z_d), -theta_max, theta_max) (z down, theta nose-up positive).

    Attributes
    ----------
    k_z : ndarray, (S,)
        Gain, rad/m.
    theta_max : float
        Pitch command limit, rad.
    bandwidth : ndarray, (S,)
        Linear outer pole magnitude U k_z, rad/s.
    """

    k_z: np.ndarray
    theta_max: float
    bandwidth: np.ndarray

    def pitch_reference(self, z: np.ndarray, z_d: np.ndarray) -> np.ndarray:
        """Pitch command from the depth error.

        Parameters
        ----------
        z, z_d : ndarray, (S,) or broadcastable
            Depth and its reference, m (down).

        Returns
        -------
        ndarray
            theta_d, rad.
        """
        return np.clip(self.k_z * (np.asarray(z) - np.asarray(z_d)), -self.theta_max, self.theta_max)


def depth_outer_loop(pitch: IntegralStateFeedback, speed: np.ndarray | float | None = None, *,
                     separation: float = 5.0, theta_max: float = np.radians(20.0)) -> DepthOuterLoop:
    """Depth loop a factor ``separation`` slower than the slowest pole of the pitch loop.

    Parameters
    ----------
    pitch : IntegralStateFeedback
        The inner pitch loop.
    speed : float or ndarray (S,), optional
        Forward speed U, m/s (default the pitch models' trim speeds).
    separation : float
        omega_z = min |Re(inner poles)| / separation (> 1).
    theta_max : float
        Pitch command limit, rad.

    Returns
    -------
    DepthOuterLoop
    """
    if not separation > 1.0:
        raise UsageError(f"separation: must be > 1, got {separation!r}")
    U = pitch.speed if speed is None else np.broadcast_to(np.asarray(speed, float), pitch.speed.shape)
    if not np.all(np.isfinite(U)) or np.any(U <= 0):
        raise UsageError(f"speed: the depth loop needs a forward speed > 0 m/s, got {np.asarray(U).tolist()}")
    omega = np.min(np.abs(pitch.poles.real)) / separation
    return DepthOuterLoop(np.full(U.shape, omega) / U, float(theta_max), np.full(U.shape, omega))
