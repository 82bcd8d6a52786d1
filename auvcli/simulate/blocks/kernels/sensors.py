"""Kernels of :mod:`auvcli.simulate.blocks.sensors`: sampled, held, noisy measurements.

Noise is counter-based (no generator state, no ``np.random`` in a kernel): the standard normal of
(run seed, channel, sample index) is a pure function (:func:`normal`: splitmix64 hashes -> two
uniforms -> Box-Muller), so a run's measurements are the same bytes however the study is split
into chunks, threads or lanes, and in both loops (which run these same kernels).
"""

from __future__ import annotations

import math

import numpy as np

from auvcli.simulate.blocks.kernels._jit import helper, kernel
from auvcli.vehicle.dynamics_numba import body_from_ned, ned_from_body

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_ONE = np.uint64(1)
_TWO = np.uint64(2)
_INV53 = 1.0 / 9007199254740992.0  # 2**-53
TWO_PI = 2.0 * math.pi


@helper
def mix64(z):
    """The splitmix64 finalizer (Steele, Lea & Flood 2014) of one uint64: a bijective avalanche hash."""
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


@helper
def uniform(seed, channel, n, half):
    """Uniform in (0, 1) of (seed, channel, sample n, half 0/1): 53 bits of a chained splitmix64 hash."""
    z = mix64(np.uint64(seed) + _GOLDEN)
    z = mix64(z ^ (np.uint64(channel) * _GOLDEN + _ONE))
    z = mix64(z ^ (np.uint64(n) * _TWO + np.uint64(half)))
    return (float(z >> _S11) + 0.5) * _INV53


@helper
def normal(seed, channel, n):
    """Standard normal of (run seed, channel, sample index ``n``) by Box-Muller (cosine branch).

    Parameters
    ----------
    seed, channel, n : int
        Non-negative integers (``n`` = -1 is the per-run bias draw: it wraps to 2**64 - 1, which no
        sample index reaches).
    """
    u1 = uniform(seed, channel, n, 0)
    u2 = uniform(seed, channel, n, 1)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(TWO_PI * u2)


@kernel
def normals(seeds, channel, n0, out):
    """``out[r, m] = normal(seeds[r], channel, n0 + m)`` (the generator from Python, for tests)."""
    for r in range(out.shape[0]):
        for m in range(out.shape[1]):
            out[r, m] = normal(seeds[r], channel, n0 + m)


@helper
def sample_index(rate, t):
    """Index of the sensor's latest sample at time t (samples at j / rate, j = 0, 1, ...)."""
    return int(math.floor(t * rate + 1e-9))


@kernel
def state_step(cols, fp, seeds, run, i, t, S, ln, CW, M, MC):
    """StateSensor: M[ln, cols] = the held measurement S[cols] + bias + std N(0, 1) of the latest sample.

    ``fp`` = (rate Hz, first channel, std (m), bias std (m), fixed bias (m)); ``run`` (B, 1 + 2 m): the
    held sample index (-1 before the first), the bias (m) drawn at the first sample (fixed bias +
    bias std N), the held values (m).
    """
    m = cols.shape[0]
    ch0 = int(fp[1])
    if run[i, 0] < 0.0:
        for j in range(m):
            run[i, 1 + j] = fp[2 + 2 * m + j] + fp[2 + m + j] * normal(seeds[i], ch0 + j, -1)
    n = sample_index(fp[0], t)
    if n > run[i, 0]:
        run[i, 0] = n
        for j in range(m):
            run[i, 1 + m + j] = S[ln, cols[j]] + run[i, 1 + j] + fp[2 + j] * normal(seeds[i], ch0 + j, n)
    for j in range(m):
        M[ln, cols[j]] = run[i, 1 + m + j]


@kernel
def dvl_step(fp, seeds, run, i, t, S, ln, CW, M, MC):
    """Dvl: bottom track (u, v, w) and water track (u, v, w) - R^T c (body, true attitude) + bias + noise,
    sampled and held; M[ln, 0:3] = bottom track, MC[ln] = R(phi_m, theta_m, psi_m) (bottom - water)
    with the attitude in M (the AHRS's when an AHRS precedes the DVL).

    ``fp`` = (rate Hz, first channel, std (6), bias std (6): bottom then water track); ``run`` (B, 13):
    the held ping index (-1 before the first), the biases (6), the held bottom and water tracks (6).
    """
    ch0 = int(fp[1])
    if run[i, 0] < 0.0:
        for j in range(6):
            run[i, 1 + j] = fp[8 + j] * normal(seeds[i], ch0 + j, -1)
    n = sample_index(fp[0], t)
    if n > run[i, 0]:
        run[i, 0] = n
        b = body_from_ned(math.cos(S[ln, 9]), math.sin(S[ln, 9]), math.cos(S[ln, 10]), math.sin(S[ln, 10]),
                          math.cos(S[ln, 11]), math.sin(S[ln, 11]), CW[ln, 0], CW[ln, 1], CW[ln, 2])
        for j in range(3):
            run[i, 7 + j] = S[ln, j] + run[i, 1 + j] + fp[2 + j] * normal(seeds[i], ch0 + j, n)
            run[i, 10 + j] = S[ln, j] - b[j] + run[i, 4 + j] + fp[5 + j] * normal(seeds[i], ch0 + 3 + j, n)
    for j in range(3):
        M[ln, j] = run[i, 7 + j]
    c = ned_from_body(math.cos(M[ln, 9]), math.sin(M[ln, 9]), math.cos(M[ln, 10]), math.sin(M[ln, 10]),
                      math.cos(M[ln, 11]), math.sin(M[ln, 11]), run[i, 7] - run[i, 10], run[i, 8] - run[i, 11],
                      run[i, 9] - run[i, 12])
    MC[ln, 0] = c[0]
    MC[ln, 1] = c[1]
    MC[ln, 2] = c[2]
