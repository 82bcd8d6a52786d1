"""Controller channels: map (t, x, references, own state) to the command of their input slot.

:class:`SlidingModeChannel` is the sliding-mode law on a single-input subsystem of n states
given by name (the yaw plane: ``("v", "r", "psi")`` on the rudder; a depth channel:
``("w", "q", "theta", "z")`` or ``("q", "theta", "z")`` on the stern plane). Per run, with
e_j = x_j - trim_j (minus the reference of a tracked state; angles wrapped to [-pi, pi)):

    sigma = S^T e,   delta = delta_trim - K^T e - k_i z + g sat(sigma / phi),   z_dot = e_tracked

with sat = tanh, sign, or 0 per run (``linear``: the boundary-free state-feedback baseline,
which with k_i is linear state feedback with an integrator). The gains are
:class:`FixedGains` or :class:`ScheduledGains` (interpolated in a measured state, normally the
surge speed u). Sums run left to right, ((S_0 e_0 + S_1 e_1) + S_2 e_2), so the fixed-gain yaw
channel reproduces the engine it replaced bit for bit; the scheduled gains keep the
``np.einsum`` contraction of the retired gain-scheduled loop (``sweep/closedloop.py``) for the
same reason (the sweep's schedule outputs stay byte-identical).

The gains are in :mod:`auvcli.simulate.blocks.gains` (re-exported here). The law's equations are
its kernel (:mod:`.kernels.control`), which both loops run (the NumPy loop through
:mod:`auvcli.simulate.adapter`).

:class:`FeedForward` copies a reference into a slot (e.g. the propeller speed of a ramp).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from auvcli.errors import UsageError
from auvcli.simulate.blocks.gains import FixedGains, GainsNow, ScheduledGains  # noqa: F401 - re-exported
from auvcli.simulate.kernel import Kernel
from auvcli.vehicle import kinematics

SWITCHING_MODES = ("tanh", "sign", "linear")
#: States whose error is wrapped to [-pi, pi).
ANGLE_STATES = frozenset({"phi", "theta", "psi"})
#: Reference tracked by a state unless the channel says otherwise.
DEFAULT_TRACKS = {"psi": "psi_d", "z": "z_d"}
_TWO_PI = 2.0 * math.pi


def body_current(x: np.ndarray, current_ned: np.ndarray, axis: int) -> np.ndarray:
    """Body-frame component ``axis`` (0 u, 1 v, 2 w) of a NED current, (R^T v_c)_axis, m/s.

    Parameters
    ----------
    x : ndarray, (B, 12)
        States (Euler angles in columns 9..11).
    current_ned : ndarray, (3,) or (B, 3)
    axis : int
    """
    c = np.asarray(current_ned, float)
    cf, sf = np.cos(x[:, 9]), np.sin(x[:, 9])
    ct, st = np.cos(x[:, 10]), np.sin(x[:, 10])
    cp, sp = np.cos(x[:, 11]), np.sin(x[:, 11])
    return kinematics.body_from_ned(cf, sf, ct, st, cp, sp, c[..., 0], c[..., 1], c[..., 2])[axis]


#: Signals of a channel ``<name>.<signal>``, in the order it writes them.
SIGNALS = ("error", "sigma", "sw", "gain", "cmd")


@dataclasses.dataclass
class _SmcState:
    idx: list
    refs: list
    wrap: list
    water: list
    integ: int | None
    sched: int | None
    current: np.ndarray | None
    series: object | None
    w_tanh: np.ndarray
    w_sign: np.ndarray
    flags: tuple


@dataclasses.dataclass(frozen=True)
class SlidingModeChannel:
    """Sliding-mode (or linear state-feedback) channel on an n-state single-input subsystem.

    Attributes
    ----------
    states : tuple of str
        Plant state names of the subsystem, in the order of the gains' columns.
    gains : FixedGains or ScheduledGains
    mode : ndarray of int, (B,)
        Index into :data:`SWITCHING_MODES` per run.
    ki : ndarray, (B,)
        Integrator gain on the tracked state's error (0: none).
    eta : ndarray, (B,)
        Reaching-law gain (for the metrics' bounds; not used by the law).
    slot : int
        Input slot commanded (0 rudder, 1 stern plane, 2 propeller).
    tracks : tuple of (str or None), optional
        Reference subtracted from each state's error (default: ``psi`` tracks ``psi_d``,
        ``z`` tracks ``z_d``, others none).
    water_relative : bool
        Subtract the body-frame ocean current from the velocity states u, v, w (the water-
        referenced velocity the linear design model is written in).
    name : str
        Prefix of the signals: ``<name>.error`` (tracked state's error), ``.sigma``, ``.sw``,
        ``.gain``.
    current_series : callable or None
        Time-varying current ``current_series(t) -> (B, 3)`` NED m/s for ``water_relative``
        (the plant's :attr:`SixDofPlant.current_series`); ``None``: the constant
        ``ctx.current_ned``.
    u_lower, u_upper : ndarray (B,) or None
        Actuator limits of the slot for anti-windup (``None``: the integrator always
        integrates). With limits, conditional integration: the integrator holds while the
        command is beyond a limit and the error would drive it further out
        (u < lower and -k_i e < 0, or u > upper and -k_i e > 0).
    """

    states: tuple[str, ...]
    gains: FixedGains | ScheduledGains
    mode: np.ndarray
    ki: np.ndarray
    eta: np.ndarray
    slot: int = 0
    tracks: tuple[str | None, ...] | None = None
    water_relative: bool = False
    name: str = "yaw"
    current_series: object | None = None
    u_lower: np.ndarray | None = None
    u_upper: np.ndarray | None = None

    @property
    def slots(self) -> tuple[int, ...]:
        """Input slots commanded."""
        return (self.slot,)

    def tracked(self) -> tuple[str | None, ...]:
        """Reference name per state (None: regulated to trim)."""
        return self.tracks if self.tracks is not None else tuple(DEFAULT_TRACKS.get(s) for s in self.states)

    def resolve(self, ctx, x0: np.ndarray) -> _SmcState:
        """The state names resolved on the plant and the modes' weights (packed into the kernel's record by
        :func:`auvcli.simulate.blocks.kernels.control.pack_smc`).

        Parameters
        ----------
        ctx : LoopContext
        x0 : ndarray, (B, nx)
        """
        tr = self.tracked()
        idx = [ctx.index(s) for s in self.states]
        tracked = [j for j, r in enumerate(tr) if r is not None]
        integ = tracked[-1] if tracked else None
        current = ctx.current_ned if self.water_relative else None
        series = self.current_series if self.water_relative else None
        water = [("u", "v", "w").index(s) if (current is not None or series is not None) and s in ("u", "v", "w")
                 else None for s in self.states]
        sched = ctx.index(self.gains.on) if isinstance(self.gains, ScheduledGains) else None
        w_tanh = (self.mode == 0).astype(float)
        w_sign = (self.mode == 1).astype(float)
        flags = (bool(w_tanh.any()), bool(w_sign.any()), bool(w_tanh.all()), bool(w_sign.all()),
                 bool(np.any(self.ki)))
        return _SmcState(idx, list(tr), [s in ANGLE_STATES for s in self.states], water, integ, sched, current,
                         series, w_tanh, w_sign, flags)

    def kernel(self, kctx) -> Kernel | None:
        """Compiled form (:func:`auvcli.simulate.blocks.kernels.control.pack_smc`); None for gains of
        another class or a time-varying current other than the plant's.

        Parameters
        ----------
        kctx : KernelContext
        """
        from auvcli.simulate.blocks.kernels.control import pack_smc

        if type(self.gains) not in (FixedGains, ScheduledGains):
            return None
        if self.water_relative and self.current_series is not None and self.current_series is not kctx.series:
            return None
        return pack_smc(self, kctx, type(self.gains) is FixedGains)


def state_feedback(states: tuple[str, ...], K: np.ndarray, u_trim: np.ndarray, trim: np.ndarray,
                   ki: np.ndarray | float = 0.0, *, slot: int = 0, tracks: tuple[str | None, ...] | None = None,
                   water_relative: bool = False, name: str = "yaw", current_series: object | None = None,
                   u_lower: np.ndarray | float | None = None,
                   u_upper: np.ndarray | float | None = None) -> SlidingModeChannel:
    """Linear state feedback with an integrator, u = u_trim - K e - k_i z (the ``linear`` mode).

    Parameters
    ----------
    states : tuple of str
    K : ndarray, (B, n)
    u_trim : ndarray, (B,)
    trim : ndarray, (B, n)
    ki : float or ndarray (B,)
    slot : int
    tracks : tuple of (str or None), optional
    water_relative : bool
    name : str
    current_series : callable or None
        Time-varying current for ``water_relative`` (see :class:`SlidingModeChannel`).
    u_lower, u_upper : float or ndarray (B,), optional
        Actuator limits for the conditional-integration anti-windup (None: none).

    Returns
    -------
    SlidingModeChannel
        With S = 0, g = 0 and every run in mode ``linear``.
    """
    K = np.asarray(K, float)
    B, n = K.shape
    lo = None if u_lower is None else np.broadcast_to(np.asarray(u_lower, float), (B,)).copy()
    hi = None if u_upper is None else np.broadcast_to(np.asarray(u_upper, float), (B,)).copy()
    gains = FixedGains(K, np.zeros((B, n)), np.zeros(B), np.ones(B), np.asarray(u_trim, float),
                       np.asarray(trim, float))
    return SlidingModeChannel(tuple(states), gains, np.full(B, SWITCHING_MODES.index("linear")),
                              np.broadcast_to(np.asarray(ki, float), (B,)).copy(), np.ones(B), slot, tracks,
                              water_relative, name, current_series, lo, hi)


@dataclasses.dataclass(frozen=True)
class FeedForward:
    """Copy a reference into an input slot (e.g. the propeller speed of a ramp).

    Attributes
    ----------
    slot : int
    reference : str
        Name of the reference copied.
    name : str
    """

    slot: int
    reference: str
    name: str = "feedforward"

    @property
    def slots(self) -> tuple[int, ...]:
        """Input slots commanded."""
        return (self.slot,)

    def kernel(self, kctx) -> Kernel:
        """Compiled form (see :mod:`auvcli.simulate.kernel`): the reference's slot and the input slot.

        Parameters
        ----------
        kctx : KernelContext
        """
        from auvcli.simulate.blocks.kernels.control import feedforward_step

        return Kernel((kctx.read_ref(self.reference), int(self.slot)), feedforward_step)


def current_sway(x: np.ndarray, current_ned: np.ndarray) -> np.ndarray:
    """Body-frame sway component of a NED current, (R^T v_c)_y, m/s, for states ``x`` (B, 12).

    Parameters
    ----------
    x : ndarray, (B, 12)
    current_ned : ndarray, (3,) or (B, 3)
    """
    return body_current(x, current_ned, 1)


def mode_index(switching, B: int) -> np.ndarray:
    """Switching-function names (one, or one per run) as indices into :data:`SWITCHING_MODES`.

    Parameters
    ----------
    switching : str or sequence of str
    B : int
        Number of runs.

    Raises
    ------
    UsageError
        Wrong count or unknown name.
    """
    sw = [switching] * B if isinstance(switching, str) else list(switching)
    if len(sw) != B:
        raise UsageError(f"switching: need {B} entries, got {len(sw)}")
    bad = [s for s in sw if s not in SWITCHING_MODES]
    if bad:
        raise UsageError(f"switching: value {bad[0]!r} not allowed: choose one of {', '.join(SWITCHING_MODES)}")
    return np.array([SWITCHING_MODES.index(s) for s in sw], dtype=np.int64)
