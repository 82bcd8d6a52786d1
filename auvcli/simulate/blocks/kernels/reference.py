"""Kernels of :mod:`auvcli.simulate.blocks.reference`."""

from __future__ import annotations

from auvcli.simulate.blocks.kernels._jit import kernel, loop_inline


@loop_inline
def course_step(times, heads, slot, i, t, S, ln, V):
    """CourseReference: the heading of the last change at or before t (times (B, K) padded with inf)."""
    n = 0
    for m in range(times.shape[1]):
        if times[i, m] <= t:
            n += 1
    V[slot] = heads[i, n]


@kernel
def ramp_step(vals, tt, slot, i, t, S, ln, V):
    """RampReference: start + frac (end - start), frac linear over [t0, t0 + duration] (a step when 0)."""
    t0 = tt[0]
    dur = tt[1]
    if dur <= 0:
        frac = 1.0 if t >= t0 else 0.0
    else:
        frac = min(max((t - t0) / dur, 0.0), 1.0)
    V[slot] = vals[i, 0] + frac * (vals[i, 1] - vals[i, 0])


@kernel
def constant_step(vals, slot, i, t, S, ln, V):
    """ConstantReference: the run's value."""
    V[slot] = vals[i]
