"""Kernels of :mod:`auvcli.simulate.blocks.control`: the sliding-mode channel.

The channel flies :func:`auvcli.simulate.blocks.kernels.laws.law_step` in its ``smc`` mode (u = u_trim - K e -
k_i z + gain sw(sigma), sigma = S e): one kernel for the sliding-mode laws, so a study that flies the
channel and the laws of :mod:`auvcli.simulate.blocks.laws` compiles one loop.
"""

from __future__ import annotations

import math

import numpy as np

from auvcli.simulate.blocks.kernels._jit import helper, kernel, loop_inline, npclip, npsign
from auvcli.simulate.kernel import Kernel, rows
from auvcli.vehicle.dynamics_numba import body_from_ned

TWO_PI = 2.0 * math.pi
PI = math.pi


#: Layout of the sliding-mode channel's integer record ``ip``: n, integ, sched, G, fixed, slot, 7 flags
#: (tanh in some run, sign in some, tanh in all, sign in all, integrator, current from CW (the plant's
#: series or the sensors' measured one), anti-windup), then per state: column, reference slot, wrap,
#: water axis; 5 signal slots.
#: ``run`` (B, 10 + 4 n): 1/phi, k_i, w_tanh, w_sign, anti-windup limits, current (3), integrator z,
#: then the run's scratch: K, S, trim now and the errors. ``tab`` (B, G, 3 n + 3): K, S, trim, gain,
#: phi, u_trim on the grid ``fp[1:]``; ``fp[0]`` = h.
FLAGS = 6
COLS = 13
RUN = 10


@loop_inline
def smc_gains(ip, fp, run, tab, i, S, ln):
    """The gains now: K, S, trim into the run's scratch; returns (gain, phi, u_trim)."""
    n = ip[0]
    G = ip[3]
    w0 = RUN
    if ip[4] == 1 or G == 1:
        for jj in range(n):
            run[i, w0 + jj] = tab[i, 0, jj]
            run[i, w0 + n + jj] = tab[i, 0, n + jj]
            run[i, w0 + 2 * n + jj] = tab[i, 0, 2 * n + jj]
        return tab[i, 0, 3 * n], tab[i, 0, 3 * n + 1], tab[i, 0, 3 * n + 2]
    sv = S[ln, ip[2]]
    g0_ = fp[1]
    gl = fp[G]
    uc = sv if np.isfinite(sv) else g0_
    uc = npclip(uc, g0_, gl)
    # searchsorted(grid, uc, "right") - 1, clipped to 0 .. G-2
    ii = 0
    for m in range(G):
        if fp[1 + m] <= uc:
            ii = m + 1
    ii -= 1
    if ii < 0:
        ii = 0
    if ii > G - 2:
        ii = G - 2
    w = (uc - fp[1 + ii]) / (fp[2 + ii] - fp[1 + ii])
    for jj in range(3 * n):
        lo_ = tab[i, ii, jj]
        run[i, w0 + jj] = lo_ + w * (tab[i, ii + 1, jj] - lo_)
    lo_ = tab[i, ii, 3 * n]
    gain = lo_ + w * (tab[i, ii + 1, 3 * n] - lo_)
    lo_ = tab[i, ii, 3 * n + 1]
    phi = lo_ + w * (tab[i, ii + 1, 3 * n + 1] - lo_)
    lo_ = tab[i, ii, 3 * n + 2]
    utr = lo_ + w * (tab[i, ii + 1, 3 * n + 2] - lo_)
    return gain, phi, utr


@loop_inline
def smc_errors(ip, run, i, S, ln, V, CW):
    """The errors of the n states into the run's scratch (water-relative, reference, wrapped)."""
    n = ip[0]
    w0 = RUN
    for jj in range(n):
        ej = S[ln, ip[COLS + jj]] - run[i, w0 + 2 * n + jj]
        ax = ip[COLS + 3 * n + jj]
        if ax >= 0:
            if ip[FLAGS + 5]:  # CW: the plant's time-varying current at t, or the measured one
                c0 = CW[ln, 0]
                c1 = CW[ln, 1]
                c2 = CW[ln, 2]
            else:
                c0 = run[i, 6]
                c1 = run[i, 7]
                c2 = run[i, 8]
            bcs = body_from_ned(np.cos(S[ln, 9]), np.sin(S[ln, 9]), np.cos(S[ln, 10]), np.sin(S[ln, 10]),
                                np.cos(S[ln, 11]), np.sin(S[ln, 11]), c0, c1, c2)
            ej = ej - bcs[ax]
        rr = ip[COLS + n + jj]
        wrap = ip[COLS + 2 * n + jj] != 0
        if rr >= 0:
            if wrap:
                ej = np.remainder(ej - V[rr] + PI, TWO_PI) - PI
            else:
                ej = ej - V[rr]
        elif wrap:
            ej = np.remainder(ej + PI, TWO_PI) - PI
        run[i, w0 + 3 * n + jj] = ej


@helper
def smc_sums(ip, run, i):
    """sigma = S e and K e of the errors in the run's scratch, summed left to right."""
    n = ip[0]
    k0 = RUN
    s0 = RUN + n
    e0 = RUN + 3 * n
    sigma = run[i, s0] * run[i, e0]
    ke = run[i, k0] * run[i, e0]
    for jj in range(1, n):
        sigma = sigma + run[i, s0 + jj] * run[i, e0 + jj]
        ke = ke + run[i, k0 + jj] * run[i, e0 + jj]
    return sigma, ke


@helper
def smc_switch(ip, run, i, sigma, phi):
    """The switching function sw(sigma) of run i: tanh(sigma / phi), sign(sigma) or 0 (linear)."""
    fl = FLAGS
    if ip[4] == 1:
        arg = sigma * run[i, 0]
    else:
        arg = sigma / phi
    if ip[fl + 2]:
        sw = np.tanh(arg)
    elif ip[fl + 3]:
        sw = npsign(sigma)
    else:
        sw = 0.0
        if ip[fl]:
            sw += run[i, 2] * np.tanh(arg)
        if ip[fl + 1]:
            sw += run[i, 3] * npsign(sigma)
    return sw


@helper
def smc_integrate(ip, fp, run, i, u):
    """z += e_tracked h, held while u is beyond a limit and the integrator pushes it further out."""
    fl = FLAGS
    if ip[fl + 4]:
        ei = run[i, RUN + 3 * ip[0] + ip[1]]
        dz = ei * fp[0]
        if ip[fl + 6]:  # conditional integration: held while beyond a limit and pushed further out
            push = -run[i, 1] * ei
            if (u < run[i, 4] and push < 0) or (u > run[i, 5] and push > 0):
                dz = 0.0
        run[i, 9] = run[i, 9] + dz


@helper
def smc_signals(ip, run, i, V, sigma, sw, gain, u):
    """The channel's signals error, sigma, sw, gain, cmd into their slots."""
    n = ip[0]
    integ = ip[1]
    e0 = RUN + 3 * n
    sl = COLS + 4 * n
    V[ip[sl]] = run[i, e0 + integ] if integ >= 0 else run[i, e0 + n - 1]
    V[ip[sl + 1]] = sigma
    V[ip[sl + 2]] = sw
    V[ip[sl + 3]] = gain
    V[ip[sl + 4]] = u


@loop_inline
def smc_begin(ip, fp, run, tab, i, S, ln, V, CW):
    """What every sliding-mode law of run i starts from: the gains now, the errors, sigma = S e and
    u = u_trim - K e - k_i z; returns (gain, phi, sigma, u)."""
    gain, phi, utr = smc_gains(ip, fp, run, tab, i, S, ln)
    smc_errors(ip, run, i, S, ln, V, CW)
    sigma, ke = smc_sums(ip, run, i)
    u = utr - ke
    if ip[FLAGS + 4]:
        u -= run[i, 1] * run[i, 9]
    return gain, phi, sigma, u


@kernel
def feedforward_step(src, slot, i, t, S, ln, V, io, CW):
    """FeedForward: the reference in slot ``src`` is the command of input ``slot``."""
    io[0, slot] = V[src]


def pack_smc(ch, kctx, fixed: bool) -> Kernel:
    """The compiled form of a :class:`auvcli.simulate.blocks.control.SlidingModeChannel` (layout above).

    Parameters
    ----------
    ch : SlidingModeChannel
    kctx : KernelContext
    fixed : bool
        Fixed gains (else scheduled on a grid).

    Returns
    -------
    Kernel
    """
    from auvcli.simulate.blocks.control import SIGNALS

    gains = ch.gains
    B = kctx.B
    st = ch.resolve(kctx.loop_context(), kctx.x0)
    n = len(ch.states)
    G = 1 if fixed else len(gains.grid)
    refs = [-1 if r is None else kctx.read_ref(r) for r in st.refs]
    water = [-1 if w is None else w for w in st.water]
    if kctx.measured and ch.water_relative:  # sensors: the measured current (CW), even in still water
        water = [("u", "v", "w").index(s) if s in ("u", "v", "w") else -1 for s in ch.states]
    flags = [*st.flags, st.series is not None or kctx.measured, ch.u_lower is not None or ch.u_upper is not None]
    sl = [kctx.write_signal(f"{ch.name}.{q}") for q in SIGNALS]
    ip = np.array([n, -1 if st.integ is None else st.integ, -1 if fixed else st.sched, G, int(fixed), ch.slot,
                   *[int(f) for f in flags], *st.idx, *refs, *[int(w) for w in st.wrap], *water, *sl], np.int64)
    run = np.zeros((B, 10 + 4 * n))
    run[:, 1] = rows(ch.ki, B)
    run[:, 2] = st.w_tanh
    run[:, 3] = st.w_sign
    run[:, 4] = -np.inf if ch.u_lower is None else rows(ch.u_lower, B)
    run[:, 5] = np.inf if ch.u_upper is None else rows(ch.u_upper, B)
    if st.current is not None:
        run[:, 6:9] = rows(st.current, B, (3,))
    tab = np.zeros((B, G, 3 * n + 3))
    for q, a in enumerate((gains.K, gains.S, gains.trim)):
        tab[:, :, q * n:(q + 1) * n] = np.asarray(a)[:, None] if fixed else a
    for q, a in enumerate((gains.gain, gains.phi, gains.u_trim)):
        if fixed:
            tab[:, 0, 3 * n + q] = rows(a, B)
        else:
            tab[:, :, 3 * n + q] = a
    if fixed:
        run[:, 0] = 1.0 / gains.phi
    fp = np.concatenate([[float(kctx.dt)], np.zeros(1) if fixed else np.asarray(gains.grid, float)])
    from auvcli.simulate.blocks.kernels.laws import SMC, law_step

    lw = np.zeros((B, 6))
    lw[:, 0] = SMC  # the channel's own sign / tanh law: the one kernel of the sliding-mode laws
    return Kernel((ip, fp, run, tab, lw), law_step)
