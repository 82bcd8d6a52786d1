"""Random vehicles and environments for Monte Carlo runs.

Each sample perturbs, relative to the nominal vehicle, the quantities of its model's own spread
(``nominal.spread_quantities()``, each by a factor ``1 + spread[group] * xi``; the REMUS 100's are
:data:`auvcli.vehicle.remus100.SPREAD`). For the NPS AUV II (:data:`auvcli.vehicle.params.SPREAD`):

- every nondimensional hydrodynamic derivative of a group (surge X..., sway Y..., heave Z...,
  roll K..., pitch M..., yaw N...) by an independent factor ``1 + spread * xi``;
- the mass (weight and buoyancy together, so the vehicle stays neutrally buoyant — a heavier
  vehicle of the same displacement would not hold depth, which is a diving-plane question);
- the three moments of inertia (independent factors);
- an ocean current of uniform speed in ``[0, current_speed_max]`` and uniform direction in
  the horizontal plane;
- the initial heading error, uniform in ``[-e, e]``.

``xi`` is uniform on [-1, 1] or standard normal (``spread`` = one sigma; factors are clipped
at 0.05 so no coefficient changes sign).

Random streams (since issue 17): **one stream per sample**, so sample ``i``'s draws do not
depend on how many samples are drawn or how they are split into chunks (a Monte Carlo run
split over workers gives the same numbers as one in-process batch). The stream is
counter-based: Philox4x64-10 (the generator of :class:`numpy.random.Philox`) with key
``(seed, KEY_DOMAIN)`` and counter ``(block, i, 0, 0)``, ``block = 1, 2, ...``; the ``j``-th
64-bit word of sample ``i`` feeds its ``j``-th quantity in the fixed order of
:func:`quantities`. The function is evaluated vectorised over samples in NumPy
(:func:`philox_words`); it is bit-identical to ``numpy.random.Philox(key=seed + KEY_DOMAIN * 2**64,
counter=[0, i, 0, 0]).random_raw()`` (tested). A per-sample ``Generator`` (``SeedSequence(seed,
spawn_key=(i,))`` + PCG64) would give the same property but costs ~100-200 us of Python per
sample (2-3 minutes for 10^6 samples); the vectorised Philox costs well under that and is
negligible next to flying the sample. Uniform draws are ``(w >> 11) * 2**-53`` (numpy's
``random()`` from the same word); normal draws are the inverse normal CDF of
``((w >> 11) + 0.5) * 2**-53`` (one word per draw). These numbers differ from those of the
single PCG64 stream used before issue 17.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd

from auvcli.montecarlo.spec import MonteCarloSection
from auvcli.vehicle.params import VehicleParams

AXIS_GROUPS = ("surge", "sway", "heave", "roll", "pitch", "yaw")


@dataclasses.dataclass(frozen=True)
class Samples:
    """A batch of random vehicles and environments.

    Attributes
    ----------
    params : VehicleParams
        Batched parameters, batch shape ``(n,)``.
    factors : pandas.DataFrame
        The multiplicative factor applied to each perturbed quantity, one row per sample.
    current_ned : ndarray, (n, 3)
        Ocean current, m/s (horizontal).
    heading_error0 : ndarray, (n,)
        Initial heading error, rad.
    seed : int
    """

    params: VehicleParams
    factors: pd.DataFrame
    current_ned: np.ndarray
    heading_error0: np.ndarray
    seed: int

    def __len__(self) -> int:
        return len(self.heading_error0)

    @property
    def current_speed_mps(self) -> np.ndarray:
        """Speed of each sample's ocean current, m/s (n,)."""
        return self.factors["current_speed_mps"].to_numpy(float)

    def factor_rows(self, index: np.ndarray) -> pd.DataFrame:
        """The factor rows of samples ``index`` (0-based, in this batch), index reset."""
        return self.factors.iloc[np.asarray(index, int)].reset_index(drop=True)


#: Second key word of the per-sample Philox streams (fixed: names this use of the seed).
KEY_DOMAIN = 0x6D6F6E7465636172  # "montecar"
_M0 = np.uint64(0xD2E7470EE14C6C93)
_M1 = np.uint64(0xCA5A826395121157)
_W0 = np.uint64(0x9E3779B97F4A7C15)
_W1 = np.uint64(0xBB67AE8584CAA73B)
_LO32 = np.uint64(0xFFFFFFFF)
_S32 = np.uint64(32)


def _mulhilo(m: np.uint64, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """High and low 64-bit words of the 128-bit product ``m * x`` (elementwise, uint64)."""
    m0, m1 = m & _LO32, m >> _S32
    x0, x1 = x & _LO32, x >> _S32
    p00, p01, p10, p11 = m0 * x0, m0 * x1, m1 * x0, m1 * x1
    mid = (p00 >> _S32) + (p01 & _LO32) + (p10 & _LO32)
    return p11 + (p01 >> _S32) + (p10 >> _S32) + (mid >> _S32), m * x


def philox_words(seed: int, index: np.ndarray, count: int, *, domain: int = KEY_DOMAIN) -> np.ndarray:
    """The first ``count`` 64-bit words of the Philox stream of each sample index.

    Parameters
    ----------
    seed : int
        Seed, 0 .. 2**64 - 1 (first key word).
    index : array of int
        Sample indices (second counter word), shape ``(m,)``.
    count : int
        Words per sample.
    domain : int
        Second key word (names the use of the stream; :data:`KEY_DOMAIN` for Monte Carlo draws).

    Returns
    -------
    ndarray of uint64, (m, count)
        Word ``j`` of sample ``i`` equals word ``j`` of
        ``numpy.random.Philox(key=seed + domain * 2**64, counter=[0, i, 0, 0]).random_raw()``.
    """
    idx = np.asarray(index, dtype=np.uint64).reshape(-1)
    m = idx.size
    blocks = -(-int(count) // 4)
    out = np.empty((m, 4 * blocks), dtype=np.uint64)
    zero = np.zeros(m, dtype=np.uint64)
    with np.errstate(over="ignore"):
        for b in range(blocks):
            c0, c1, c2, c3 = np.full(m, b + 1, dtype=np.uint64), idx, zero, zero
            k0, k1 = np.uint64(int(seed)), np.uint64(int(domain))
            for r in range(10):
                if r:
                    k0, k1 = k0 + _W0, k1 + _W1
                hi0, lo0 = _mulhilo(_M0, c0)
                hi1, lo1 = _mulhilo(_M1, c2)
                c0, c1, c2, c3 = hi1 ^ c1 ^ k0, lo1, hi0 ^ c3 ^ k1, lo0
            out[:, 4 * b:4 * b + 4] = np.stack([c0, c1, c2, c3], axis=-1)
    return out[:, :count]


def uniform01(words: np.ndarray) -> np.ndarray:
    """Doubles in [0, 1) from 64-bit words, as ``numpy.random.Generator.random`` makes them."""
    return (words >> np.uint64(11)).astype(np.float64) * (1.0 / 9007199254740992.0)


def _xi(words: np.ndarray, dist: str) -> np.ndarray:
    if dist == "uniform":
        return 2.0 * uniform01(words) - 1.0
    from scipy.special import ndtri

    return ndtri(((words >> np.uint64(11)).astype(np.float64) + 0.5) * (1.0 / 9007199254740992.0))


def quantities(nominal: VehicleParams | None = None) -> tuple[str, ...]:
    """The per-sample random quantities, in the order of their stream words: the vehicle model's own
    spread (``nominal.spread_quantities()``; default the NPS AUV II's), then the environment."""
    spread = (nominal or VehicleParams).spread_quantities()
    return (*(name for name, _ in spread), "current_speed", "current_direction", "heading_error0")


def draw(nominal: VehicleParams, spec: MonteCarloSection, n: int | None = None,
         seed: int | None = None, *, start: int = 0) -> Samples:
    """Draw the random vehicles and environments ``start .. start + n - 1`` around ``nominal``.

    Sample ``i`` depends only on ``seed`` and ``i`` (its own Philox stream), so
    ``draw(..., n=k, start=s)`` is rows ``s .. s + k - 1`` of any larger draw.

    Parameters
    ----------
    nominal : VehicleParams
        Single-vehicle nominal parameters.
    spec : MonteCarloSection
        Spreads, distribution, current and heading-error ranges.
    n : int, optional
        Number of samples (default ``spec.samples``).
    seed : int, optional
        Seed (default ``spec.seed``).
    start : int
        Index of the first sample.

    Returns
    -------
    Samples
    """
    n = spec.samples if n is None else int(n)
    seed = spec.seed if seed is None else int(seed)
    if n < 0 or start < 0:
        raise ValueError(f"draw: n ({n}) and start ({start}) must be >= 0")
    return from_factors(nominal, draw_factors(spec, np.arange(start, start + n), seed,
                                              spread=nominal.spread_quantities()), seed)


def draw_factors(spec: MonteCarloSection, index: np.ndarray, seed: int | None = None, *,
                 spread: tuple[tuple[str, str], ...] | None = None) -> pd.DataFrame:
    """The factor table of :func:`draw` for the samples ``index`` (any indices, any order).

    Row ``j`` depends only on ``seed`` and ``index[j]`` (elementwise arithmetic on the sample's
    own stream), so it equals row ``index[j]`` of any draw that contains that sample.

    Parameters
    ----------
    spec : MonteCarloSection
        Spreads, distribution, current and heading-error ranges.
    index : array of int
        Sample indices (>= 0).
    seed : int, optional
        Seed (default ``spec.seed``).
    spread : tuple of (quantity, group), optional
        The vehicle model's spread (``nominal.spread_quantities()``; default the NPS AUV II's).

    Returns
    -------
    pandas.DataFrame
        One row per index: the multiplicative factors, current speed/direction and initial heading error.
    """
    seed = spec.seed if seed is None else int(seed)
    spread = VehicleParams.spread_quantities() if spread is None else spread
    names = (*(name for name, _ in spread), "current_speed", "current_direction", "heading_error0")
    words = philox_words(seed, np.asarray(index, np.int64), len(names))
    col = {name: words[:, j] for j, name in enumerate(names)}
    factors = pd.DataFrame({name: np.maximum(1.0 + spec.spread_of(g) * _xi(col[name], spec.distribution), 0.05)
                            for name, g in spread})
    factors["current_speed_mps"] = spec.current_speed_max * uniform01(col["current_speed"])
    factors["current_direction_rad"] = -np.pi + 2.0 * np.pi * uniform01(col["current_direction"])
    e = spec.initial_heading_error
    factors["heading_error0_rad"] = -e + 2.0 * e * uniform01(col["heading_error0"])
    return factors


def from_factors(nominal: VehicleParams, factors: pd.DataFrame, seed: int) -> Samples:
    """The samples that ``factors`` (a table of :func:`draw`, possibly concatenated) describe.

    Parameters
    ----------
    nominal : VehicleParams
        Single-vehicle nominal parameters.
    factors : pandas.DataFrame
        One row per sample: the multiplicative factors, current speed/direction and initial
        heading error (the columns :func:`draw` makes).
    seed : int
        The seed they were drawn with (recorded).

    Returns
    -------
    Samples
    """
    factors = factors.reset_index(drop=True)
    n = len(factors)
    f = {k: factors[k].to_numpy(float) for k in factors.columns}
    speed, direction = f["current_speed_mps"], f["current_direction_rad"]
    current = np.stack([speed * np.cos(direction), speed * np.sin(direction), np.zeros(n)], -1)
    params = nominal.spread(f, n)  # the vehicle model's own spread
    return Samples(params, factors, current, f["heading_error0_rad"].copy(), int(seed))


def spread_quantities_of(samples) -> tuple:
    """The vehicle model's spread quantities of ``samples`` (streamed: its index's; else its parameters')."""
    q = getattr(samples, "spread", None)
    return q if q is not None else samples.params.spread_quantities()
