"""Compiled (numba) form of the closed-loop engine :func:`auvcli.simulate.loop.run`.

Registered in :data:`auvcli.simulate.loop.COMPILED_LOOPS`: :func:`compiled_runner` recognises a
:class:`~auvcli.simulate.loop.ClosedLoop` made only of the shipped blocks below, packs their
parameter arrays once and flies every run (any B, including 1) in one compiled function. It
evaluates the same equations in the same order as the NumPy loop (which stays the reference;
tests/unit/test_compiled_loop.py checks the two agree to 1e-12), one vehicle at a time:
the B runs are independent, so each is integrated over all its steps while its state stays in
cache, and ``threads`` > 1 splits the runs into contiguous chunks flown by Python threads (the
compiled function releases the GIL; the result does not depend on the thread count).

Compiled blocks
    references: :class:`CourseReference`, :class:`RampReference`, :class:`ConstantReference`,
    :class:`auvcli.guidance.los.LosReferenceBlock` (LOS / ALOS: leg switching and the crab-angle
    estimates per run, stepped once per sample as the NumPy block);
    channels: :class:`SlidingModeChannel` (fixed or scheduled gains; tanh, sign, linear; integrator
    with or without conditional-integration anti-windup; water-relative velocity with the
    constant current or the plant's time-varying one at the sample time; any states) and
    :class:`FeedForward`;
    actuator: :class:`Actuator` (saturation, rate limit, first-order lag);
    plant: :class:`SixDofPlant` (6-DOF model on the numba kernel
    :func:`auvcli.vehicle.dynamics_numba.derivative_rows`, constant current or a
    :class:`auvcli.mission.current.CurrentSeries` interpolated at every RK4 stage time,
    disturbance) unless its backend is explicitly ``numpy``;
    observers: :class:`TrackingMetrics` (the accumulators of
    :class:`auvcli.simulate.metrics.StreamingMetrics` updated in compiled code, its ``finish``
    reused), :class:`auvcli.simulate.blocks.depth.DepthMetrics` (its accumulators likewise, its
    ``finish`` reused), :class:`RmsError`, :class:`FullRateProbe`, one :class:`Recorder`.

Any other block (a guidance law, the linear plant, a new observer) keeps the NumPy loop, with a
one-line notice on stderr (once per process).
"""

from __future__ import annotations

import dataclasses
import math
import sys

import numpy as np

from auvcli.guidance.los import LosGuidance, LosReferenceBlock
from auvcli.simulate.blocks.actuator import Actuator
from auvcli.simulate.blocks.control import FeedForward, FixedGains, ScheduledGains, SlidingModeChannel
from auvcli.simulate.blocks.depth import DepthMetrics, _DepthState
from auvcli.simulate.blocks.observe import FullRateProbe, Recorder, RmsError, TrackingMetrics
from auvcli.simulate.blocks.plant import SixDofPlant, _active
from auvcli.simulate.blocks.reference import ConstantReference, CourseReference, RampReference
from auvcli.simulate.metrics import REVERSAL_TOL_RAD, StreamingMetrics

_NOTICES: set[str] = set()
_PACKED: list = []  # (model, packed arrays), the few most recent (packing is most of a short run's set-up)

#: Accumulators of one TrackingMetrics per run (float columns of ``macc``).
_ACC = ("last_out", "eu_max", "sigma0", "have_s0", "reach_t", "reached", "tv", "rev", "last_dir", "prev",
        "energy", "nsat", "dfmax", "err", "eu", "eu_min", "prev_err", "have_eu", "z_hi", "z_lo", "first", "aerr_max")
#: Accumulators of one DepthMetrics per run (float columns of ``dacc``; _DepthState's per-run arrays).
_DACC = ("last_out", "emax", "over", "tv", "rev", "last_dir", "prev", "energy", "nsat", "pmax", "err")
_SIGNALS = ("error", "sigma", "sw", "gain", "cmd")
#: Diagnostics a LosReferenceBlock writes under ``los.<name>``, after its three references, in order.
_LOS_DIAG = ("cross_track", "vertical_track", "along_track", "leg", "beta_hat", "alpha_hat", "finished",
             "path_elevation")
#: Columns of ``LosGuidance._pack`` (start 0:3, end 3:6, rotation rows 6:15, pi_h, pi_v, length).
_LOS_PACK = 18

#: Runs flown in lockstep by one compiled call (see ``_fly``): each RK4 stage evaluates their
#: derivatives together, so the CPU overlaps independent vehicles. The result does not depend on it.
LANES = 8
#: The kernel looks at its stop flag every this many steps (a few ms of flight; see :func:`interruptible`).
STOP_EVERY = 1024
#: A call of fewer vehicle-steps (a fraction of a second) is flown on the caller's thread (no helper thread).
SHORT_RUN_STEPS = 100_000


def _notice(text: str) -> None:
    if text in _NOTICES:
        return
    _NOTICES.add(text)
    if text.startswith("compiling"):  # progress on a terminal, now (see run_compiled)
        try:
            sys.stderr.write(f"auvcli: note: {text}\n")
        except (OSError, ValueError, AttributeError):  # pragma: no cover
            pass
        return
    from auvcli.errors import note

    note(text)


_NOTICES_COMPILE: list[bool] = []


def _to_terminal() -> bool:
    try:
        return bool(sys.stderr.isatty())
    except (AttributeError, ValueError, OSError):
        return False


def _unsupported(loop) -> str | None:
    """Name of the first block of ``loop`` without a compiled form (None: all have one)."""
    pl = loop.plant
    if type(pl) is not SixDofPlant:
        return type(pl).__name__
    if pl.backend == "numpy":
        return "SixDofPlant(backend='numpy')"
    series = getattr(pl, "current_series", None)
    if series is not None and _grid_series(series, len(loop.u_hold)) is None:
        return "SixDofPlant (time-varying current other than a CurrentSeries grid)"
    if len(getattr(pl.model, "batch_shape", ())) > 1:
        return "SixDofPlant (parameters with more than one batch axis)"
    for b in loop.references:
        if type(b) is LosReferenceBlock:
            if type(b.law) is not LosGuidance or not _los_known(b.law):
                return "LosReferenceBlock (a guidance law whose outputs the compiled step does not know)"
        elif type(b) not in (CourseReference, RampReference, ConstantReference):
            return type(b).__name__
    for c in loop.channels:
        if type(c) is SlidingModeChannel:
            if type(c.gains) not in (FixedGains, ScheduledGains):
                return type(c.gains).__name__
            if c.water_relative and c.current_series is not None and c.current_series is not series:
                return f"SlidingModeChannel {c.name!r} (a time-varying current other than the plant's)"
        elif type(c) is not FeedForward:
            return type(c).__name__
    if type(loop.actuator) is not Actuator:
        return type(loop.actuator).__name__
    nrec = 0
    for o in loop.observers:
        if type(o) is Recorder:
            nrec += 1
        elif type(o) not in (TrackingMetrics, DepthMetrics, RmsError, FullRateProbe):
            return type(o).__name__
    if nrec > 1:
        return "a second Recorder"
    if any(type(o) is TrackingMetrics for o in loop.observers) and not _metrics_known():
        return "TrackingMetrics (StreamingMetrics has accumulators the compiled update does not know)"
    if any(type(o) is DepthMetrics for o in loop.observers) and not _depth_known():
        return "DepthMetrics (its state has accumulators the compiled update does not know)"
    return None


def _grid_series(series, B: int):
    """``(ned (K, B, 3), dt)`` of a :class:`auvcli.mission.current.CurrentSeries`, else None.

    Recognised by its class (simulate/ must not import mission/); its ``__call__`` is linear
    interpolation on the grid t_j = j dt, clamped to the grid, which the compiled step repeats.
    """
    cls = type(series)
    if cls.__module__ != "auvcli.mission.current" or cls.__qualname__ != "CurrentSeries":
        return None
    ned = np.asarray(getattr(series, "ned", None), dtype=float)
    dt = float(getattr(series, "dt", 0.0))
    if ned.ndim != 3 or ned.shape[2] != 3 or ned.shape[0] < 1 or ned.shape[1] not in (1, B) or not dt > 0:
        return None
    return np.ascontiguousarray(np.broadcast_to(ned, (ned.shape[0], B, 3))), dt


def _los_known(law) -> bool:
    """True when ``law.step`` writes exactly the outputs (and leg table) the compiled step mirrors."""
    B = len(law)
    out, _ = law.step(0.0, np.zeros((B, 12)), law.initial_state(), 1.0)
    pack = getattr(law, "_pack", None)
    return (tuple(out) == ("heading", "pitch", "depth", *_LOS_DIAG) and pack is not None
            and pack.shape == (B, law.waypoints.shape[1], _LOS_PACK))


def _metrics_known() -> bool:
    """True when StreamingMetrics keeps exactly the accumulators the compiled update mirrors."""
    z = np.zeros(1)
    sm = StreamingMetrics(1, 1.0, 1, z, z, z, z, np.ones(1))
    params = {"B", "dt", "n_steps", "t_c", "dirn", "zero_dir", "any_zero_dir", "band", "rband", "eta", "s_norm"}
    return set(vars(sm)) == params | set(_ACC)


def _depth_known() -> bool:
    """True when DepthMetrics keeps exactly the accumulators the compiled update mirrors."""
    params = {"t_c", "dirn", "band", "dt", "n_steps", "theta"}
    return {f.name for f in dataclasses.fields(_DepthState)} == params | set(_DACC)


def compiled_runner(loop) -> object:
    """The compiled runner for ``loop``, or None (then the NumPy loop runs; a notice says why).

    Parameters
    ----------
    loop : ClosedLoop

    Returns
    -------
    callable or None
        With the signature of :func:`auvcli.simulate.loop.run` (minus ``compiled``).
    """
    from auvcli.vehicle.plant import numba_available

    if not numba_available():
        return None
    from auvcli.simulate import fused

    if fused.has_kernels(loop):
        return run_compiled
    bad = _unsupported(loop)
    if bad is not None:
        if bad != "SixDofPlant(backend='numpy')":  # an explicit NumPy plant is the user's choice, not a gap
            _notice(f"block {bad} has no compiled form: running the NumPy loop")
        return None
    return run_compiled


def _rows(a, B: int, shape=()) -> np.ndarray:
    """``a`` as a C-contiguous, writeable float array of shape ``(B, *shape)`` (broadcast; a copy
    only when ``a`` is not already one: the kernel's argument types stay the same every call)."""
    a = np.asarray(a, float)
    sh = (B, *shape)
    if a.shape == sh and a.flags.c_contiguous and a.flags.writeable:
        return a
    out = np.empty(sh)
    out[...] = a
    return out


def _pack(model, pack):
    for m, packed in _PACKED:
        if m is model:
            return packed
    packed = pack(model)
    _PACKED.insert(0, (model, packed))
    del _PACKED[4:]
    return packed


def _threads() -> int:
    from auvcli.vehicle import plant as vp

    return int(vp._chosen[-1]) if vp._chosen else int(vp.DEFAULT_THREADS)


def _run_handwritten(loop, x0: np.ndarray, *, dt: float, n_steps: int, on_divergence: str = "raise",
                     threads: int | None = None) -> object:
    """Fly ``loop`` in the hand-written compiled loop (same contract as :func:`auvcli.simulate.loop.run`).

    Parameters
    ----------
    loop : ClosedLoop
        Made only of blocks with a compiled form (see :func:`compiled_runner`).
    x0 : ndarray, (B, 12)
    dt : float
    n_steps : int
    on_divergence : {"raise", "flag"}
    threads : int, optional
        Python threads flying contiguous chunks of runs (default: the count of
        :func:`auvcli.vehicle.plant.numba_threads`, else 1).

    Returns
    -------
    LoopResult

    Raises
    ------
    SimulationDiverged
        As the NumPy loop.
    """
    from auvcli.simulate.loop import LoopContext, LoopResult, SimulationDiverged
    from auvcli.vehicle.dynamics_numba import pack

    fly = _compile()
    if not _NOTICES_COMPILE and _dn.has_disk_cache(fly) is False and _to_terminal():
        # the first run after installing compiles for tens of seconds: say so rather than look hung
        _NOTICES_COMPILE.append(True)
        _notice("compiling the closed loop for this machine (first run after installing or upgrading; "
                "about half a minute, cached for later runs)")
    X = np.array(x0, dtype=float, copy=True, order="C")
    B, h = len(X), float(dt)
    n_steps = int(n_steps)
    pl = loop.plant
    names = tuple(pl.state_names)
    ctx = LoopContext(B, h, n_steps, names, getattr(pl, "current_ned", None))
    model = pl.model
    C, XS, Minv, MA = _pack(model, pack)
    # plant current (zero current = none, as SixDofPlant.start)
    cur = pl.current_ned
    if cur is not None and not np.any(cur):
        cur = None
    pcur = np.zeros((B, 3)) if cur is None else _rows(cur, B, (3,))
    series = pl.current_series
    pser = series is not None
    if pser:  # the series replaces the constant current in the derivative (SixDofPlant)
        ser, ser_dt = _grid_series(series, B)
    else:
        ser, ser_dt = np.zeros((1, B, 3)), 1.0
    has_cur = pser or cur is not None
    dist = _active(pl.disturbance)
    has_dist = dist is not None
    if has_dist:
        dpar = np.ascontiguousarray(np.concatenate([
            _rows(dist.bias, B, (2,)), _rows(dist.step, B, (2,)), _rows(dist.amp, B, (2,)),
            _rows(dist.start, B)[:, None], _rows(dist.omega, B)[:, None], _rows(dist.phase, B)[:, None]], 1))
        has_sin = bool(dist._has_sin)
    else:
        dpar, has_sin = np.zeros((B, 9)), False

    # references: one name each; a channel reads the last block writing its name
    ref_names: list[str] = []
    R = len(loop.references)
    rslot = np.full((R, 3 + len(_LOS_DIAG)), -1, np.int64)  # output columns of block r
    rkind = np.zeros(R, np.int64)
    losb = [b for b in loop.references if type(b) is LosReferenceBlock]
    nwp = max([b.law.waypoints.shape[1] for b in losb] or [1])
    lpack = np.zeros((R, B, nwp, _LOS_PACK))  # leg table of a LOS block
    lpar = np.zeros((R, B, 6))  # Delta_h, Delta_v, gamma_h, gamma_v, crab limit M, acceptance radius R
    lnwp = np.zeros((R, B), np.int64)  # real waypoints
    ladapt = np.zeros(R, np.bool_)
    rt = np.zeros((R, 2))
    kmax = max([b.course.times.shape[1] for b in loop.references if type(b) is CourseReference] or [1])
    rtimes = np.full((R, B, kmax), np.inf)
    rheads = np.zeros((R, B, kmax + 1))
    rval = np.zeros((R, B, 2))
    for r, b in enumerate(loop.references):
        names = (*b.provides, *(f"los.{k}" for k in _LOS_DIAG)) if type(b) is LosReferenceBlock else b.provides[:1]
        for q, name in enumerate(names):  # in the order the NumPy block writes them (the recorder's keys)
            if name not in ref_names:
                ref_names.append(name)
            rslot[r, q] = ref_names.index(name)
        if type(b) is LosReferenceBlock:
            rkind[r] = 3
            law = b.law
            N = law.waypoints.shape[1]
            lpack[r, :, :N] = _rows(law._pack, B, (N, _LOS_PACK))
            lnwp[r] = np.broadcast_to(law.n_waypoints, (B,))
            for q, key in enumerate(("lookahead_h", "lookahead_v", "gain_h", "gain_v", "crab_limit",
                                     "acceptance_radius")):
                lpar[r, :, q] = _rows(getattr(law, key), B)
            ladapt[r] = bool(law._adaptive)
        elif type(b) is CourseReference:
            K = b.course.times.shape[1]
            rtimes[r, :, :K] = _rows(b.course.times, B, (K,))
            rheads[r, :, :K + 1] = _rows(b.course.headings, B, (K + 1,))
            rheads[r, :, K + 1:] = rheads[r, :, K:K + 1]
        elif type(b) is RampReference:
            rkind[r] = 1
            rval[r, :, 0] = _rows(b.start_value, B)
            rval[r, :, 1] = _rows(b.end_value, B)
            rt[r] = (float(b.t0), float(b.duration))
        else:
            rkind[r] = 2
            rval[r, :, 0] = _rows(b.value, B)
    nref = len(ref_names)

    # channels
    chans = loop.channels
    Cn = len(chans)
    nmax = max([len(c.states) for c in chans if type(c) is SlidingModeChannel] or [1])
    gmax = max([len(c.gains.grid) for c in chans if type(c) is SlidingModeChannel
                and type(c.gains) is ScheduledGains] or [1])
    ci = np.zeros((Cn, 8), np.int64)  # kind, slot, n, integ, sched, G, ff ref, fixed
    cflags = np.zeros((Cn, 7), np.bool_)  # the channel's 5 flags, current from the series, anti-windup
    clim = np.full((Cn, B, 2), np.inf)  # anti-windup limits (lower, upper) of the slot
    clim[:, :, 0] = -np.inf
    cidx = np.zeros((Cn, nmax), np.int64)
    cref = np.full((Cn, nmax), -1, np.int64)
    cwrap = np.zeros((Cn, nmax), np.bool_)
    cwater = np.full((Cn, nmax), -1, np.int64)
    cgrid = np.zeros((Cn, gmax))
    cK = np.zeros((Cn, B, gmax, nmax))
    cS = np.zeros((Cn, B, gmax, nmax))
    ctrim = np.zeros((Cn, B, gmax, nmax))
    cg = np.zeros((Cn, B, gmax, 3))  # gain, phi, u_trim
    cb = np.zeros((Cn, B, 5))  # inv_phi, ki, w_tanh, w_sign, (unused)
    ccur = np.zeros((Cn, B, 3))
    sig_names: list[str] = []
    for c, ch in enumerate(chans):
        ci[c, 1] = ch.slot
        if type(ch) is FeedForward:
            ci[c, 0] = 1
            ci[c, 6] = ref_names.index(ch.reference) if ch.reference in ref_names else -1
            if ci[c, 6] < 0:
                raise KeyError(ch.reference)
            continue
        st = ch.start(ctx, X)
        n = len(ch.states)
        ci[c, 2] = n
        ci[c, 3] = -1 if st.integ is None else st.integ
        cflags[c, :5] = st.flags
        cflags[c, 5] = st.series is not None
        if ch.u_lower is not None or ch.u_upper is not None:
            cflags[c, 6] = True
            if ch.u_lower is not None:
                clim[c, :, 0] = _rows(ch.u_lower, B)
            if ch.u_upper is not None:
                clim[c, :, 1] = _rows(ch.u_upper, B)
        for j in range(n):
            cidx[c, j] = st.idx[j]
            r = st.refs[j]
            if r is not None:
                if r not in ref_names:
                    raise KeyError(r)
                cref[c, j] = ref_names.index(r)
            cwrap[c, j] = st.wrap[j]
            cwater[c, j] = -1 if st.water[j] is None else st.water[j]
        if st.current is not None:
            ccur[c] = _rows(st.current, B, (3,))
        cb[c, :, 1] = _rows(ch.ki, B)
        cb[c, :, 2] = st.w_tanh
        cb[c, :, 3] = st.w_sign
        gains = ch.gains
        if type(gains) is FixedGains:
            ci[c, 7] = 1
            ci[c, 4] = -1
            ci[c, 5] = 1
            cK[c, :, 0, :n] = gains.K
            cS[c, :, 0, :n] = gains.S
            ctrim[c, :, 0, :n] = gains.trim
            cg[c, :, 0, 0] = _rows(gains.gain, B)
            cg[c, :, 0, 1] = _rows(gains.phi, B)
            cg[c, :, 0, 2] = _rows(gains.u_trim, B)
            cb[c, :, 0] = 1.0 / gains.phi
        else:
            G = len(gains.grid)
            ci[c, 4] = st.sched
            ci[c, 5] = G
            cgrid[c, :G] = gains.grid
            cK[c, :, :G, :n] = gains.K
            cS[c, :, :G, :n] = gains.S
            ctrim[c, :, :G, :n] = gains.trim
            cg[c, :, :G, 0] = gains.gain
            cg[c, :, :G, 1] = gains.phi
            cg[c, :, :G, 2] = gains.u_trim
        sig_names += [f"{ch.name}.{s}" for s in _SIGNALS]

    act = loop.actuator
    alim = np.ascontiguousarray(np.stack([_rows(act.lower, B, (3,)), _rows(act.upper, B, (3,)),
                                          _rows(act.rate, B, (3,)), _rows(act.tau, B, (3,))], 1))
    ast = act.start(ctx, loop.u_hold)
    aex = np.ascontiguousarray(np.stack([_rows(ast.e_half, B, (3,)), _rows(ast.e_full, B, (3,))], 1))
    a0 = _rows(ast.a, B, (3,)).copy()
    u_hold = _rows(loop.u_hold, B, (3,))

    # observers
    mets = [o for o in loop.observers if type(o) is TrackingMetrics]
    rmss = [o for o in loop.observers if type(o) is RmsError]
    recs = [o for o in loop.observers if type(o) is Recorder]
    chan_names = [c.name for c in chans]

    def chan_of(name: str) -> int:
        for c in range(Cn - 1, -1, -1):  # the last channel writing the signal wins (dict semantics)
            if type(chans[c]) is SlidingModeChannel and chan_names[c] == name:
                return c
        raise KeyError(f"{name}.error")

    M = len(mets)
    mi = np.zeros((M, 3), np.int64)  # channel, slot, has force map
    mp = np.zeros((M, B, 8))  # t_c, dirn, band, rband, fm00, fm01, fm10, fm11
    macc = np.zeros((M, B, len(_ACC)))
    sms = []
    for m, o in enumerate(mets):
        sm = o.start(ctx)
        sms.append(sm)
        mi[m] = (chan_of(o.channel), o.slot, o.force_map is not None and has_dist)
        mp[m, :, 0] = _rows(sm.t_c, B)
        mp[m, :, 1] = _rows(sm.dirn, B)
        mp[m, :, 2] = _rows(sm.band, B)
        mp[m, :, 3] = _rows(sm.rband, B)
        if mi[m, 2]:
            mp[m, :, 4:8] = _rows(o.force_map, B, (2, 2)).reshape(B, 4)
        for a, key in enumerate(_ACC):
            macc[m, :, a] = getattr(sm, key)
    deps = [o for o in loop.observers if type(o) is DepthMetrics]
    D = len(deps)
    di = np.zeros((D, 3), np.int64)  # channel, slot, theta column
    dp = np.zeros((D, B, 3))  # t_c, dirn, band
    dacc = np.zeros((D, B, len(_DACC)))
    dsts = []
    for m, o in enumerate(deps):
        ds = o.start(ctx)
        dsts.append(ds)
        di[m] = (chan_of(o.channel), o.slot, ds.theta)
        dp[m, :, 0] = _rows(ds.t_c, B)
        dp[m, :, 1] = _rows(ds.dirn, B)
        dp[m, :, 2] = _rows(ds.band, B)
        for a, key in enumerate(_DACC):
            dacc[m, :, a] = getattr(ds, key)
    qi = np.array([chan_of(o.channel) for o in rmss], np.int64)
    qacc = np.zeros((len(rmss), B))
    every = recs[0].every if recs else 0
    nrec = (n_steps // every + 1) if recs else 0
    rec_x = np.zeros((nrec, B, 12))
    rec_u = np.zeros((nrec, B, 2, 3))  # cmd, act
    rec_r = np.zeros((nrec, B, max(nref, 1)))
    rec_s = np.zeros((nrec, B, max(len(sig_names), 1)))

    probes = [o for o in loop.observers if type(o) is FullRateProbe]
    pref_l: list[int] = []
    pslot_l: list[int] = []
    for o in probes:
        for _, ref in o.refs:
            if ref not in ref_names:
                raise KeyError(ref)
            pref_l.append(ref_names.index(ref))
        pslot_l += [int(q) for q in o.slots]
    pref = np.array(pref_l, np.int64)
    pslot = np.array(pslot_l, np.int64)
    prb = np.zeros((n_steps + 1 if len(pref) else 0, B, len(pref)))
    pra = np.zeros((n_steps + 1 if len(pslot) else 0, B, len(pslot)))

    divt = np.full(B, np.nan)
    divk = np.full(B, -1, np.int64)
    stop = np.zeros(1, np.int64)  # set to 1: the kernel returns at its next look (every STOP_EVERY steps)
    flag = on_divergence == "flag"
    nst = XS.shape[1]
    args = (X, h, n_steps, flag, C, XS, nst, Minv, MA, bool(model.hydrodynamics), bool(model.hydrostatics),
            bool(model.controls), has_cur, pcur, pser, ser, ser_dt, has_dist, has_sin, dpar,
            rkind, rslot, rt, rtimes, rheads, rval, nref, lpack, lpar, lnwp, ladapt,
            ci, cflags, cidx, cref, cwrap, cwater, cgrid, cK, cS, ctrim, cg, cb, ccur, clim,
            alim, aex, a0, u_hold, mi, mp, macc, di, dp, dacc, qi, qacc,
            every, rec_x, rec_u, rec_r, rec_s, pref, pslot, prb, pra, divt, divk, REVERSAL_TOL_RAD, LANES, stop)
    nth = max(1, int(threads if threads is not None else _threads()))
    nth = min(nth, B)

    def fly_all() -> None:
        if nth == 1:
            fly(0, B, *args)
            return
        from concurrent.futures import ThreadPoolExecutor

        chunk = (B + nth - 1) // nth
        with ThreadPoolExecutor(nth) as ex:
            futs = [ex.submit(fly, lo, min(B, lo + chunk), *args) for lo in range(0, B, chunk)]
            for f in futs:
                f.result()

    interruptible(fly_all, stop, short=B * n_steps < SHORT_RUN_STEPS)
    if not flag and (divk >= 0).any():
        kk = int(divk[divk >= 0].min())
        bad = divk == kk
        i = int(np.flatnonzero(bad)[0])
        raise SimulationDiverged(
            f"simulation diverged: state of run {i} ({loop.labels[i]}) became non-finite at "
            f"t = {(kk + 1) * h:.4g} s (step {kk + 1}; {int(bad.sum())} of {B} runs affected)")

    outputs: dict = {}
    for o in loop.observers:
        if type(o) is TrackingMetrics:
            sm = sms[mets.index(o)]
            _put_back(sm, _ACC, macc[mets.index(o)])
            res = sm.finish()
        elif type(o) is DepthMetrics:
            ds = dsts[deps.index(o)]
            _put_back(ds, _DACC, dacc[deps.index(o)])
            res = o.finish(ds)
        elif type(o) is RmsError:
            res = {o.key: np.degrees(np.sqrt(qacc[rmss.index(o)] / (n_steps + 1)))}
        elif type(o) is FullRateProbe:
            p = probes.index(o)
            r0 = sum(len(x.refs) for x in probes[:p])
            s0 = sum(len(x.slots) for x in probes[:p])
            res = {key: np.ascontiguousarray(prb[:, :, r0 + q]) for q, (key, _) in enumerate(o.refs)}
            if o.slots:
                res[o.slots_key] = np.ascontiguousarray(pra[:, :, s0:s0 + len(o.slots)])
        else:
            res = {"t": np.arange(nrec) * every * h, "x": rec_x, "cmd": np.ascontiguousarray(rec_u[:, :, 0]),
                   "act": np.ascontiguousarray(rec_u[:, :, 1])}
            for r, name in enumerate(ref_names):
                res[name] = np.ascontiguousarray(rec_r[:, :, r])
            for s, name in enumerate(sig_names):
                res[name] = np.ascontiguousarray(rec_s[:, :, s])
        outputs.setdefault(o.name, {}).update(res)
    return LoopResult(outputs, divt, X, "numba-compiled-loop")


def run_compiled(loop, x0: np.ndarray, *, dt: float, n_steps: int, on_divergence: str = "raise",
                 threads: int | None = None) -> object:
    """Fly ``loop`` in the fused loop written from its blocks' kernels (:mod:`auvcli.simulate.fused`;
    same contract as :func:`auvcli.simulate.loop.run`); a block without a compiled form for this run
    gives the hand-written loop or the NumPy one.

    Parameters
    ----------
    loop : ClosedLoop
    x0 : ndarray, (B, 12)
    dt : float
    n_steps : int
    on_divergence : {"raise", "flag"}
    threads : int, optional
        Python threads flying contiguous chunks of runs (default: the count of
        :func:`auvcli.vehicle.plant.numba_threads`, else 1).

    Returns
    -------
    LoopResult
    """
    from auvcli.simulate import fused
    from auvcli.simulate.loop import LoopResult, SimulationDiverged, run

    if not fused.has_kernels(loop):
        return _run_handwritten(loop, x0, dt=dt, n_steps=n_steps, on_divergence=on_divergence, threads=threads)
    X = np.array(x0, dtype=float, copy=True, order="C")
    B, h, n_steps = len(X), float(dt), int(n_steps)
    packed = fused.pack(loop, X, h, n_steps)
    if packed is None:
        if _unsupported(loop) is None:
            return _run_handwritten(loop, x0, dt=dt, n_steps=n_steps, on_divergence=on_divergence, threads=threads)
        _notice("a block has no compiled form for this run: running the NumPy loop")
        return run(loop, x0, dt=dt, n_steps=n_steps, on_divergence=on_divergence, compiled=False)
    kctx, plant, refs, chans, act, obs = packed
    w = fused._where
    pv = plant.advance_data if plant.advance_data is not None else plant.data
    src = fused.source({"plant": (w(plant.step), w(plant.advance), len(plant.data), len(pv)),
                        "act": (w(act.step), w(act.advance), len(act.data), 0),
                        "refs": [(w(k.step), len(k.data)) for k in refs],
                        "chans": [(w(k.step), len(k.data)) for k in chans],
                        "obs": [(w(k.step), len(k.data)) for k in obs]})
    fly = fused.compiled(src)
    if not _NOTICES_COMPILE and _dn.has_disk_cache(fly) is False and _to_terminal():
        _NOTICES_COMPILE.append(True)
        _notice("compiling the closed loop for this machine (first run after installing or upgrading; "
                "about half a minute, cached for later runs)")
    divt = np.full(B, np.nan)
    divk = np.full(B, -1, np.int64)
    stop = np.zeros(1, np.int64)
    flag = on_divergence == "flag"
    run_t = (h, n_steps, flag, len(kctx.names), np.ascontiguousarray(np.broadcast_to(kctx.u_hold, (B, 3))),
             divt, divk, stop)
    data = ((plant.data, pv), tuple(k.data for k in refs), tuple(k.data for k in chans), act.data,
            tuple(k.data for k in obs))
    nth = min(max(1, int(threads if threads is not None else _threads())), B)

    def fly_chunk(lo: int, hi: int) -> None:
        fly(lo, hi, X, run_t, fused.work(max(1, min(int(LANES), hi - lo)), len(kctx.names)), *data)

    def fly_all() -> None:
        if nth == 1:
            fly_chunk(0, B)
            return
        from concurrent.futures import ThreadPoolExecutor

        chunk = (B + nth - 1) // nth
        with ThreadPoolExecutor(nth) as ex:
            for f in [ex.submit(fly_chunk, lo, min(B, lo + chunk)) for lo in range(0, B, chunk)]:
                f.result()

    interruptible(fly_all, stop, short=B * n_steps < SHORT_RUN_STEPS)
    if not flag and (divk >= 0).any():
        kk = int(divk[divk >= 0].min())
        bad = divk == kk
        i = int(np.flatnonzero(bad)[0])
        raise SimulationDiverged(
            f"simulation diverged: state of run {i} ({loop.labels[i]}) became non-finite at "
            f"t = {(kk + 1) * h:.4g} s (step {kk + 1}; {int(bad.sum())} of {B} runs affected)")
    outputs: dict = {}
    for o, k in zip(loop.observers, obs, strict=True):
        outputs.setdefault(o.name, {}).update(k.finish(k.data))
    return LoopResult(outputs, divt, X, "numba-compiled-loop")


def interruptible(fn, stop: np.ndarray, *, short: bool = False) -> None:
    """Call ``fn()`` (a compiled run that looks at ``stop[0]`` every :data:`STOP_EVERY` steps) so that a
    Ctrl-C or SIGTERM stops it within milliseconds.

    On the main thread ``fn`` runs in a helper thread (the kernel releases the GIL) while the main
    thread waits in short joins, where Python's signal handlers run; when one raises
    (KeyboardInterrupt, :class:`~auvcli.output.Terminated`), ``stop[0]`` is set, the helper
    returns at its next look and the exception goes on. Elsewhere (a worker thread, which
    receives no signals), and for a ``short`` call, ``fn`` is called directly.

    Parameters
    ----------
    fn : callable
        No arguments; its exceptions are raised here.
    stop : ndarray of int64, (1,)
        The kernel's stop flag.
    short : bool
        The call ends within a fraction of a second anyway.
    """
    import threading

    if short or threading.current_thread() is not threading.main_thread():
        fn()
        return
    failed: list[BaseException] = []

    def target() -> None:
        try:
            fn()
        except BaseException as exc:  # noqa: BLE001 - raised on the caller's thread below
            failed.append(exc)

    th = threading.Thread(target=target, name="auvcli-compiled-loop", daemon=True)
    th.start()
    try:
        while th.is_alive():
            th.join(0.2)
    except BaseException:
        stop[0] = 1
        th.join()
        raise
    if failed:
        raise failed[0]


def _put_back(state, keys: tuple[str, ...], acc: np.ndarray) -> None:
    """Write the compiled loop's float accumulators ``acc`` (B, len(keys)) back into the streaming
    metrics ``state``, each in the dtype it had (bool: nonzero; integer: truncated)."""
    for a, key in enumerate(keys):
        dtype = getattr(state, key).dtype
        col = acc[:, a]
        if dtype.kind == "b":
            col = col != 0
        elif dtype.kind == "i":
            col = col.astype(np.int64)
        setattr(state, key, np.array(col, dtype=dtype))


def _compile():
    """The compiled ``fly`` function (numba caches it on disk)."""
    return _fly


try:  # pragma: no cover - exercised when numba is installed
    import numba

    from auvcli.vehicle import dynamics_numba as _dn

    HAVE_NUMBA = bool(_dn.HAVE_NUMBA)
except ImportError:  # pragma: no cover
    HAVE_NUMBA = False

if HAVE_NUMBA:  # pragma: no branch
    _cached = getattr(_dn, "cached_njit", None)  # i10: compile in memory when no cache folder is writable

    def _jit(**options):
        return _cached(fastmath=False, **options) if _cached is not None else numba.njit(cache=True, fastmath=False,
                                                                                       **options)

    _deco = _jit(nogil=True)
    # inlined into the loop (numba IR): the call itself cost ~0.7 us per vehicle-step at B = 4096
    rows = _jit(inline="always")(_dn.derivative_rows.py_func)
    body_from_ned = _dn.body_from_ned
    TWO_PI = 2.0 * math.pi
    PI = math.pi

    @_jit(inline="always")
    def npsign(v):
        if v > 0.0:
            return 1.0
        if v < 0.0:
            return -1.0
        if v == 0.0:
            return 0.0
        return np.nan

    @_jit(inline="always")
    def npmax(a, b):
        if a != a or b != b:
            return np.nan
        return a if a >= b else b

    @_jit(inline="always")
    def npclip(v, lo, hi):
        # np.clip = minimum(maximum(v, lo), hi), NaN propagating
        if v != v or lo != lo:
            w = np.nan
        else:
            w = v if v >= lo else lo
        if w != w or hi != hi:
            return np.nan
        return w if w <= hi else hi

    @_jit(inline="always")
    def variation(acc, j, ac, first, rev_tol):
        # one sample of an actuator signal into its streaming total variation acc[j], rate
        # reversals acc[j + 1] (increments <= rev_tol ignored), last rate direction acc[j + 2] and
        # last value acc[j + 3]: TrackingMetrics' rudder and DepthMetrics' stern-plane updates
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

    @_jit()
    def position(a, c, s, lagged, ratel, tau_raw, rate_raw):
        # Actuator._position for one element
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

    @_jit()
    def dforce(t, dpar, i, has_sin, F, row):
        # (Y_d, N_d) at t of run i (DisturbanceBatch.force) into F[row]
        on = 1.0 if t >= dpar[i, 6] else 0.0
        f0 = dpar[i, 0] + dpar[i, 2] * on
        f1 = dpar[i, 1] + dpar[i, 3] * on
        if has_sin:
            sn = np.sin(dpar[i, 7] * t + dpar[i, 8])
            f0 = f0 + dpar[i, 4] * sn
            f1 = f1 + dpar[i, 5] * sn
        F[row, 0] = f0
        F[row, 1] = f1

    @_jit()
    def cur_at(ser, sdt, t, i, out, row):
        # CurrentSeries.__call__(t) of run i (linear on the grid j sdt, clamped) into out[row]
        K = ser.shape[0]
        s = min(max(t / sdt, 0.0), K - 1.0)
        j = min(int(s), K - 2) if K > 1 else 0
        w = s - j
        for q in range(3):
            lo_ = ser[j, i, q]
            if K == 1 or w == 0.0:
                out[row, q] = lo_
            else:
                out[row, q] = lo_ + w * (ser[j + 1, i, q] - lo_)

    @_jit()
    def project(th, delta, bound):
        # auvcli.guidance.los._project_step for one element
        outwards = abs(th) >= bound and th * delta > 0.0
        return npclip(th + (0.0 if outwards else delta), -bound, bound)

    @_jit()
    def los_ref(r, i, ln, S, lpack, lpar, lnwp, adapt, LG, LB, h, refs, rslot):
        # LosGuidance.step of run i (lane ln): the references into refs, the state LG, LB advanced
        lg = LG[ln, r]
        p0 = S[ln, 6]
        p1 = S[ln, 7]
        p2 = S[ln, 8]
        r0 = p0 - lpack[r, i, lg, 0]
        r1 = p1 - lpack[r, i, lg, 1]
        r2 = p2 - lpack[r, i, lg, 2]
        xe = lpack[r, i, lg, 6] * r0 + lpack[r, i, lg, 7] * r1 + lpack[r, i, lg, 8] * r2
        d0 = p0 - lpack[r, i, lg, 3]
        d1 = p1 - lpack[r, i, lg, 4]
        d2 = p2 - lpack[r, i, lg, 5]
        to_next2 = d0 * d0 + d1 * d1 + d2 * d2
        racc = lpar[r, i, 5]
        if lg < lnwp[r, i] - 1 and to_next2 < racc * racc:
            lg += 1
            r0 = p0 - lpack[r, i, lg, 0]
            r1 = p1 - lpack[r, i, lg, 1]
            r2 = p2 - lpack[r, i, lg, 2]
            xe = lpack[r, i, lg, 6] * r0 + lpack[r, i, lg, 7] * r1 + lpack[r, i, lg, 8] * r2
        ye = lpack[r, i, lg, 9] * r0 + lpack[r, i, lg, 10] * r1 + lpack[r, i, lg, 11] * r2
        ze = lpack[r, i, lg, 12] * r0 + lpack[r, i, lg, 13] * r1 + lpack[r, i, lg, 14] * r2
        dh = lpar[r, i, 0]
        dv = lpar[r, i, 1]
        bh = LB[ln, r, 0]
        ah = LB[ln, r, 1]
        a = lpack[r, i, lg, 15] - bh - np.arctan(ye / dh)
        psi_d = PI - np.remainder(PI - a, TWO_PI)
        theta_d = lpack[r, i, lg, 16] + ah + np.arctan(ze / dv)
        z0 = lpack[r, i, lg, 2]
        z_d = z0 + (lpack[r, i, lg, 5] - z0) * npclip(xe / lpack[r, i, lg, 17], 0.0, 1.0)
        if adapt:
            bound = lpar[r, i, 4]
            LB[ln, r, 0] = project(bh, h * lpar[r, i, 2] * dh / np.hypot(dh, ye) * ye, bound)
            LB[ln, r, 1] = project(ah, h * lpar[r, i, 3] * dv / np.hypot(dv, ze) * ze, bound)
        LG[ln, r] = lg
        refs[rslot[r, 0]] = psi_d
        refs[rslot[r, 1]] = theta_d
        refs[rslot[r, 2]] = z_d
        refs[rslot[r, 3]] = ye
        refs[rslot[r, 4]] = ze
        refs[rslot[r, 5]] = xe
        refs[rslot[r, 6]] = float(lg)
        refs[rslot[r, 7]] = bh
        refs[rslot[r, 8]] = ah
        refs[rslot[r, 9]] = 1.0 if lg >= lnwp[r, i] - 1 else 0.0
        refs[rslot[r, 10]] = lpack[r, i, lg, 16]

    @_deco
    def _fly(lo, hi, X, h, n_steps, flag, C, XS, nst, Minv, MA, hydro, hstat, ctrl, has_cur, pcur,  # noqa: C901
            pser, ser, ser_dt, has_dist, has_sin, dpar, rkind, rslot, rt, rtimes, rheads, rval, nref,
            lpack, lpar, lnwp, ladapt,
            ci, cflags, cidx, cref, cwrap, cwater, cgrid, cK, cS, ctrim, cg, cb, ccur, clim,
            alim, aex, a0, u_hold, mi, mp, macc, di, dp, dacc, qi, qacc,
            every, rec_x, rec_u, rec_r, rec_s, pref, pslot, prb, pra, divt, divk, rev_tol, lanes, stop):
        # Runs lo .. hi-1 in groups of ``lanes`` runs flown in lockstep: the control blocks run
        # one vehicle at a time, and each RK4 stage evaluates the derivative of the whole group
        # in one call, so the CPU overlaps the group's independent dependency chains (one
        # vehicle's four stages are strictly sequential, and alone they leave the core idle
        # most of the time). Every vehicle's arithmetic is the same as when flown alone.
        h2 = 0.5 * h
        R = rkind.shape[0]
        Cn = ci.shape[0]
        M = mi.shape[0]
        D = di.shape[0]
        Q = qi.shape[0]
        nmax = cidx.shape[1]
        L = max(1, min(lanes, hi - lo))
        # work rows: block b of L rows each (lane l in row b L + l): 0 state, 1 stage state,
        # 2 .. 5 the stage derivatives k1 .. k4 (the derivative reads and writes these rows)
        S = np.empty((6 * L, 12))
        XP = np.empty((L, 12))  # state before the step (flag mode restores it)
        A = np.empty((L, 3))  # actuator positions
        Z = np.zeros((L, Cn))  # channel integrators
        U3 = np.empty((3 * L, 3))  # actuator positions at t, t + h/2, t + h (block 0, 1, 2)
        F = np.zeros((3 * L, 2))  # disturbance force at t, t + h/2, t + h (block 0, 1, 2)
        CW = np.zeros((3 * L, 3))  # plant current at t, t + h/2, t + h (block 0, 1, 2)
        LG = np.zeros((L, R), np.int64)  # LOS blocks: active leg
        LB = np.zeros((L, R, 2))  # LOS blocks: beta_hat, alpha_hat
        P = pref.shape[0]
        PA = pslot.shape[0]
        alive = np.zeros(L, np.bool_)
        refs = np.zeros(max(nref, 1))
        cmd = np.empty(3)
        sat = np.zeros(3, np.bool_)
        e = np.empty(nmax)
        sig = np.zeros((Cn, 5))
        Kn = np.empty(nmax)
        Sn = np.empty(nmax)
        Tn = np.empty(nmax)
        sj = 1 if C.shape[0] > 1 else 0
        for g0 in range(lo, hi, L):
            nl = min(L, hi - g0)
            for ln in range(nl):
                i = g0 + ln
                for q in range(12):
                    S[ln, q] = X[i, q]
                for q in range(3):
                    A[ln, q] = a0[i, q]
                for cc in range(Cn):
                    Z[ln, cc] = 0.0
                for r in range(R):
                    LG[ln, r] = 0
                    LB[ln, r, 0] = 0.0
                    LB[ln, r, 1] = 0.0
                if not pser:  # a constant current: the same at every stage time
                    for b in range(3):
                        for q in range(3):
                            CW[b * L + ln, q] = pcur[i, q]
                alive[ln] = True
            nalive = nl
            for k in range(n_steps + 1):
                if k % STOP_EVERY == 0 and stop[0] != 0:
                    return  # interrupted (see interruptible): the results are discarded
                t = k * h
                for ln in range(nl):
                    if not alive[ln]:
                        continue
                    i = g0 + ln
                    if pser:  # the current at t (RK4 stage 1 and the water-relative channels)
                        cur_at(ser, ser_dt, t, i, CW, ln)
                    # 1. references
                    for r in range(R):
                        kind = rkind[r]
                        if kind == 3:
                            los_ref(r, i, ln, S, lpack, lpar, lnwp, ladapt[r], LG, LB, h, refs, rslot)
                            continue
                        if kind == 0:
                            n = 0
                            for m in range(rtimes.shape[2]):
                                if rtimes[r, i, m] <= t:
                                    n += 1
                            val = rheads[r, i, n]
                        elif kind == 1:
                            t0 = rt[r, 0]
                            dur = rt[r, 1]
                            if dur <= 0:
                                frac = 1.0 if t >= t0 else 0.0
                            else:
                                frac = min(max((t - t0) / dur, 0.0), 1.0)
                            val = rval[r, i, 0] + frac * (rval[r, i, 1] - rval[r, i, 0])
                        else:
                            val = rval[r, i, 0]
                        refs[rslot[r, 0]] = val
                    # 2. channels
                    for q in range(3):
                        cmd[q] = u_hold[i, q]
                    for cc in range(Cn):
                        slot = ci[cc, 1]
                        if ci[cc, 0] == 1:
                            cmd[slot] = refs[ci[cc, 6]]
                            continue
                        n = ci[cc, 2]
                        integ = ci[cc, 3]
                        G = ci[cc, 5]
                        fixed = ci[cc, 7] == 1
                        # gains now
                        if fixed or G == 1:
                            for jj in range(n):
                                Kn[jj] = cK[cc, i, 0, jj]
                                Sn[jj] = cS[cc, i, 0, jj]
                                Tn[jj] = ctrim[cc, i, 0, jj]
                            gain = cg[cc, i, 0, 0]
                            phi = cg[cc, i, 0, 1]
                            utr = cg[cc, i, 0, 2]
                        else:
                            sv = S[ln, ci[cc, 4]]
                            g0_ = cgrid[cc, 0]
                            gl = cgrid[cc, G - 1]
                            uc = sv if np.isfinite(sv) else g0_
                            uc = npclip(uc, g0_, gl)
                            # searchsorted(grid, uc, "right") - 1, clipped to 0 .. G-2
                            ii = 0
                            for m in range(G):
                                if cgrid[cc, m] <= uc:
                                    ii = m + 1
                            ii -= 1
                            if ii < 0:
                                ii = 0
                            if ii > G - 2:
                                ii = G - 2
                            w = (uc - cgrid[cc, ii]) / (cgrid[cc, ii + 1] - cgrid[cc, ii])
                            for jj in range(n):
                                lo_ = cK[cc, i, ii, jj]
                                Kn[jj] = lo_ + w * (cK[cc, i, ii + 1, jj] - lo_)
                                lo_ = cS[cc, i, ii, jj]
                                Sn[jj] = lo_ + w * (cS[cc, i, ii + 1, jj] - lo_)
                                lo_ = ctrim[cc, i, ii, jj]
                                Tn[jj] = lo_ + w * (ctrim[cc, i, ii + 1, jj] - lo_)
                            lo_ = cg[cc, i, ii, 0]
                            gain = lo_ + w * (cg[cc, i, ii + 1, 0] - lo_)
                            lo_ = cg[cc, i, ii, 1]
                            phi = lo_ + w * (cg[cc, i, ii + 1, 1] - lo_)
                            lo_ = cg[cc, i, ii, 2]
                            utr = lo_ + w * (cg[cc, i, ii + 1, 2] - lo_)
                        # errors
                        for jj in range(n):
                            ej = S[ln, cidx[cc, jj]] - Tn[jj]
                            ax = cwater[cc, jj]
                            if ax >= 0:
                                if cflags[cc, 5]:  # the plant's time-varying current at t
                                    c0 = CW[ln, 0]
                                    c1 = CW[ln, 1]
                                    c2 = CW[ln, 2]
                                else:
                                    c0 = ccur[cc, i, 0]
                                    c1 = ccur[cc, i, 1]
                                    c2 = ccur[cc, i, 2]
                                bcs = body_from_ned(np.cos(S[ln, 9]), np.sin(S[ln, 9]), np.cos(S[ln, 10]),
                                                    np.sin(S[ln, 10]), np.cos(S[ln, 11]), np.sin(S[ln, 11]),
                                                    c0, c1, c2)
                                ej = ej - bcs[ax]
                            rr = cref[cc, jj]
                            if rr >= 0:
                                if cwrap[cc, jj]:
                                    ej = np.remainder(ej - refs[rr] + PI, TWO_PI) - PI
                                else:
                                    ej = ej - refs[rr]
                            elif cwrap[cc, jj]:
                                ej = np.remainder(ej + PI, TWO_PI) - PI
                            e[jj] = ej
                        sigma = Sn[0] * e[0]
                        ke = Kn[0] * e[0]
                        for jj in range(1, n):
                            sigma = sigma + Sn[jj] * e[jj]
                            ke = ke + Kn[jj] * e[jj]
                        u = utr - ke
                        if cflags[cc, 4]:
                            u -= cb[cc, i, 1] * Z[ln, cc]
                        if fixed:
                            arg = sigma * cb[cc, i, 0]
                        else:
                            arg = sigma / phi
                        if cflags[cc, 2]:
                            sw = np.tanh(arg)
                        elif cflags[cc, 3]:
                            sw = npsign(sigma)
                        else:
                            sw = 0.0
                            if cflags[cc, 0]:
                                sw += cb[cc, i, 2] * np.tanh(arg)
                            if cflags[cc, 1]:
                                sw += cb[cc, i, 3] * npsign(sigma)
                        u += gain * sw
                        if cflags[cc, 4]:
                            dz = e[integ] * h
                            if cflags[cc, 6]:  # conditional integration (SlidingModeChannel._winding)
                                push = -cb[cc, i, 1] * e[integ]
                                if (u < clim[cc, i, 0] and push < 0) or (u > clim[cc, i, 1] and push > 0):
                                    dz = 0.0
                            Z[ln, cc] = Z[ln, cc] + dz
                        cmd[slot] = u
                        sig[cc, 0] = e[integ] if integ >= 0 else e[n - 1]
                        sig[cc, 1] = sigma
                        sig[cc, 2] = sw
                        sig[cc, 3] = gain
                        sig[cc, 4] = u
                    # 3. actuator: positions at t, t + h/2, t + h into U3 rows ln, L + ln, 2 L + ln
                    u0r = ln
                    uhr = L + ln
                    u1r = 2 * L + ln
                    for q in range(3):
                        cq = npclip(cmd[q], alim[i, 0, q], alim[i, 1, q])
                        sat[q] = cq != cmd[q]
                        lagged = alim[i, 3, q] > 0
                        ratel = np.isfinite(alim[i, 2, q])
                        aq = A[ln, q]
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
                    # disturbance force at t (the metrics' peak force and RK4 stage 1)
                    if has_dist:
                        dforce(t, dpar, i, has_sin, F, ln)
                    # 4. observers
                    for m in range(M):
                        cc = mi[m, 0]
                        sl = mi[m, 1]
                        err = sig[cc, 0]
                        sgm = sig[cc, 1]
                        ac = U3[u0r, sl]
                        after = t >= mp[m, i, 0] - 1e-12
                        aerr = abs(err)
                        if after and aerr > mp[m, i, 2]:
                            macc[m, i, 0] = t
                        # the error unwrapped in time from t_c and the overshoot (StreamingMetrics.update)
                        dirn = mp[m, i, 1]
                        dd = np.remainder(err - macc[m, i, 16] + np.pi, 2 * np.pi) - np.pi
                        if after and macc[m, i, 17] == 0:
                            macc[m, i, 14] = err
                            macc[m, i, 18] = err + np.remainder(-err, 2 * np.pi)
                            macc[m, i, 19] = err - np.remainder(err, 2 * np.pi)
                        else:
                            macc[m, i, 14] = macc[m, i, 14] + dd
                        macc[m, i, 16] = err
                        if after:
                            macc[m, i, 17] = 1.0
                            eu = macc[m, i, 14]
                            macc[m, i, 1] = npmax(macc[m, i, 1], eu)
                            macc[m, i, 15] = -npmax(-macc[m, i, 15], -eu)
                            macc[m, i, 21] = npmax(macc[m, i, 21], aerr)
                            if macc[m, i, 20] == 0:
                                up = eu >= macc[m, i, 18]
                                down = eu <= macc[m, i, 19]
                                if up and down:
                                    macc[m, i, 20] = dirn if dirn != 0 else 1.0
                                elif up:
                                    macc[m, i, 20] = 1.0
                                elif down:
                                    macc[m, i, 20] = -1.0
                        if after and macc[m, i, 3] == 0:
                            macc[m, i, 2] = sgm
                            macc[m, i, 3] = 1.0
                        if after and macc[m, i, 5] == 0 and abs(sgm) <= mp[m, i, 3]:
                            macc[m, i, 4] = t
                            macc[m, i, 5] = 1.0
                        variation(macc[m, i], 6, ac, k == 0, rev_tol)  # columns 6-9
                        if k < n_steps:
                            macc[m, i, 10] += ac * ac * h
                            if sat[sl]:
                                macc[m, i, 11] += 1.0
                        if mi[m, 2] == 1:
                            f0 = F[ln, 0]
                            f1 = F[ln, 1]
                            q0 = f0 * mp[m, i, 4] + f1 * mp[m, i, 5]
                            q1 = f0 * mp[m, i, 6] + f1 * mp[m, i, 7]
                            macc[m, i, 12] = npmax(macc[m, i, 12], np.sqrt(q0 ** 2 + q1 ** 2))
                        if k == n_steps:
                            macc[m, i, 13] = err
                    for m in range(D):  # DepthMetrics.observe
                        err = sig[di[m, 0], 0]
                        ac = U3[u0r, di[m, 1]]
                        after = t >= dp[m, i, 0] - 1e-12
                        aerr = abs(err)
                        if after and aerr > dp[m, i, 2]:
                            dacc[m, i, 0] = t
                        dacc[m, i, 1] = npmax(dacc[m, i, 1], aerr if after else 0.0)
                        dirn = dp[m, i, 1]
                        val = aerr if dirn == 0 else err * dirn
                        dacc[m, i, 2] = npmax(dacc[m, i, 2], val if after else -np.inf)
                        variation(dacc[m, i], 3, ac, k == 0, rev_tol)  # columns 3-6
                        if k < n_steps:
                            dacc[m, i, 7] += ac * ac * h
                            if sat[di[m, 1]]:
                                dacc[m, i, 8] += 1.0
                        dacc[m, i, 9] = npmax(dacc[m, i, 9], abs(S[ln, di[m, 2]]))
                        if k == n_steps:
                            dacc[m, i, 10] = err
                    for qq in range(Q):
                        ev = sig[qi[qq], 0]
                        qacc[qq, i] = qacc[qq, i] + ev ** 2
                    if every > 0 and k % every == 0:
                        nrow = k // every
                        for q in range(12):
                            rec_x[nrow, i, q] = S[ln, q]
                        for q in range(3):
                            rec_u[nrow, i, 0, q] = cmd[q]
                            rec_u[nrow, i, 1, q] = U3[u0r, q]
                        for r in range(nref):
                            rec_r[nrow, i, r] = refs[r]
                        ns = 0
                        for cc in range(Cn):
                            if ci[cc, 0] == 0:
                                for q in range(5):
                                    rec_s[nrow, i, ns] = sig[cc, q]
                                    ns += 1
                    for q in range(P):
                        prb[k, i, q] = refs[pref[q]]
                    for q in range(PA):
                        pra[k, i, q] = U3[u0r, pslot[q]]
                    # 5. RK4 (the stages of the whole group follow)
                    if k < n_steps:
                        if flag:
                            for q in range(12):
                                XP[ln, q] = S[ln, q]
                        if pser:
                            cur_at(ser, ser_dt, t + h2, i, CW, L + ln)
                            cur_at(ser, ser_dt, t + h, i, CW, 2 * L + ln)
                        if has_dist:
                            dforce(t + h2, dpar, i, has_sin, F, L + ln)
                            dforce(t + h, dpar, i, has_sin, F, 2 * L + ln)
                if k == n_steps:
                    break
                # one call site for the four stages: numba compiles the derivative once, not once per
                # distinct constant argument
                j0 = g0 * sj
                for sg in range(4):
                    if sg == 0:
                        bx, bu = 0, 0
                    elif sg == 3:
                        bx, bu = 1, 2
                    else:
                        bx, bu = 1, 1
                    # the plant derivative of the group's runs g0 .. g0+nl-1 at states S[bx L + ln],
                    # inputs U3[bu L + ln], into S[(sg + 2) L + ln] (parameter rows j0 + ln sj: indexed,
                    # never sliced); the disturbance force (dforce at the stage time) enters through M^-1
                    io = (sg + 2) * L
                    rows(S, bx * L, 1, U3, bu * L, 1, 3, CW, bu * L, 1, has_cur, C, j0, sj, XS, nst, Minv, MA, hydro,
                         hstat, ctrl, S, io, nl)
                    for ln in range(nl):
                        if not alive[ln]:
                            continue
                        if has_dist:
                            j = j0 + ln * sj
                            f0 = F[bu * L + ln, 0]
                            f1 = F[bu * L + ln, 1]
                            for kq in range(6):
                                S[io + ln, kq] += f0 * Minv[j, kq, 1] + f1 * Minv[j, kq, 5]
                        if sg < 3:
                            hh = h if sg == 2 else h2
                            for q in range(12):
                                S[L + ln, q] = S[io + ln, q] * hh + S[ln, q]
                hs = h / 6.0
                for ln in range(nl):
                    if not alive[ln]:
                        continue
                    ok = True
                    for q in range(12):
                        S[ln, q] += ((((S[3 * L + ln, q] + S[4 * L + ln, q]) * 2.0) + S[2 * L + ln, q])
                                     + S[5 * L + ln, q]) * hs
                        if not np.isfinite(S[ln, q]):
                            ok = False
                    for q in range(3):
                        A[ln, q] = U3[2 * L + ln, q]
                    if not ok:
                        i = g0 + ln
                        if flag:
                            if divt[i] != divt[i]:
                                divt[i] = t + h
                            for q in range(12):
                                S[ln, q] = XP[ln, q]
                        else:
                            divk[i] = k
                            for q in range(12):
                                X[i, q] = S[ln, q]
                            alive[ln] = False
                            nalive -= 1
                if nalive == 0:
                    break
            for ln in range(nl):
                if alive[ln]:
                    for q in range(12):
                        X[g0 + ln, q] = S[ln, q]
