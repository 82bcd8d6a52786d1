"""Kernels of :mod:`auvcli.simulate.blocks.reference`."""

from __future__ import annotations

from auvcli.simulate.blocks.kernels._jit import kernel


@kernel
def course_step(times, heads, slot, i, t, S, ln, V):
    """CourseReference: the heading of the last change at or before t (times (B, K) padded with inf)."""
    n = 0
    for m in range(times.shape[1]):
        if times[i, m] <= t:
            n += 1
    V[slot] = heads[i, n]
