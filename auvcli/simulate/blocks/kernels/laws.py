"""Kernel of the sliding-mode laws: the channel's own (:mod:`auvcli.simulate.blocks.control`), integral and
super-twisting (:mod:`auvcli.simulate.blocks.laws`).

The record is the sliding-mode channel's (:func:`auvcli.simulate.blocks.kernels.control.pack_smc`:
``ip``, ``fp``, ``run``, ``tab``, then ``lw``) with ``lw`` (B, 6): law per run (0 integral, 1 super-twisting, 2 the
base channel's sign / tanh law), the
weight s_z of the integral z in sigma, k1, k2, 1 / (S^T b), and the super-twisting state v.
The surface, the errors, the equivalent control and the integrator are the channel's own helpers.
"""

from __future__ import annotations

import numpy as np

from auvcli.simulate.blocks.kernels._jit import loop_inline, npsign
from auvcli.simulate.blocks.kernels.control import (
    RUN,
    smc_begin,
    smc_integrate,
    smc_signals,
    smc_switch,
)

#: ``lw`` columns.
LAW, SZ, K1, K2, INV_SB, V_STA = 0, 1, 2, 3, 4, 5
#: ``lw[:, LAW]`` values (SMC: the base channel's own law, for a batch that mixes laws per run).
ISMC, STA, SMC = 0.0, 1.0, 2.0


@loop_inline
def law_step(ip, fp, run, tab, lw, i, t, S, ln, V, io, CW):
    """SlidingLawChannel.command of run i (equations: :class:`auvcli.simulate.blocks.laws.SlidingLawChannel`)."""
    gain, phi, sigma, u = smc_begin(ip, fp, run, tab, i, S, ln, V, CW)
    if lw[i, LAW] == SMC:
        sw = smc_switch(ip, run, i, sigma, phi)
        u += gain * sw
        smc_integrate(ip, fp, run, i, u)
    elif lw[i, LAW] == ISMC:
        sigma = sigma + lw[i, SZ] * run[i, 9]
        sw = smc_switch(ip, run, i, sigma, phi)
        u += gain * sw
        # z += e_tracked h, held in the reaching phase (|sigma| >= 3 phi: the switching term saturated,
        # tanh within 0.5 % of +-1) and while u is beyond a limit and z pushes it further out (the push of
        # z on u: -k_z + g s_z / phi, the law's slope in z inside the boundary layer)
        ei = run[i, RUN + 3 * ip[0] + ip[1]]
        push = (gain * lw[i, SZ] / phi - run[i, 1]) * ei
        if abs(sigma) < 3.0 * phi and not ((u < run[i, 4] and push < 0) or (u > run[i, 5] and push > 0)):
            run[i, 9] = run[i, 9] + ei * fp[0]
    else:  # super-twisting, implicit Euler (SlidingLawChannel's docstring)
        h = fp[0]
        k1 = lw[i, K1]
        k2 = lw[i, K2]
        vk = lw[i, V_STA]
        p = sigma + h * vk
        hk2 = h * h * k2
        if abs(p) <= hk2:
            s_next = 0.0
            sg = p / hk2
        else:
            sg = npsign(p)
            w = 0.5 * (-h * k1 + np.sqrt(h * h * k1 * k1 + 4.0 * (abs(p) - hk2)))
            s_next = sg * w * w
        u += lw[i, INV_SB] * (s_next - sigma) / h
        dv = -k2 * sg * h
        # v held while the command is beyond a fin limit and v would push it further out
        push = lw[i, INV_SB] * dv
        if not ((u < run[i, 4] and push < 0) or (u > run[i, 5] and push > 0)):
            lw[i, V_STA] = vk + dv
        sw = lw[i, V_STA]
        smc_integrate(ip, fp, run, i, u)
    io[0, ip[5]] = u
    smc_signals(ip, run, i, V, sigma, sw, gain, u)
