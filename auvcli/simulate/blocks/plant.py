"""Plant blocks: the right-hand side the engine's RK4 integrates, with its environment.

:class:`SixDofPlant`
    The 6-DOF model ``x_dot = f(x, u, current) + [M^-1 (0, Y_d, 0, 0, 0, N_d), 0]`` (the
    derivative plus the acceleration of the sway/yaw disturbance), on the backend chosen by
    :func:`auvcli.vehicle.plant.plant_derivative` (NumPy reference or numba kernel).
:class:`LinearPlant`
    A law's own linear single-input model ``x_dot = A x + b (u_slot - u_trim) + M_sub^-1 f_d``
    in deviation coordinates (the yaw plane: states v - v_trim, r, psi; used for comparisons).

Both evaluate the disturbance once per stage time (``force(t)`` is cached on t).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from auvcli.simulate.kernel import NOT_COMPILED, Kernel, rows
from auvcli.simulate.scenario import DisturbanceBatch
from auvcli.vehicle.dynamics import STATE_NAMES, Model
from auvcli.vehicle.plant import plant_derivative


class _Force:
    """The disturbance at t, each stage time evaluated once."""

    def __init__(self, dist: DisturbanceBatch | None) -> None:
        self._dist = dist
        self._t: float | None = None
        self._f = None

    def __call__(self, t: float) -> np.ndarray | None:
        if self._dist is None:
            return None
        if self._t != t:
            self._t, self._f = t, self._dist.force(t)
        return self._f


def _active(dist: DisturbanceBatch | None) -> DisturbanceBatch | None:
    return None if dist is None or dist.is_zero else dist


def _mass_columns(model: Model, B: int) -> np.ndarray:
    M_inv = np.broadcast_to(model.M_inv, (B, 6, 6)) if model.M_inv.ndim == 3 else model.M_inv
    return M_inv[..., :, [1, 5]]  # (6, 2) or (B, 6, 2): acceleration per unit (Y, N)


class _Current:
    """A time-varying current at t, each stage time evaluated once."""

    def __init__(self, series) -> None:
        self._series = series
        self._t: float | None = None
        self._c = None

    def __call__(self, t: float) -> np.ndarray:
        if self._t != t:
            self._t, self._c = t, np.ascontiguousarray(self._series(t), dtype=float)
        return self._c


_PACKED: list = []  # (model, packed arrays), the few most recent (packing is most of a short run's set-up)


def _packed(model: Model) -> tuple:
    """The model's ``pack`` (:func:`auvcli.vehicle.dynamics_numba.pack` for the NPS AUV II), remembered for
    the last few models."""
    from auvcli.vehicle.models import for_model

    for m, packed in _PACKED:
        if m is model:
            return packed
    packed = for_model(model).pack(model)
    _PACKED.insert(0, (model, packed))
    del _PACKED[4:]
    return packed


def release_packed() -> None:
    """Forget the remembered packed models (a batch study calls it after each chunk: the chunk's models go)."""
    _PACKED.clear()


def _grid(series, B: int):
    """``(ned (K, B, 3), dt)`` of a current series on a time grid (``interpolation == "linear"``: linear
    in time on t_j = j dt between its ``ned`` values, clamped to the grid), None for any other series."""
    if series is None or getattr(series, "interpolation", None) != "linear":
        return None
    ned = np.asarray(getattr(series, "ned", None), dtype=float)
    dt = float(getattr(series, "dt", 0.0))
    if ned.ndim != 3 or ned.shape[2] != 3 or ned.shape[0] < 1 or ned.shape[1] not in (1, B) or not dt > 0:
        return None
    return np.ascontiguousarray(np.broadcast_to(ned, (ned.shape[0], B, 3))), dt


#: Smallest batch whose loop runs the model's SoA derivative (if its entry's ``loop_soa``; a group of 8 lanes,
#: :data:`auvcli.simulate.compiled.LANES`): a smaller one (``simulate``: one vehicle) runs the scalar rows and
#: compiles nothing more on a first run. Both evaluate the same operations and trig, so the bits do not depend on
#: the batch (tested).
SOA_MIN_BATCH = 8


@dataclasses.dataclass
class _SixDofStage:
    rhs: object
    current: np.ndarray | None
    force: _Force
    name: str
    series: _Current | None = None

    def f(self, x: np.ndarray, u: np.ndarray, t: float) -> np.ndarray:
        if self.series is not None:
            return self.rhs(x, u, self.series(t), self.force(t))
        return self.rhs(x, u, self.current, self.force(t))


@dataclasses.dataclass(frozen=True)
class SixDofPlant:
    """The nonlinear 6-DOF model with an ocean current and a sway/yaw disturbance.

    Attributes
    ----------
    model : Model
        Compiled model (single or batched parameters).
    current_ned : ndarray (B, 3) or None
        Constant ocean current, NED m/s (None or zeros: still water).
    disturbance : DisturbanceBatch or None
        Sway force / yaw moment of each run.
    backend : {"auto", "numpy", "numba"}
        Plant derivative backend.
    state_names : tuple of str
        The 12 state names.
    current_series : callable or None
        Time-varying current ``current_series(t) -> (B, 3)`` NED m/s (e.g. a
        :class:`auvcli.mission.current.CurrentSeries`), evaluated at every RK4 stage time (once
        per distinct time); replaces ``current_ned`` in the derivative when given. The
        derivative treats the current as irrotational and quasi-steady at each stage (the
        d/dt of the current's added-mass term is neglected: the Gauss-Markov currents change
        by ~1e-4 m/s^2). ``None`` keeps the constant-current path unchanged (bit for bit).
    """

    model: Model
    current_ned: np.ndarray | None = None
    disturbance: DisturbanceBatch | None = None
    backend: str = "auto"
    state_names: tuple[str, ...] = STATE_NAMES
    current_series: object | None = None

    def start(self, ctx) -> _SixDofStage:
        """Bind the right-hand side for ``ctx.B`` runs.

        Parameters
        ----------
        ctx : LoopContext
        """
        dist = _active(self.disturbance)
        Mc = _mass_columns(self.model, ctx.B) if dist is not None else None
        rhs = plant_derivative(self.model, ctx.B, self.backend, Mc)
        cur = self.current_ned
        if cur is not None and not np.any(cur):
            cur = None
        series = _Current(self.current_series) if self.current_series is not None else None
        return _SixDofStage(rhs, cur, _Force(dist), getattr(rhs, "name", self.backend), series)

    def kernel(self, kctx) -> Kernel | str | None:
        """Compiled form (see :mod:`auvcli.simulate.kernel`): NOT_COMPILED for the NumPy backend; None for
        parameters with more than one batch axis or a time-varying current that is not a linear grid.

        Data: the packed model (:func:`auvcli.vehicle.dynamics_numba.pack`, the force groups), the
        current (constant (B, 3) or the grid, linear in time, clamped) and the disturbance (bias,
        step, amplitude (B, 2 each), start, omega, phase).

        Parameters
        ----------
        kctx : KernelContext
        """
        if self.backend == "numpy":
            return NOT_COMPILED
        if len(self.model.batch_shape) > 1:
            return None
        from auvcli.simulate.blocks.kernels import plant as kp
        from auvcli.vehicle.models import for_model

        B = kctx.B
        grid = _grid(self.current_series, B)
        if self.current_series is not None and grid is None:
            return None
        C, XS, Minv, MA = _packed(self.model)
        m = self.model
        cur = self.current_ned
        if cur is not None and not np.any(cur):
            cur = None
        pcur = np.zeros((B, 3)) if cur is None else rows(cur, B, (3,))
        ser, ser_dt = grid if grid is not None else (np.zeros((1, B, 3)), 1.0)
        dist = _active(self.disturbance)
        if dist is not None:
            dpar = np.ascontiguousarray(np.concatenate([
                rows(dist.bias, B, (2,)), rows(dist.step, B, (2,)), rows(dist.amp, B, (2,)),
                rows(dist.start, B)[:, None], rows(dist.omega, B)[:, None], rows(dist.phase, B)[:, None]], 1))
        else:
            dpar = np.zeros((B, 9))
        flags = np.array([m.hydrodynamics, m.hydrostatics, m.controls, grid is not None or cur is not None,
                          grid is not None, dist is not None, dist is not None and bool(np.any(dist.amp))], np.bool_)
        kctx.force = dist is not None
        kctx.series = self.current_series
        entry = for_model(m)
        soa, scalar = (getattr(kp, name) for name in entry.loop_kernels)  # the model's RK4-stage kernels
        if B >= SOA_MIN_BATCH and entry.loop_soa:  # the SoA rows across the group
            from auvcli.vehicle.dynamics_soa import pack_soa, static

            cfg = static(XS.shape[1], (int(C.shape[0] > 1), 1, 1), (flags[3], flags[0], flags[1], flags[2]))
            deriv, model = soa, pack_soa(C, XS, Minv, MA)
            kctx.lanes_contiguous = True
        else:  # a small batch (or a model whose SoA rows do not pay): the scalar rows, one vehicle at a time
            deriv, cfg, model = scalar, np.zeros(1, np.int64), (C, XS, Minv, MA)
        return Kernel((flags, pcur, ser, float(ser_dt), dpar), kp.sixdof_at, deriv,
                      advance_data=(model, flags, cfg))


@dataclasses.dataclass
class _LinearStage:
    A: np.ndarray
    b: np.ndarray
    u_trim: np.ndarray
    slot: int
    Mlin: np.ndarray | None
    force: _Force
    name: str = "linear"

    def f(self, x: np.ndarray, u: np.ndarray, t: float) -> np.ndarray:
        out = np.matmul(self.A, x[:, :, None])[:, :, 0]
        out += self.b * (u[:, self.slot] - self.u_trim)[:, None]
        fd = self.force(t)
        if fd is not None:
            out[:, :2] += fd[:, 0, None] * self.Mlin[..., :, 0] + fd[:, 1, None] * self.Mlin[..., :, 1]
        return out


@dataclasses.dataclass(frozen=True)
class LinearPlant:
    """A linear single-input model in deviation coordinates (the law's design model).

    Attributes
    ----------
    A : ndarray, (B, n, n)
    b : ndarray, (B, n)
    u_trim : ndarray, (B,)
        Trim input of ``slot`` (the model's input is u_slot - u_trim).
    state_names : tuple of str
        Names of the n states (e.g. ``("v", "r", "psi")``).
    slot : int
        Input slot driving the model.
    model : Model, optional
        Full model: its M^-1 rows v, r map a sway/yaw disturbance onto the first two states
        (the yaw plane); needed only with a disturbance.
    disturbance : DisturbanceBatch or None
    """

    A: np.ndarray
    b: np.ndarray
    u_trim: np.ndarray
    state_names: tuple[str, ...] = ("v", "r", "psi")
    slot: int = 0
    model: Model | None = None
    disturbance: DisturbanceBatch | None = None
    current_ned: None = None

    def start(self, ctx) -> _LinearStage:
        """Bind the right-hand side for ``ctx.B`` runs.

        Parameters
        ----------
        ctx : LoopContext
        """
        dist = _active(self.disturbance)
        Mlin = _mass_columns(self.model, ctx.B)[..., [1, 5], :] if dist is not None else None
        return _LinearStage(self.A, self.b, self.u_trim, self.slot, Mlin, _Force(dist))
