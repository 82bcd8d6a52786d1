"""Kernels of :mod:`auvcli.simulate.blocks.user_law`: what a user's law receives, from the plane's channel.

The record is the sliding-mode channel's (:func:`auvcli.simulate.blocks.kernels.control.pack_smc`:
``ip``, ``fp``, ``run``, ``tab``; its gains give the trim, its errors are the law's ``e``) plus ``E``
(B, n) the errors of run i handed to the law and ``UR`` (B, :data:`NCOL`): u_trim, the tracked reference,
sigma = S^T e of the plane's design, 1.0 / 0.0: the law flies run i, the time of the law's sample in progress
(:data:`CALL`, -1 between samples: a raise inside the law names it) and the non-finite value it returned
(:data:`VALUE`) (the NumPy form: (B, NCOL + n), the errors after). The compiled step that calls the law is
written per law by :mod:`auvcli.simulate.blocks.user_law`; it hands the law the state as a C-contiguous row
(:func:`state_row`), so that every loop (with or without sensors) calls the law with the same types.
"""

from __future__ import annotations

from auvcli.simulate.blocks.kernels._jit import kernel
from auvcli.simulate.blocks.kernels.control import COLS, RUN, smc_errors, smc_gains, smc_signals, smc_sums

#: Columns of ``UR``: the time of the law's sample in progress (-1: none), the non-finite value it returned.
CALL, VALUE = 4, 5
#: Columns of ``UR`` before the NumPy form's errors.
NCOL = 6


class LawNotFinite(ArithmeticError):
    """The compiled law returned a non-finite command (its time and value in ``UR``)."""


@kernel
def state_row(X, i, S, ln):
    """Row ``ln`` of the loop's state ``S`` (any layout) copied into ``X[i]`` (C-contiguous)."""
    for q in range(12):
        X[i, q] = S[ln, q]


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
    when the law flies it (:func:`user_begin`; the errors into ``UR[i, NCOL:]``); the signals stay the channel's."""
    if UR[i, 3] != 0.0:
        user_begin(ip, fp, run, tab, UR, NCOL, UR, i, S, ln, V, CW)
