"""Ocean current of B missions: constant, or a seeded first-order Gauss-Markov random walk.

Each of the horizontal speed V, the direction beta (towards which the current flows, from
north) and the vertical component w follows (Fossen 2021, sec. 8.3)

    x' = -(x - mean) / T + sigma n(t),      n unit white noise,

sampled exactly on a fixed grid t_j = j h (``CurrentSpec.sample_dt``):

    x_{j+1} = mean + a (x_j - mean) + sigma sqrt(T (1 - a^2) / 2) n_j,   a = exp(-h / T),

starting at the mean and clamped to the component's limits after every step. Between grid
points the NED current [V cos beta, V sin beta, w] is interpolated linearly, so the four RK4
stage times of any step see one consistent, deterministic signal. Mission b draws from child
b of ``numpy.random.SeedSequence(seed)``: the same seed gives the same current for mission b
whatever the batch size, and byte-identical results run to run.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from auvcli.mission.spec import CurrentSpec


@dataclasses.dataclass(frozen=True)
class CurrentSeries:
    """Current of B missions on a time grid, interpolated linearly (held after the end).

    Attributes
    ----------
    dt : float
        Grid step, s.
    ned : ndarray, (K, B, 3)
        NED current at t_j = j dt, m/s.
    speed, direction, vertical : ndarray, (K, B)
        The components (m/s, rad, m/s).
    """

    dt: float
    ned: np.ndarray
    speed: np.ndarray
    direction: np.ndarray
    vertical: np.ndarray

    #: How ``__call__`` evaluates between grid points (a compiled plant repeats it: see
    #: :meth:`auvcli.simulate.blocks.plant.SixDofPlant.kernel`).
    interpolation = "linear"

    @property
    def t(self) -> np.ndarray:
        """Grid times, (K,), s."""
        return np.arange(self.ned.shape[0]) * self.dt

    def __call__(self, t: float) -> np.ndarray:
        """NED current at time ``t``, (B, 3), m/s.

        Parameters
        ----------
        t : float
            Time, s (clamped to the grid).

        Returns
        -------
        ndarray, (B, 3)
        """
        K = self.ned.shape[0]
        s = min(max(float(t) / self.dt, 0.0), K - 1.0)
        j = min(int(s), K - 2) if K > 1 else 0
        w = s - j
        if K == 1 or w == 0.0:
            return self.ned[j].copy()
        lo = self.ned[j]
        return lo + w * (self.ned[j + 1] - lo)  # exact where the current is constant


def current_series(specs: CurrentSpec | Sequence[CurrentSpec], duration: float, n_missions: int | None = None,
                   *, first_index: int = 0) -> CurrentSeries:
    """Generate the current of a batch of missions over ``[0, duration]``.

    Parameters
    ----------
    specs : CurrentSpec or sequence of CurrentSpec
        One spec for all missions, or one per mission.
    duration : float
        Length to cover, s (the grid runs one step past it).
    n_missions : int, optional
        Batch size when a single spec is given (default 1).
    first_index : int
        Mission index of the first run (its random stream is child ``first_index + b``), so a
        batch split into chunks draws the same currents as the whole.

    Returns
    -------
    CurrentSeries
    """
    if isinstance(specs, CurrentSpec):
        specs = [specs] * (1 if n_missions is None else int(n_missions))
    specs = list(specs)
    B = len(specs)
    h = min(s.sample_dt for s in specs)
    K = int(np.ceil(duration / h)) + 2
    comps = []
    for name in ("speed", "direction", "vertical"):
        gm = [getattr(s, name) for s in specs]
        mean = np.array([g.mean for g in gm])
        comps.append((mean, np.array([g.time_constant for g in gm]),
                      np.array([g.noise if s.kind == "gauss-markov" else 0.0 for g, s in zip(gm, specs, strict=True)]),
                      np.array([g.lower for g in gm]), np.array([g.upper for g in gm])))
    noise = np.zeros((K - 1, B, 3))
    for b, s in enumerate(specs):
        if s.kind == "gauss-markov":
            child = np.random.SeedSequence(s.seed, spawn_key=(first_index + b,))
            noise[:, b, :] = np.random.default_rng(child).standard_normal((K - 1, 3))
    vals = np.empty((K, B, 3))
    for i, (mean, tc, sigma, lo, hi) in enumerate(comps):
        a = np.exp(-h / tc)
        q = sigma * np.sqrt(tc * (1.0 - a * a) / 2.0)
        x = mean.copy()
        vals[0, :, i] = x
        for j in range(K - 1):
            x = np.clip(mean + a * (x - mean) + q * noise[j, :, i], lo, hi)
            vals[j + 1, :, i] = x
    off = np.array([s.kind == "none" for s in specs])
    vals[:, off, :] = 0.0
    sp, di, ve = vals[..., 0], vals[..., 1], vals[..., 2]
    ned = np.stack([sp * np.cos(di), sp * np.sin(di), ve], -1)
    return CurrentSeries(h, ned, sp, di, ve)
