"""The actuator block: commands (B, 3) -> plant inputs at the RK4 stage times.

Per run and input slot (u = [rudder, stern_plane, propeller]):

1. saturation: the command is clipped to [lower, upper] (+-inf: none);
2. the clipped command c is held over the step; the actual position a(s), s in [0, h], is
   - without lag or rate limit: c (the input jumps at the sample);
   - first-order lag tau: ``c + (a_k - c) exp(-s / tau)`` (exact for a held c);
   - rate limit r (|a_dot| <= r), no lag: ``a_k + clip(c - a_k, -r s, r s)`` (exact);
   - both: a_dot = clip((c - a) / tau, -r, r), solved exactly: at the rate limit until
     |c - a| = r tau (time s_1 = (|c - a_k| - r tau) / r), then the exponential;
3. the stage inputs are a(0), a(h/2), a(h); a(h) is the next step's a_k.

Vehicle data has no rate limit today, so it is off by default (rate = inf).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from auvcli.simulate.kernel import Kernel, rows


@dataclasses.dataclass
class _ActState:
    a: np.ndarray
    lagged: np.ndarray
    ratel: np.ndarray
    has_lag: bool
    has_rate: bool
    e_half: np.ndarray
    e_full: np.ndarray
    h: float


@dataclasses.dataclass(frozen=True)
class Actuator:
    """Saturation, rate limit and first-order lag per input slot.

    Attributes
    ----------
    lower, upper : ndarray, (B, 3)
        Saturation limits (-inf / inf: none).
    rate : ndarray, (B, 3)
        Rate limit, units per s (inf: none).
    tau : ndarray, (B, 3)
        Lag time constant, s (0: none).
    """

    lower: np.ndarray
    upper: np.ndarray
    rate: np.ndarray
    tau: np.ndarray

    @staticmethod
    def ideal(B: int) -> Actuator:
        """No saturation, rate limit or lag on any slot.

        Parameters
        ----------
        B : int
        """
        return Actuator(np.full((B, 3), -np.inf), np.full((B, 3), np.inf), np.full((B, 3), np.inf),
                        np.zeros((B, 3)))

    def with_slot(self, slot: int, *, lower=None, upper=None, rate=None, tau=None) -> Actuator:
        """A copy with slot ``slot``'s limits replaced (scalars or (B,) arrays; None: keep).

        Parameters
        ----------
        slot : int
        lower, upper, rate, tau : float or ndarray (B,), optional
        """
        out = {}
        for name, val in (("lower", lower), ("upper", upper), ("rate", rate), ("tau", tau)):
            arr = np.array(getattr(self, name), float, copy=True)
            if val is not None:
                arr[:, slot] = val
            out[name] = arr
        return Actuator(**out)

    def start(self, ctx, u0: np.ndarray) -> _ActState:
        """The actual positions start at ``u0`` (B, 3) (the trim inputs).

        Parameters
        ----------
        ctx : LoopContext
        u0 : ndarray, (B, 3)
        """
        h = float(ctx.dt)
        lagged = self.tau > 0
        ratel = np.isfinite(self.rate)
        tau = np.where(lagged, self.tau, 1.0)
        e_half = np.where(lagged, np.exp(-0.5 * h / tau), 0.0)
        e_full = np.where(lagged, np.exp(-h / tau), 0.0)
        return _ActState(np.add(0.0, u0), lagged, ratel, bool(lagged.any()), bool(ratel.any()), e_half, e_full, h)

    def stages(self, cmd: np.ndarray, st: _ActState) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Inputs at t, t + h/2, t + h, and which commands were clipped (all (B, 3)).

        Parameters
        ----------
        cmd : ndarray, (B, 3)
            Commands held over the step.
        st : state from :meth:`start`
        """
        c = np.clip(cmd, self.lower, self.upper)
        saturated = c != cmd
        if not (st.has_lag or st.has_rate):
            return c, c, c, saturated
        a = st.a
        if not st.has_rate:
            u0 = np.where(st.lagged, a, c)
            uh = np.where(st.lagged, c + (a - c) * st.e_half, c)
            u1 = np.where(st.lagged, c + (a - c) * st.e_full, c)
            return u0, uh, u1, saturated
        h = st.h
        uh = self._position(a, c, 0.5 * h, st)
        u1 = self._position(a, c, h, st)
        return np.where(st.lagged | st.ratel, a, c), uh, u1, saturated

    def _position(self, a: np.ndarray, c: np.ndarray, s: float, st: _ActState) -> np.ndarray:
        """Exact actual position after s seconds of holding c, from a."""
        d = c - a
        tau = np.where(st.lagged, self.tau, 1.0)
        r = np.where(st.ratel, self.rate, 1.0)
        with np.errstate(over="ignore", invalid="ignore"):
            lag_only = c + (a - c) * np.exp(-s / tau)
            ramp = a + np.clip(d, -r * s, r * s)
            D, sg = np.abs(d), np.sign(d)
            s1 = np.maximum((D - r * tau) / r, 0.0)
            both = np.where(s <= s1, a + sg * r * s, c - sg * np.minimum(D, r * tau) * np.exp(-(s - s1) / tau))
        out = np.where(st.lagged, lag_only, c)
        out = np.where(st.ratel & ~st.lagged, ramp, out)
        return np.where(st.ratel & st.lagged, both, out)

    def kernel(self, kctx) -> Kernel:
        """Compiled form (see :mod:`auvcli.simulate.kernel`): limits (B, 4, 3) (lower, upper, rate, tau),
        lag factors over h/2 and h (B, 2, 3), positions (B, 3) (the state, from the trim inputs).

        Parameters
        ----------
        kctx : KernelContext
        """
        from auvcli.simulate.blocks.kernels.actuator import actuator_advance, actuator_step

        B = kctx.B
        st = self.start(kctx.loop_context(), kctx.u_hold)
        lim = np.ascontiguousarray(np.stack([rows(self.lower, B, (3,)), rows(self.upper, B, (3,)),
                                             rows(self.rate, B, (3,)), rows(self.tau, B, (3,))], 1))
        ex = np.ascontiguousarray(np.stack([rows(st.e_half, B, (3,)), rows(st.e_full, B, (3,))], 1))
        return Kernel((lim, ex, rows(st.a, B, (3,)).copy()), actuator_step, actuator_advance)

    def advance(self, st: _ActState, u1: np.ndarray) -> None:
        """The position at the end of the step becomes the next a_k.

        Parameters
        ----------
        st : state from :meth:`start`
        u1 : ndarray, (B, 3)
        """
        if st.has_lag or st.has_rate:
            st.a = u1
