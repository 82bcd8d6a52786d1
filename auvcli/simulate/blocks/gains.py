"""Gains of the sliding-mode channel (:class:`auvcli.simulate.blocks.control.SlidingModeChannel`):
fixed per run, or scheduled on a grid of a measured state (normally the surge speed u).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from auvcli.errors import UsageError


@dataclasses.dataclass(frozen=True)
class GainsNow:
    """Gains of the B runs at one sample (columns over the channel's states).

    Attributes
    ----------
    K, S : list of ndarray (B,), or ndarray (B, n) when ``einsum``
        Columns of the feedback gain and the sliding surface.
    gain : ndarray, (B,)
        Switching gain g.
    phi : ndarray, (B,)
        Boundary-layer thickness.
    inv_phi : ndarray (B,) or None
        1 / phi when precomputed (fixed gains: sat(sigma * inv_phi)); None: sat(sigma / phi).
    u_trim : ndarray, (B,)
        Trim input of the slot.
    trim : list of ndarray (B,)
        Trim value of each state.
    einsum : bool
        Contract with np.einsum over the stacked error instead of left-to-right columns.
    """

    K: list
    S: list
    gain: np.ndarray
    phi: np.ndarray
    inv_phi: np.ndarray | None
    u_trim: np.ndarray
    trim: list
    einsum: bool = False


@dataclasses.dataclass(frozen=True)
class FixedGains:
    """One fixed law per run.

    Attributes
    ----------
    K, S : ndarray, (B, n)
    gain, phi : ndarray, (B,)
    u_trim : ndarray, (B,)
        Trim input of the channel's slot.
    trim : ndarray, (B, n)
        Trim state of the channel's states (subtracted from x).
    """

    K: np.ndarray
    S: np.ndarray
    gain: np.ndarray
    phi: np.ndarray
    u_trim: np.ndarray
    trim: np.ndarray


@dataclasses.dataclass(frozen=True)
class ScheduledGains:
    """Sliding-mode gains tabulated against a measured state (normally surge speed u).

    Between grid points the gains, the trim input and the trim state are interpolated
    linearly; outside the grid the end values hold (no extrapolation). A one-point grid is a
    fixed design.

    Attributes
    ----------
    grid : ndarray, (G,)
        Strictly increasing scheduling values (m/s for u).
    K, S : ndarray, (B, G, n)
    gain, phi : ndarray, (B, G)
    u_trim : ndarray, (B, G)
        Trim input of the slot at each grid point, rad.
    trim : ndarray, (B, G, n)
        Trim state at each grid point.
    on : str
        Name of the measured state the gains are scheduled on.
    """

    grid: np.ndarray
    K: np.ndarray
    S: np.ndarray
    gain: np.ndarray
    phi: np.ndarray
    u_trim: np.ndarray
    trim: np.ndarray
    on: str = "u"

    def __len__(self) -> int:
        return self.K.shape[0]

    @staticmethod
    def fixed(law, u_trim: np.ndarray, trim: np.ndarray) -> ScheduledGains:
        """One fixed law per run (run i uses row i of ``law``), as a one-point table.

        Parameters
        ----------
        law : SlidingModeLaw
        u_trim : ndarray, (B,)
        trim : ndarray, (B, n)
        """
        B = len(law)
        return ScheduledGains(np.array([0.0]), law.K[:, None, :].copy(), law.S[:, None, :].copy(),
                              law.switching_gain[:, None].copy(), law.phi[:, None].copy(),
                              np.asarray(u_trim, float).reshape(B, 1).copy(),
                              np.asarray(trim, float).reshape(B, 1, -1).copy())

    @staticmethod
    def scheduled(law, u_trim: np.ndarray, trim: np.ndarray) -> ScheduledGains:
        """One run whose gains interpolate across all rows of ``law`` in speed order.

        Parameters
        ----------
        law : SlidingModeLaw
            Laws at the design speeds (``law.speed``).
        u_trim : ndarray, (G,)
            Trim input at each design speed.
        trim : ndarray, (G, n)
            Trim state at each design speed.

        Raises
        ------
        UsageError
            Fewer than two distinct design speeds.
        """
        order = np.argsort(law.speed)
        sp = law.speed[order]
        if len(sp) < 2 or np.any(np.diff(sp) <= 0):
            raise UsageError("gain scheduling needs at least two distinct design speeds")
        return ScheduledGains(sp, law.K[order][None], law.S[order][None], law.switching_gain[order][None],
                              law.phi[order][None], np.asarray(u_trim, float)[order][None],
                              np.asarray(trim, float)[order][None])

    @staticmethod
    def concat(tables: list[ScheduledGains]) -> ScheduledGains:
        """Stack the runs of several tables on a common grid (one-point tables are tiled).

        Parameters
        ----------
        tables : list of ScheduledGains
        """
        grids = [t.grid for t in tables if len(t.grid) > 1]
        grid = grids[0] if grids else tables[0].grid
        if any(not np.array_equal(g, grid) for g in grids):
            raise ValueError("tables with different multi-point grids cannot be stacked")
        G = len(grid)

        def tile(a):
            return a if a.shape[1] == G else np.repeat(a, G, axis=1)

        names = ("K", "S", "gain", "phi", "u_trim", "trim")
        return ScheduledGains(grid, *[np.concatenate([tile(getattr(t, x)) for t in tables], 0) for x in names],
                              on=tables[0].on)

    def at(self, s: np.ndarray) -> GainsNow:
        """Gains at the measured values ``s`` (B,).

        Parameters
        ----------
        s : ndarray, (B,)
        """
        G = len(self.grid)
        n = self.K.shape[2]
        if G == 1:
            K, S, g, phi, d0, tr = (self.K[:, 0], self.S[:, 0], self.gain[:, 0], self.phi[:, 0],
                                    self.u_trim[:, 0], self.trim[:, 0])
        else:
            rows = np.arange(len(self))
            uc = np.clip(np.where(np.isfinite(s), s, self.grid[0]), self.grid[0], self.grid[-1])
            i = np.clip(np.searchsorted(self.grid, uc, side="right") - 1, 0, G - 2)
            w = (uc - self.grid[i]) / (self.grid[i + 1] - self.grid[i])

            def lerp(a):
                lo, hi = a[rows, i], a[rows, i + 1]
                ww = w if a.ndim == 2 else w[:, None]
                return lo + ww * (hi - lo)

            K, S, g, phi, d0, tr = (lerp(self.K), lerp(self.S), lerp(self.gain), lerp(self.phi),
                                    lerp(self.u_trim), lerp(self.trim))
        return GainsNow(K, S, g, phi, None, d0, [tr[:, j] for j in range(n)], einsum=True)
