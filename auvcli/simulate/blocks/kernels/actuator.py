"""Kernels of :mod:`auvcli.simulate.blocks.actuator`: saturation, rate limit, first-order lag."""

from __future__ import annotations

import numpy as np

from auvcli.simulate.blocks.kernels._jit import kernel, loop_inline, npclip, npmax, npsign


@kernel
def position(a, c, s, lagged, ratel, tau_raw, rate_raw):
    """Actuator._position of one element: the position ``s`` after ``a`` with the command ``c`` held."""
    d = c - a
    tau = tau_raw if lagged else 1.0
    r = rate_raw if ratel else 1.0
    if ratel and lagged:
        D = abs(d)
        sg = npsign(d)
        s1 = npmax((D - r * tau) / r, 0.0)
        if s <= s1:
            return a + sg * r * s
        mn = D if D <= r * tau else r * tau
        if D != D:
            mn = np.nan
        return c - sg * mn * np.exp(-(s - s1) / tau)
    if ratel:
        return a + npclip(d, -r * s, r * s)
    if lagged:
        return c + (a - c) * np.exp(-s / tau)
    return c


@loop_inline
def actuator_step(alim, aex, a, i, io, U3, ln, h):
    """Positions at t, t + h/2, t + h into ``U3`` rows ln, L + ln, 2 L + ln (and ``io[1]``) from the
    command ``io[0]``; clipped commands in ``io[2]`` (limits (B, 4, 3) lower, upper, rate, tau; lag
    factors (B, 2, 3); positions (B, 3))."""
    L = U3.shape[0] // 3
    u0r = ln
    uhr = L + ln
    u1r = 2 * L + ln
    for q in range(3):
        cmd = io[0, q]
        cq = npclip(cmd, alim[i, 0, q], alim[i, 1, q])
        io[2, q] = 1.0 if cq != cmd else 0.0
        lagged = alim[i, 3, q] > 0
        ratel = np.isfinite(alim[i, 2, q])
        aq = a[i, q]
        if ratel:
            U3[u0r, q] = aq
            U3[uhr, q] = position(aq, cq, 0.5 * h, lagged, ratel, alim[i, 3, q], alim[i, 2, q])
            U3[u1r, q] = position(aq, cq, h, lagged, ratel, alim[i, 3, q], alim[i, 2, q])
        elif lagged:
            U3[u0r, q] = aq
            U3[uhr, q] = cq + (aq - cq) * aex[i, 0, q]
            U3[u1r, q] = cq + (aq - cq) * aex[i, 1, q]
        else:
            U3[u0r, q] = cq
            U3[uhr, q] = cq
            U3[u1r, q] = cq
        io[1, q] = U3[u0r, q]


@loop_inline
def actuator_advance(alim, aex, a, i, U3, ln):
    """The positions at t + h become the state."""
    L = U3.shape[0] // 3
    for q in range(3):
        a[i, q] = U3[2 * L + ln, q]
