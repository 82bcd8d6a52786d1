"""The decorators and scalar helpers of the block kernels (NumPy semantics on one element)."""

from __future__ import annotations

import numpy as np

from auvcli.vehicle.dynamics_numba import cached_njit

#: A block kernel: compiled once, cached on disk, stamped with its sources (:mod:`auvcli.jitcache`).
#: Without numba's reference counting (``_nrt=False``): a kernel allocates nothing, and the counts
#: on its array arguments would cost as much as the equations (it cannot create arrays).
kernel = cached_njit(fastmath=False, _nrt=False)
#: A scalar helper of the kernels: a kernel, compiled once and called (LLVM inlines the call where it pays).
#: Inlined in numba IR instead, every call site of every loop re-ran its front end: ~1 s more CPU to compile a
#: fresh ``simulate`` loop (7.6 -> 6.7 s), the same bits and vehicle-steps/s (B = 1, 256: 0.99x, within noise).
helper = kernel


@helper
def npsign(v):
    """np.sign of one value (NaN stays NaN)."""
    if v > 0.0:
        return 1.0
    if v < 0.0:
        return -1.0
    if v == 0.0:
        return 0.0
    return np.nan


@helper
def npmax(a, b):
    """np.maximum of two values (NaN propagating)."""
    if a != a or b != b:
        return np.nan
    return a if a >= b else b


@helper
def npclip(v, lo, hi):
    """np.clip = minimum(maximum(v, lo), hi) of one value, NaN propagating."""
    if v != v or lo != lo:
        w = np.nan
    else:
        w = v if v >= lo else lo
    if w != w or hi != hi:
        return np.nan
    return w if w <= hi else hi


@helper
def variation(acc, j, ac, first, rev_tol):
    """One sample ``ac`` of an actuator signal into its streaming total variation ``acc[j]``, rate
    reversals ``acc[j + 1]`` (increments <= rev_tol ignored), last rate direction ``acc[j + 2]`` and
    last value ``acc[j + 3]`` (the rudder of TrackingMetrics, the stern plane of DepthMetrics)."""
    if not first:
        d = ac - acc[j + 3]
        ad = abs(d)
        acc[j] += ad
        dk = npsign(d) * (1.0 if ad > rev_tol else 0.0)
        if dk * acc[j + 2] < 0:
            acc[j + 1] += 1.0
        if dk != 0:
            acc[j + 2] = dk
    acc[j + 3] = ac


#: The fused loop (:mod:`auvcli.simulate.fused`): releases the GIL (threads fly chunks of runs).
loop_kernel = cached_njit(fastmath=False, nogil=True, _nrt=False)
#: A block kernel the fused loop calls every vehicle-step on the Monte Carlo path (the course reference, the
#: sliding-mode channel and laws, the actuator, the tracking metrics, the plant's current and force): inlined into
#: the loop (numba IR), so no call per vehicle and block passes ~60 array fields and spills the loop's registers
#: (measured ~25 % of the loop's CPU at B = 256). Same operations, same bits; ~1-3 s more CPU to compile a fresh
#: loop (the other kernels stay calls: they compile once, not into every loop).
loop_inline = cached_njit(fastmath=False, _nrt=False, inline="always")

