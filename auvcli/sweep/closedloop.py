"""Closed-loop 6-DOF simulation whose sliding-mode gains depend on the measured surge speed.

EXTENSION of the project's engine (:mod:`auvcli.simulate.engine`), kept separate because
that engine holds one fixed law and a fixed propeller per run, while the gain-scheduled law
needs K, S, the switching gain, phi and the trim offsets re-evaluated at every step from
the current u, and the manoeuvre ramps the propeller. A fixed law is the special case of a
one-point table, so the same loop runs the fixed design it is compared with.

It reuses the engine's pieces rather than copying them: the vehicle model
(:meth:`Model.derivative`), the course command (:class:`~auvcli.simulate.scenario.CourseBatch`),
the streaming metrics (:class:`~auvcli.simulate.metrics.StreamingMetrics`, same definitions
as ``auvcli simulate``) and its angle wrap. Per step, like the engine: error state
(v - v_trim, r, wrap(psi - psi_d)), delta = delta_trim - K x_err + g tanh(sigma / phi) (or
sign), clipped at the fin limit, held over one classical RK4 step. All R runs advance
together as one (R, 12) array. Not supported here (use the engine): actuator lag,
disturbances, currents.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from auvcli.control.smc import SlidingModeLaw
from auvcli.errors import UsageError
from auvcli.simulate.engine import SimulationDiverged, rk4_step
from auvcli.simulate.metrics import StreamingMetrics
from auvcli.simulate.scenario import CourseBatch, wrap_angle
from auvcli.vehicle.dynamics import Model


@dataclasses.dataclass(frozen=True)
class GainTable:
    """Sliding-mode gains tabulated against surge speed, for a batch of R runs.

    Between grid points the gains are interpolated linearly in u; outside the grid they are
    held at the end values (no extrapolation). A one-point grid is a fixed design.

    Attributes
    ----------
    grid : ndarray, (G,)
        Strictly increasing design speeds, m/s.
    K, S : ndarray, (R, G, 3)
        State-feedback gain and sliding surface at each grid speed.
    gain : ndarray, (R, G)
        Switching gain g = -eta / (S^T b), rad.
    phi : ndarray, (R, G)
        Boundary-layer thickness.
    rudder_trim, v_trim : ndarray, (R, G)
        Trim rudder (rad) and trim sway speed (m/s), the operating point the error state
        and the command are measured from.
    """

    grid: np.ndarray
    K: np.ndarray
    S: np.ndarray
    gain: np.ndarray
    phi: np.ndarray
    rudder_trim: np.ndarray
    v_trim: np.ndarray

    def __len__(self) -> int:
        return self.K.shape[0]

    @staticmethod
    def fixed(law: SlidingModeLaw, rudder_trim: np.ndarray, v_trim: np.ndarray) -> GainTable:
        """One fixed law per run (run i uses law i), as a one-point table."""
        N = len(law)
        return GainTable(np.array([0.0]), law.K[:, None, :].copy(), law.S[:, None, :].copy(),
                         law.switching_gain[:, None].copy(), law.phi[:, None].copy(),
                         np.asarray(rudder_trim, float).reshape(N, 1).copy(),
                         np.asarray(v_trim, float).reshape(N, 1).copy())

    @staticmethod
    def scheduled(law: SlidingModeLaw, rudder_trim: np.ndarray, v_trim: np.ndarray) -> GainTable:
        """One run whose gains interpolate across all laws of ``law`` (in speed order)."""
        order = np.argsort(law.speed)
        sp = law.speed[order]
        if len(sp) < 2 or np.any(np.diff(sp) <= 0):
            raise UsageError("gain scheduling needs at least two distinct design speeds")
        return GainTable(sp, law.K[order][None], law.S[order][None], law.switching_gain[order][None],
                         law.phi[order][None], np.asarray(rudder_trim, float)[order][None],
                         np.asarray(v_trim, float)[order][None])

    @staticmethod
    def concat(tables: list[GainTable]) -> GainTable:
        """Stack tables of several runs on a common grid (one-point tables are tiled)."""
        grids = [t.grid for t in tables if len(t.grid) > 1]
        grid = grids[0] if grids else tables[0].grid
        if any(not np.array_equal(g, grid) for g in grids):
            raise ValueError("tables with different multi-point grids cannot be stacked")
        G = len(grid)

        def tile(a):
            return a if a.shape[1] == G else np.repeat(a, G, axis=1)

        f = dataclasses.fields(GainTable)[1:]
        return GainTable(grid, *[np.concatenate([tile(getattr(t, x.name)) for t in tables], 0) for x in f])

    def at(self, u: np.ndarray) -> tuple[np.ndarray, ...]:
        """Gains at surge speeds ``u`` (R,): K (R, 3), S (R, 3), gain, phi, rudder_trim, v_trim (R,)."""
        G = len(self.grid)
        rows = np.arange(len(self))
        if G == 1:
            return (self.K[:, 0], self.S[:, 0], self.gain[:, 0], self.phi[:, 0],
                    self.rudder_trim[:, 0], self.v_trim[:, 0])
        uc = np.clip(np.where(np.isfinite(u), u, self.grid[0]), self.grid[0], self.grid[-1])
        i = np.clip(np.searchsorted(self.grid, uc, side="right") - 1, 0, G - 2)
        w = (uc - self.grid[i]) / (self.grid[i + 1] - self.grid[i])

        def lerp(a):
            lo, hi = a[rows, i], a[rows, i + 1]
            ww = w if a.ndim == 2 else w[:, None]
            return lo + ww * (hi - lo)

        return (lerp(self.K), lerp(self.S), lerp(self.gain), lerp(self.phi),
                lerp(self.rudder_trim), lerp(self.v_trim))


@dataclasses.dataclass(frozen=True)
class TableRun:
    """Traces and metrics of R runs.

    Attributes
    ----------
    t : ndarray (n,)
        Sample times, s.
    state : ndarray (n, R, 12)
    course : ndarray (n, R)
        Commanded course, rad.
    rudder : ndarray (n, R)
        Rudder applied (saturated), rad.
    gain : ndarray (n, R)
        Switching gain in use, rad.
    propeller : ndarray (n, R)
        Propeller speed applied, rad/s.
    metrics : dict of ndarray (R,)
        :data:`auvcli.simulate.metrics.METRIC_KEYS` plus ``rms_heading_error_deg`` (whole run).
    """

    t: np.ndarray
    state: np.ndarray
    course: np.ndarray
    rudder: np.ndarray
    gain: np.ndarray
    propeller: np.ndarray
    metrics: dict


def simulate_table(
    model: Model,
    table: GainTable,
    x0: np.ndarray,
    stern_plane: np.ndarray,
    propeller: Callable[[float], np.ndarray],
    course: CourseBatch,
    *,
    duration: float,
    dt: float,
    eta: np.ndarray,
    switching: str = "tanh",
    settling_band: float = np.radians(0.5),
) -> TableRun:
    """Simulate R runs of the nonlinear model under speed-dependent sliding-mode gains.

    Parameters
    ----------
    model : Model
        Compiled model of one vehicle.
    table : GainTable
        Gains of the R runs.
    x0 : ndarray (R, 12)
        Initial states.
    stern_plane : ndarray (R,)
        Stern plane held constant (trim), rad.
    propeller : callable
        ``propeller(t) -> (R,)`` propeller command, rad/s (clipped to the propeller limit).
    course : CourseBatch
        Course commands (from :func:`auvcli.simulate.scenario.course_batch`).
    duration, dt : float
        Length and RK4 step, s.
    eta : ndarray (R,)
        Reaching gain per run (for the reaching-time bound of the metrics).
    switching : {"tanh", "sign"}
    settling_band : float
        Heading band of the settling time, rad.

    Returns
    -------
    TableRun

    Raises
    ------
    SimulationDiverged
        If the state becomes non-finite.
    """
    if not (dt > 0 and duration > 0):
        raise UsageError("duration and dt must be > 0")
    if switching not in ("tanh", "sign"):
        raise UsageError(f"switching: value {switching!r} not allowed: choose tanh or sign")
    p = model.params
    fin, nmax = float(p.fin_limit), float(p.propeller_limit)
    n_steps = max(1, int(round(duration / dt)))
    R = len(table)
    x = np.array(x0, float).reshape(R, 12)
    uin = np.zeros((R, 3))
    uin[:, 1] = stern_plane
    _, _, _, phi0, _, _ = table.at(x[:, 0])
    met = StreamingMetrics(R, dt, n_steps, course.last_change, course.last_step,
                           np.full(R, settling_band), phi0, np.asarray(eta, float))
    T = n_steps + 1
    xs = np.empty_like(x)  # RK4 stage buffer
    X, C, RU, G, P = np.empty((T, R, 12)), np.empty((T, R)), np.empty((T, R)), np.empty((T, R)), np.empty((T, R))
    for k in range(T):
        t = k * dt
        psid = course.reference(t)
        K, S, g, phi, d0, v0 = table.at(x[:, 0])
        e = np.stack([x[:, 1] - v0, x[:, 5], wrap_angle(x[:, 11] - psid)], -1)
        sigma = np.einsum("ri,ri->r", S, e)
        sw = np.tanh(sigma / phi) if switching == "tanh" else np.sign(sigma)
        cmd = d0 - np.einsum("ri,ri->r", K, e) + g * sw
        c = np.clip(cmd, -fin, fin)
        n = np.clip(np.broadcast_to(propeller(t), (R,)), 0.0, nmax)
        met.update(k, t, e[:, 2], sigma, c, c != cmd, None)
        X[k], C[k], RU[k], G[k], P[k] = x, psid, c, g, n
        if k == n_steps:
            break
        uin[:, 0] = c
        uin[:, 2] = n
        rk4_step(lambda xs_, _a, _t: model.derivative(xs_, uin), x, xs, c, c, c, t, dt, 0.5 * dt)
        if not np.isfinite(x).all():
            raise SimulationDiverged(f"scheduled simulation diverged at t = {t + dt:.4g} s")
    metrics = met.finish()
    err = wrap_angle(X[:, :, 11] - C)
    metrics["rms_heading_error_deg"] = np.degrees(np.sqrt(np.mean(err**2, axis=0)))
    metrics["diverged_time_s"] = np.full(err.shape[1], np.nan)  # this loop raises on divergence instead
    return TableRun(np.arange(T) * dt, X, C, RU, G, P, metrics)
