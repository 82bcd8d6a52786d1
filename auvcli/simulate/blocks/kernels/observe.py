"""Kernels of :mod:`auvcli.simulate.blocks.observe` (and the accumulators of
:class:`auvcli.simulate.metrics.StreamingMetrics`).

The metrics measure the *true* tracking error: an observer receives the true state ``S`` (with
sensors the channels see the measured one), so :func:`true_error` forms it from ``S`` and the
reference slot, ``x - x_d`` (wrapped for an angle), with the same operations as the channel's
error (:func:`auvcli.simulate.blocks.kernels.control.smc_errors`; the trim of a tracked state is 0):
without sensors it is the channel's error bit for bit.
"""

from __future__ import annotations

import math

import numpy as np

from auvcli.simulate.blocks.kernels._jit import helper, kernel, loop_inline, npmax, variation

TWO_PI = 2.0 * math.pi
PI = math.pi


@helper
def true_error(col, ref, wrap, S, ln, V):
    """x - x_d of state column ``col`` of the true state and the reference in slot ``ref``
    (``wrap`` != 0: wrapped to [-pi, pi), as the channel wraps an angle's error)."""
    if wrap != 0:
        return np.remainder(S[ln, col] - V[ref] + PI, TWO_PI) - PI
    return S[ln, col] - V[ref]


@loop_inline
def tracking_step(ix, fp, mp, acc, i, k, t, S, ln, V, io, F):
    """StreamingMetrics.update of run i (columns of ``acc``: :data:`auvcli.simulate.metrics.ACCUMULATORS`;
    ix: sigma slot, input slot, force map on, n_steps, state column, reference slot, wrap; fp: h,
    reversal tolerance). The error is the true one (:func:`true_error`); sigma is the channel's."""
    err = true_error(ix[4], ix[5], ix[6], S, ln, V)
    sgm = V[ix[0]]
    sl = ix[1]
    n_steps = ix[3]
    h = fp[0]
    rev_tol = fp[1]
    ac = io[1, sl]
    a = acc[i]
    after = t >= mp[i, 0] - 1e-12
    aerr = abs(err)
    if after and aerr > mp[i, 2]:
        a[0] = t
    # the error unwrapped in time from t_c and the overshoot
    dirn = mp[i, 1]
    dd = np.remainder(err - a[16] + np.pi, 2 * np.pi) - np.pi
    if after and a[17] == 0:
        a[14] = err
        a[18] = err + np.remainder(-err, 2 * np.pi)
        a[19] = err - np.remainder(err, 2 * np.pi)
    else:
        a[14] = a[14] + dd
    a[16] = err
    if after:
        a[17] = 1.0
        eu = a[14]
        a[1] = npmax(a[1], eu)
        a[15] = -npmax(-a[15], -eu)
        a[21] = npmax(a[21], aerr)
        if a[20] == 0:
            up = eu >= a[18]
            down = eu <= a[19]
            if up and down:
                a[20] = dirn if dirn != 0 else 1.0
            elif up:
                a[20] = 1.0
            elif down:
                a[20] = -1.0
    if after and a[3] == 0:
        a[2] = sgm
        a[3] = 1.0
    if after and a[5] == 0 and abs(sgm) <= mp[i, 3]:
        a[4] = t
        a[5] = 1.0
    variation(a, 6, ac, k == 0, rev_tol)  # columns 6-9
    if k < n_steps:
        a[10] += ac * ac * h
        if io[2, sl] != 0.0:
            a[11] += 1.0
    if ix[2] == 1:
        f0 = F[ln, 0]
        f1 = F[ln, 1]
        q0 = f0 * mp[i, 4] + f1 * mp[i, 5]
        q1 = f0 * mp[i, 6] + f1 * mp[i, 7]
        a[12] = npmax(a[12], np.sqrt(q0 ** 2 + q1 ** 2))
    if k == n_steps:
        a[13] = err


@kernel
def recorder_step(every, rec_x, rec_u, rec_v, i, k, t, S, ln, V, io, F):
    """Every ``every``-th sample of the state, commands and inputs at t, references and signals."""
    if k % every == 0:
        nrow = k // every
        for q in range(rec_x.shape[2]):
            rec_x[nrow, i, q] = S[ln, q]
        for q in range(3):
            rec_u[nrow, i, 0, q] = io[0, q]
            rec_u[nrow, i, 1, q] = io[1, q]
        for r in range(rec_v.shape[2]):
            rec_v[nrow, i, r] = V[r]


@kernel
def depth_step(ix, fp, dp, acc, i, k, t, S, ln, V, io, F):
    """DepthMetrics.observe of run i (columns of ``acc``: :data:`auvcli.simulate.blocks.depth.ACCUMULATORS`;
    ix: state column, reference slot, input slot, theta column, n_steps; fp: h, reversal tolerance; dp: t_c,
    dirn, band). The error is the true one, z - z_d of the true state (:func:`true_error`)."""
    err = true_error(ix[0], ix[1], 0, S, ln, V)
    sl = ix[2]
    n_steps = ix[4]
    ac = io[1, sl]
    a = acc[i]
    after = t >= dp[i, 0] - 1e-12
    aerr = abs(err)
    if after and aerr > dp[i, 2]:
        a[0] = t
    a[1] = npmax(a[1], aerr if after else 0.0)
    dirn = dp[i, 1]
    val = aerr if dirn == 0 else err * dirn
    a[2] = npmax(a[2], val if after else -np.inf)
    variation(a, 3, ac, k == 0, fp[1])  # columns 3-6
    if k < n_steps:
        a[7] += ac * ac * fp[0]
        if io[2, sl] != 0.0:
            a[8] += 1.0
    a[9] = npmax(a[9], abs(S[ln, ix[3]]))
    if k == n_steps:
        a[10] = err


@kernel
def rms_step(ix, acc, i, k, t, S, ln, V, io, F):
    """RmsError: the sum of the squared true error (ix: state column, reference slot, wrap)."""
    ev = true_error(ix[0], ix[1], ix[2], S, ln, V)
    acc[i] = acc[i] + ev ** 2


@kernel
def probe_step(vslots, islots, prb, pra, i, k, t, S, ln, V, io, F):
    """FullRateProbe: every sample of the references ``vslots`` and the applied inputs ``islots``."""
    for q in range(vslots.shape[0]):
        prb[k, i, q] = V[vslots[q]]
    for q in range(islots.shape[0]):
        pra[k, i, q] = io[1, islots[q]]
