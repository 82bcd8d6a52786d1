"""Scenario profiles of the closed-loop simulation: course commands, disturbances, currents.

Everything here is plain data turned into padded arrays with a leading batch axis ``B``, so
that the engine evaluates every scenario's reference and disturbance with a few vectorised
operations per step (no per-scenario Python loop).

- Course command: piecewise constant heading, a list of ``(time_s, heading)`` entries (the
  reference before the first entry is the initial heading).
- Disturbance: a bounded sway force ``Y_d`` (N) and yaw moment ``N_d`` (N m) acting on the
  vehicle, ``f(t) = bias + step * [t >= start] + amplitude * sin(omega t + phase)``, which
  covers the ``constant``, ``step`` and ``sinusoid`` kinds (and sums of them).
- Its equivalent yaw-plane ``Delta f``: the acceleration it produces in the (v, r, psi)
  state space, ``Delta f = [M_vr^-1 (Y_d, N_d), 0]`` with ``M_vr`` the sway/yaw block of the
  mass matrix (rigid body + added mass), to compare with the bound of eq. 22.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

# the per-run profiles a config reads are in their own module (reading [simulation] loads no batch)
from auvcli.simulate.profiles import DISTURBANCE_KINDS, CourseProfile, DisturbanceProfile

__all__ = ["DISTURBANCE_KINDS", "CourseBatch", "CourseProfile", "DisturbanceBatch", "DisturbanceProfile",
           "course_batch", "delta_f_norm", "disturbance_batch", "wrap_angle", "yaw_block_inverse"]


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Wrap angles (rad) to [-pi, pi)."""
    return np.remainder(np.asarray(a, float) + math.pi, 2.0 * math.pi) - math.pi


@dataclasses.dataclass(frozen=True)
class CourseBatch:
    """Course commands of B runs as padded arrays.

    Attributes
    ----------
    times : ndarray, (B, K)
        Change times, s; padded with +inf.
    headings : ndarray, (B, K + 1)
        Column 0: the reference before the first change (the initial heading); column j:
        the reference after change j.
    last_change : ndarray, (B,)
        Time of the last change (0 when there is none), s.
    last_step : ndarray, (B,)
        Size of the last change (wrapped), rad.
    """

    times: np.ndarray
    headings: np.ndarray
    last_change: np.ndarray
    last_step: np.ndarray

    def reference(self, t: float) -> np.ndarray:
        """Commanded heading of each run at time ``t`` (rad), shape (B,)."""
        n = np.count_nonzero(self.times <= t, axis=-1)
        return np.take_along_axis(self.headings, n[:, None], axis=-1)[:, 0]


def course_batch(profiles: Sequence[CourseProfile], initial_heading: np.ndarray) -> CourseBatch:
    """Pack per-run course profiles into a :class:`CourseBatch`.

    Parameters
    ----------
    profiles : sequence of CourseProfile, length B
    initial_heading : array_like, (B,)
        Initial vehicle heading (rad), also the reference before the first change.
    """
    B = len(profiles)
    psi0 = np.broadcast_to(np.asarray(initial_heading, float), (B,))
    K = max(1, max(len(p.times_s) for p in profiles))
    times = np.full((B, K), np.inf)
    head = np.empty((B, K + 1))
    last_change = np.zeros(B)
    last_step = np.zeros(B)
    for i, p in enumerate(profiles):  # setup only, not in the time loop
        n = len(p.times_s)
        times[i, :n] = p.times_s
        seq = np.concatenate([[psi0[i]], p.headings_rad])
        head[i, : n + 1] = seq
        head[i, n + 1:] = seq[-1]
        if n:
            last_change[i] = p.times_s[-1]
            last_step[i] = wrap_angle(seq[-1] - seq[-2])
    return CourseBatch(times, head, last_change, last_step)


@dataclasses.dataclass(frozen=True)
class DisturbanceBatch:
    """Disturbance forces of B runs: ``f(t) = bias + step [t >= start] + amp sin(omega t + phase)``.

    Columns are (sway force N, yaw moment N m).
    """

    bias: np.ndarray
    step: np.ndarray
    start: np.ndarray
    amp: np.ndarray
    omega: np.ndarray
    phase: np.ndarray

    @property
    def is_zero(self) -> bool:
        """True when no run has any disturbance."""
        return not (np.any(self.bias) or np.any(self.step) or np.any(self.amp))

    def force(self, t: float) -> np.ndarray:
        """(Y_d, N_d) of every run at time ``t``, shape (B, 2)."""
        f = self.bias + self.step * (t >= self.start)[:, None]
        if self._has_sin:
            f = f + self.amp * np.sin(self.omega * t + self.phase)[:, None]
        return f

    @property
    def _has_sin(self) -> bool:
        return bool(np.any(self.amp))


def disturbance_batch(profiles: Sequence[DisturbanceProfile]) -> DisturbanceBatch:
    """Pack per-run disturbance profiles into a :class:`DisturbanceBatch`."""
    B = len(profiles)
    bias, step, amp = np.zeros((B, 2)), np.zeros((B, 2)), np.zeros((B, 2))
    start, omega, phase = np.zeros(B), np.zeros(B), np.zeros(B)
    for i, p in enumerate(profiles):
        f = (p.sway_force_N, p.yaw_moment_Nm)
        if p.kind == "constant":
            bias[i] = f
        elif p.kind == "step":
            step[i] = f
            start[i] = p.start_s
        elif p.kind == "sinusoid":
            amp[i] = f
            omega[i] = 2.0 * math.pi / p.period_s
            phase[i] = p.phase_rad
    return DisturbanceBatch(bias, step, start, amp, omega, phase)


def yaw_block_inverse(M: np.ndarray) -> np.ndarray:
    """Inverse of the sway/yaw block of the mass matrix, ``M[[v, r]][:, [v, r]]^-1``.

    Parameters
    ----------
    M : ndarray, (..., 6, 6)
        Mass matrix M_RB + M_A.

    Returns
    -------
    ndarray, (..., 2, 2)
    """
    blk = np.asarray(M)[..., [1, 5], :][..., :, [1, 5]]
    return np.linalg.inv(blk)


def delta_f_norm(force: np.ndarray, M: np.ndarray) -> np.ndarray:
    """Equivalent yaw-plane ``||Delta f||`` of disturbance forces (the acceleration they produce).

    Parameters
    ----------
    force : ndarray, (..., 2)
        (sway force N, yaw moment N m).
    M : ndarray, (6, 6) or (..., 6, 6)
        Mass matrix, broadcastable against ``force``.

    Returns
    -------
    ndarray, (...)
        ``|| M_vr^-1 f ||`` in (m/s^2, rad/s^2) — the units of eq. 22's Delta f.
    """
    Mi = yaw_block_inverse(M)
    acc = np.einsum("...ij,...j->...i", Mi, np.asarray(force, float))
    return np.linalg.norm(acc, axis=-1)
