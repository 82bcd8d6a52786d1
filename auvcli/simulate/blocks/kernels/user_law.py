"""Kernels of :mod:`auvcli.simulate.blocks.user_law`: what a user's law receives, from the plane's channel.

The record is the sliding-mode channel's (:func:`auvcli.simulate.blocks.kernels.control.pack_smc`:
``ip``, ``fp``, ``run``, ``tab``; its gains give the trim, its errors are the law's ``e``) plus ``E``
(B, n) the errors of run i handed to the law and ``UR`` (B, 4): u_trim, the tracked reference, sigma =
S^T e of the plane's design, and 1.0 / 0.0: the law flies run i (the NumPy form: (B, 4 + n), the errors
after). The compiled step that calls the law is written per law by :mod:`auvcli.simulate.blocks.user_law`.
"""

from __future__ import annotations

from auvcli.simulate.blocks.kernels._jit import kernel
from auvcli.simulate.blocks.kernels.control import COLS, RUN, smc_errors, smc_gains, smc_signals, smc_sums


@kernel
def user_begin(ip, fp, run, tab, E, e0, UR, i, S, ln, V, CW):
    """The law's inputs for run i: the errors into ``E[i, e0:e0 + n]``; u_trim, the tracked reference and
    sigma of the design's surface into ``UR[i, :3]``; returns (u_trim, reference)."""
    _gain, _phi, utr = smc_gains(ip, fp, run, tab, i, S, ln)
    smc_errors(ip, run, i, S, ln, V, CW)
    sigma, _ke = smc_sums(ip, run, i)
    n = ip[0]
    for jj in range(n):
        E[i, e0 + jj] = run[i, RUN + 3 * n + jj]
    ref = 0.0
    if ip[1] >= 0 and ip[COLS + n + ip[1]] >= 0:
        ref = V[ip[COLS + n + ip[1]]]
    UR[i, 0] = utr
    UR[i, 1] = ref
    UR[i, 2] = sigma
    return utr, ref


@kernel
def user_end(ip, run, UR, i, V, io, u):
    """The command ``u`` of run i into its slot, and the channel's signals (error, sigma of the design's
    surface, sw = gain = 0, cmd)."""
    io[0, ip[5]] = u
    smc_signals(ip, run, i, V, UR[i, 2], 0.0, 0.0, u)


@kernel
def prepare_step(ip, fp, run, tab, UR, i, t, S, ln, V, io, CW):
    """The NumPy form's first half (after the plane's channel flew every run): the law's inputs of run i
    when the law flies it (:func:`user_begin`; the errors into ``UR[i, 4:]``); the signals stay the channel's."""
    if UR[i, 3] != 0.0:
        user_begin(ip, fp, run, tab, UR, 4, UR, i, S, ln, V, CW)
