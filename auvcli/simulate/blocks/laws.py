"""The sliding-mode laws beyond the boundary layer as one channel block: integral and super-twisting.

:class:`SlidingLawChannel` is a :class:`~auvcli.simulate.blocks.control.SlidingModeChannel` (``base``:
states, surface S, gain K, trims, tracked references, water-relative velocities, fin limits) with
one of two laws on its sliding variable. Per run, with e the channel's errors (as the base) and z
its integrator (z_0 = 0, z_{k+1} = z_k + e_tracked,k h, held while the command is beyond a fin limit
and the integrator pushes it further out; ismc: its push on u is (g s_z / phi - k_z) e_tracked, the
law's slope in z inside the boundary layer, and z is also held in the reaching phase, |sigma| >= 3 phi,
where the switching term is saturated and an integral would only wind up):

``ismc`` (integral sliding mode; the surface of the design model augmented with z)
    sigma = S^T e + s_z z,   u = u_trim - K^T e - k_z z + g sat(sigma / phi)

    (K, k_z) and (S, s_z) are the Ackermann gain and the surface of the augmented model
    [A 0; c^T 0], [b; 0] (c selects the tracked state), so at an equilibrium z_dot = e_tracked = 0:
    no offset under a constant disturbance.
``sta`` (super-twisting, Levant 1993), sigma = S^T e. In continuous time

        u = u_trim - K^T e - (k1 |sigma|^(1/2) sign(sigma) - v) / (S^T b),   v_dot = -k2 sign(sigma)

    so that on the design model (S^T A_c = 0) sigma_dot = -k1 |sigma|^(1/2) sign(sigma) + v + Delta(t),
    Delta the matched disturbance in sigma units; with |Delta_dot| <= L and the gains of
    :func:`auvcli.control.laws.sta_gains`, sigma = sigma_dot = 0 in finite time. Sampled every h,
    the law is discretised implicitly (backward Euler; Brogliato, Polyakov & Efimov 2020, "The
    implicit discretization of the super-twisting sliding-mode control algorithm", IEEE TAC 65(8)),
    which removes the numerical chattering of the explicit form (measured on the example mission:
    rudder total variation 63 rad explicit): with p = sigma_k + h v_k,

        |p| <= h^2 k2:  sigma~ = 0,   s = p / (h^2 k2)
        else:           s = sign(p),  sigma~ = s w^2,  w = (-h k1 + (h^2 k1^2 + 4 (|p| - h^2 k2))^(1/2)) / 2
        u_k = u_trim - K^T e_k + (sigma~ - sigma_k) / (h S^T b),   v_{k+1} = v_k - h k2 s

    i.e. the continuous law evaluated at the predicted next sigma~ = sigma_k + h (-k1 |sigma~|^(1/2)
    sign(sigma~) + v_{k+1}) (v_0 = 0; v held like z at a fin limit). As h -> 0 it is the law above.

The signals are the base's: ``<name>.error``, ``.sigma`` (the law's sigma), ``.sw`` (ismc: sat;
sta: v), ``.gain``, ``.cmd``. The equations are the kernel :func:`.kernels.laws.law_step`.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from auvcli.simulate.blocks.control import SlidingModeChannel
from auvcli.simulate.kernel import Kernel, rows

#: Laws of the channel (the value of ``law``, or of each run's entry; ``smc``: the base's own sign /
#: tanh law, for a batch that mixes laws per run).
CHANNEL_LAWS = ("ismc", "sta", "smc")


@dataclasses.dataclass(frozen=True)
class SlidingLawChannel:
    """Integral or super-twisting sliding-mode law on a single-input subsystem (module docstring).

    Attributes
    ----------
    base : SlidingModeChannel
        Surface, gains, trims, tracked references, limits; its ``ki`` is k_z (ismc; 0 for sta).
    law : str or tuple of str
        ``"ismc"``, ``"sta"`` (every run), or one of :data:`CHANNEL_LAWS` per run.
    surface_ki : ndarray, (B,)
        s_z, weight of the integrator in sigma (ismc).
    k1, k2 : ndarray, (B,)
        Super-twisting gains, sigma^(1/2)/s and sigma/s^2 (sta).
    inv_sb : ndarray, (B,)
        1 / (S^T b) of the design model, input per sigma / s (sta).
    """

    base: SlidingModeChannel
    law: str | tuple[str, ...]
    surface_ki: np.ndarray
    k1: np.ndarray
    k2: np.ndarray
    inv_sb: np.ndarray

    def __post_init__(self) -> None:
        bad = [x for x in ((self.law,) if isinstance(self.law, str) else self.law) if x not in CHANNEL_LAWS]
        if bad:
            from auvcli.errors import UsageError

            raise UsageError(f"law: value {bad[0]!r} not allowed for a SlidingLawChannel: choose one of "
                             f"{', '.join(CHANNEL_LAWS)}")

    @property
    def name(self) -> str:
        """Prefix of the signals (the base's)."""
        return self.base.name

    @property
    def slots(self) -> tuple[int, ...]:
        """Input slots commanded."""
        return self.base.slots

    @property
    def mode(self) -> np.ndarray:
        """The base's switching function per run (index into ``SWITCHING_MODES``; ``tanh`` under ismc / sta)."""
        return self.base.mode

    @property
    def eta(self) -> np.ndarray:
        """The base's reaching-law gain per run (for the metrics' bounds)."""
        return self.base.eta

    def kernel(self, kctx) -> Kernel | None:
        """Compiled form: the base's record plus the law's ``lw`` (:mod:`.kernels.laws`); None where the
        base has none.

        Parameters
        ----------
        kctx : KernelContext
        """
        from auvcli.simulate.blocks.kernels.laws import ISMC, SMC, STA, law_step

        k = self.base.kernel(kctx)
        if k is None:
            return None
        B = kctx.B
        lw = np.zeros((B, 6))
        code = {"ismc": ISMC, "sta": STA, "smc": SMC}
        lw[:, 0] = code[self.law] if isinstance(self.law, str) else [code[x] for x in self.law]
        lw[:, 1] = rows(self.surface_ki, B)
        lw[:, 2] = rows(self.k1, B)
        lw[:, 3] = rows(self.k2, B)
        lw[:, 4] = rows(self.inv_sb, B)
        return Kernel((*k.data[:4], lw), law_step)  # the base's record, its smc ``lw`` replaced by the law's
